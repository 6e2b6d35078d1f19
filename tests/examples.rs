//! The examples in `examples/` are the API's documentation: each is run here and its output
//! checked against what `herd run` writes for the same scenario.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// An example built by `cargo test` next to this test's binary (`target/<profile>/examples/`).
fn example(name: &str) -> Command {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(Path::parent).expect("target/<profile>/deps/..").join("examples");
    let path = dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(path.exists(), "{} not built (cargo test builds the examples)", path.display());
    Command::new(path)
}

fn ok(out: Output, what: &str) -> String {
    assert!(out.status.success(), "{what} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

fn herd_run(scenario: &Path, dir: &Path) {
    let out = Command::new(env!("CARGO_BIN_EXE_herd"))
        .args(["run", scenario.to_str().unwrap(), "-o", dir.to_str().unwrap(), "--no-figures", "--no-replay"])
        .output()
        .unwrap();
    ok(out, "herd run");
}

fn status_of(dir: &Path) -> String {
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    s["status"].as_str().unwrap().to_owned()
}

#[test]
fn step_by_step_prints_followers_csv_rows_at_whole_seconds() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = root().join("scenarios/paper.toml");
    herd_run(&scenario, tmp.path());
    let stdout = ok(example("step_by_step").arg(&scenario).output().unwrap(), "step_by_step");
    let csv = std::fs::read_to_string(tmp.path().join("followers.csv")).unwrap();
    let expected: Vec<String> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').take(4).collect::<Vec<_>>().join(","))
        .filter(|l| l.split(',').next().unwrap().parse::<f64>().unwrap().fract() == 0.0)
        .collect();
    let mut lines = stdout.lines();
    assert_eq!(lines.next(), Some("t,id,x,y"));
    let rows: Vec<&str> = lines.clone().filter(|l| !l.starts_with('#')).collect();
    assert!(rows.len() >= 20 * 20, "{} rows", rows.len());
    assert_eq!(rows, expected, "rows differ from followers.csv at whole seconds");
    assert_eq!(stdout.lines().last().unwrap(), format!("# status {}", status_of(tmp.path())));
}

#[test]
fn custom_planner_writes_the_standard_outputs_and_refuses_a_blocked_line() {
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join("straight");
    let scenario = root().join("scenarios/open-field.toml");
    let stdout = ok(example("custom_planner").arg(&scenario).arg(&out_dir).output().unwrap(), "custom_planner");
    assert!(stdout.contains("goal_reached"), "{stdout}");
    for f in [
        "leaders.csv",
        "followers.csv",
        "metrics.csv",
        "path.csv",
        "scenario.toml",
        "snapshots.svg",
        "errors.png",
        "replay.html",
        "summary.json",
    ] {
        assert!(out_dir.join(f).is_file(), "{f} missing");
    }
    let resolved = std::fs::read_to_string(out_dir.join("scenario.toml")).unwrap();
    assert!(resolved.contains("kind = \"straight-line\""), "{resolved}");
    // The planned path is the straight segment from start to goal.
    let path = std::fs::read_to_string(out_dir.join("path.csv")).unwrap();
    let pts: Vec<(f64, f64)> = path
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[1], v[2])
        })
        .collect();
    let (a, b) = (pts[0], pts[pts.len() - 1]);
    for &(x, y) in &pts {
        let cross = (b.0 - a.0) * (y - a.1) - (b.1 - a.1) * (x - a.0);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        assert!((cross / len).abs() < 1e-6, "({x}, {y}) is off the segment from {a:?} to {b:?}");
    }
    // The paper's straight line crosses obstacles: a clear error, exit status 1, no summary.
    let blocked = tmp.path().join("blocked");
    let out = example("custom_planner").arg(root().join("scenarios/paper.toml")).arg(&blocked).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("straight segment") && stderr.contains("clearance"), "{stderr}");
    assert!(!blocked.join("summary.json").exists());
}

#[test]
fn custom_sink_prints_the_mean_follower_speed_of_every_frame() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = root().join("scenarios/paper.toml");
    herd_run(&scenario, tmp.path());
    let stdout = ok(example("custom_sink").arg(&scenario).output().unwrap(), "custom_sink");
    let followers = std::fs::read_to_string(tmp.path().join("followers.csv")).unwrap();
    let mut by_time: Vec<(String, f64, usize)> = Vec::new();
    for l in followers.lines().skip(1) {
        let v: Vec<&str> = l.split(',').collect();
        let speed = v[4].parse::<f64>().unwrap().hypot(v[5].parse::<f64>().unwrap());
        match by_time.last_mut() {
            Some((t, sum, n)) if t == v[0] => {
                *sum += speed;
                *n += 1;
            }
            _ => by_time.push((v[0].to_owned(), speed, 1)),
        }
    }
    let mut lines = stdout.lines();
    assert_eq!(lines.next(), Some("t,mean_speed_mps"));
    let rows: Vec<&str> = lines.clone().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows.len(), by_time.len(), "one line per recorded frame");
    for (row, (t, sum, n)) in rows.iter().zip(&by_time) {
        let (rt, mean) = row.split_once(',').unwrap();
        assert_eq!(rt, t);
        // followers.csv rounds each velocity to 1 µm/s.
        assert!((mean.parse::<f64>().unwrap() - sum / *n as f64).abs() < 2e-6, "{row} vs {}", sum / *n as f64);
    }
    assert_eq!(stdout.lines().last().unwrap(), format!("# status {}", status_of(tmp.path())));
}
