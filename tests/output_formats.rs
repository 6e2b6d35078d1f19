//! `output.format = "parquet"`: the same tables as CSV, the same column names, the same rows,
//! the values the CSV rounds (6 decimals for states, 9 for times and metrics; path tables in
//! full) at full precision; reruns byte-identical. The moving-obstacle and online scenarios
//! exercise every table (`obstacles`, `paths`, `replans`).

use herd_sim::sink::table::read_table;
use std::path::Path;
use std::process::Command;

fn run(scenario: &Path, format: &str, out: &Path) {
    let text = std::fs::read_to_string(scenario).unwrap();
    let file = out.with_extension("toml");
    std::fs::write(&file, format!("{text}\n[output]\nformat = \"{format}\"\nfigures = false\nreplay = false\n"))
        .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_herd"))
        .args(["run", file.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn parquet_tables_hold_the_csv_tables_at_full_precision() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    for (name, tables) in [
        ("traffic", &["leaders", "followers", "metrics", "reference", "obstacles", "path", "paths", "replans"][..]),
        ("unknown", &["metrics", "path", "paths", "replans"][..]),
    ] {
        let scenario = root.join("scenarios").join(format!("{name}.toml"));
        let (csv, pq, pq2) = (
            dir.path().join(format!("{name}-csv")),
            dir.path().join(format!("{name}-pq")),
            dir.path().join(format!("{name}-pq2")),
        );
        run(&scenario, "csv", &csv);
        run(&scenario, "parquet", &pq);
        run(&scenario, "parquet", &pq2);
        for table in tables {
            let (c_names, c_rows) = read_table(&csv.join(format!("{table}.csv"))).unwrap();
            let (p_names, p_rows) = read_table(&pq.join(format!("{table}.parquet"))).unwrap();
            assert_eq!(c_names, p_names, "{name}/{table}");
            assert_eq!(c_rows.len(), p_rows.len(), "{name}/{table}");
            assert!(!csv.join(format!("{table}.parquet")).exists() && !pq.join(format!("{table}.csv")).exists());
            for (r, (c, p)) in c_rows.iter().zip(&p_rows).enumerate() {
                for (k, (a, b)) in c.iter().zip(p).enumerate() {
                    match (a.parse::<f64>(), b.parse::<f64>()) {
                        (Ok(x), Ok(y)) => {
                            let tol = 5.1e-7 * (1.0 + y.abs());
                            assert!(
                                (x - y).abs() <= tol || (x.is_infinite() && x == y),
                                "{name}/{table} row {r} {}: {a} vs {b}",
                                c_names[k]
                            );
                        }
                        _ => assert_eq!(a, b, "{name}/{table} row {r} {}", c_names[k]),
                    }
                }
            }
            let bytes = |d: &Path| std::fs::read(d.join(format!("{table}.parquet"))).unwrap();
            assert_eq!(bytes(&pq), bytes(&pq2), "{name}/{table}: reruns differ");
        }
    }
}
