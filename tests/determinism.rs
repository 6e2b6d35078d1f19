//! Same scenario file + same seed ⇒ byte-identical output files. The one value allowed to
//! differ is `summary.json`'s `wall_time_s` (a measurement of the machine, not of the run).

mod common;

use std::path::Path;
use std::process::Command;

fn run(scenario: &Path, out: &Path) {
    let status = Command::new(env!("CARGO_BIN_EXE_herd"))
        .args(["run", scenario.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(status.success());
}

#[test]
fn same_scenario_and_seed_give_byte_identical_outputs() {
    let dir = tempfile::tempdir().unwrap();
    // A short version of the paper scenario with figures and replay on.
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml")).unwrap();
    let text = format!("{text}\n[sim]\nt_max_s = 3.0\nseed = 7\n[leaders]\ninit_perturbation_m = 0.05\n");
    let scenario = dir.path().join("short.toml");
    std::fs::write(&scenario, text).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run(&scenario, &a);
    run(&scenario, &b);
    let names = common::output_names(&a);
    for expected in [
        "errors.png",
        "errors.svg",
        "followers.csv",
        "leaders.csv",
        "metrics.csv",
        "path.csv",
        "replay.html",
        "scenario.toml",
        "snapshots.png",
        "snapshots.svg",
        "summary.json",
        "virtual.svg",
    ] {
        assert!(names.iter().any(|n| n == expected), "{expected} missing from {names:?}");
    }
    assert!(!names.iter().any(|n| n.ends_with(".partial")), "temporary files left: {names:?}");
    for name in &names {
        let (x, y) = (std::fs::read(a.join(name)).unwrap(), std::fs::read(b.join(name)).unwrap());
        let (x, y) = (common::without_wall_time(name, &x), common::without_wall_time(name, &y));
        assert!(x == y, "{name} differs between two runs of the same scenario and seed");
    }
    // A different seed changes the perturbed initial state, hence the data.
    let other = dir.path().join("other.toml");
    std::fs::write(&other, std::fs::read_to_string(&scenario).unwrap().replace("seed = 7", "seed = 8")).unwrap();
    let c = dir.path().join("c");
    run(&other, &c);
    assert_ne!(std::fs::read(a.join("leaders.csv")).unwrap(), std::fs::read(c.join("leaders.csv")).unwrap());
}
