//! A table of broken scenario files: each must give a clear message naming the file, the key
//! and the problem, and exit with status 2 (invalid input) — never a panic, never output.

use std::path::Path;
use std::process::Command;

/// (file under tests/bad_scenarios/, fragments the error message must contain)
const CASES: &[(&str, &[&str])] = &[
    ("unknown_key.toml", &["unknown_key.toml:2:1", "key `world.colour`", "unknown field `colour`"]),
    ("wrong_type.toml", &["wrong_type.toml:6:", "key `world.obstacles[0].radius`", "invalid type"]),
    ("negative_radius.toml", &["negative_radius.toml:6:1", "key `world.obstacles[0].radius`", "must be > 0, got -1"]),
    ("nan_radius.toml", &["nan_radius.toml:6:1", "key `world.obstacles[0].radius`", "finite"]),
    ("missing_goal.toml", &["missing_goal.toml", "missing field `goal`"]),
    ("bounds_unordered.toml", &["bounds_unordered.toml:2:1", "key `world.bounds`", "below and left"]),
    (
        "self_intersecting_polygon.toml",
        &[
            "self_intersecting_polygon.toml:5:1",
            "key `world.obstacles[0].points`",
            "self-intersecting: edge 0 (points 0→1) and edge 2 (points 2→3) meet at (5, 1.75)",
        ],
    ),
    ("zero_area_polygon.toml", &["zero_area_polygon.toml:5:1", "key `world.obstacles[0].points`", "(nearly) zero"]),
    (
        "track_times_decrease.toml",
        &["track_times_decrease.toml:7:", "key `world.obstacles[0].track[2][0]`", "times must increase: 3 s after 4 s"],
    ),
    ("unknown_knowledge.toml", &["unknown_knowledge.toml:8:", "key `planner.knowledge`", "`full` or `sensed`"]),
    (
        "start_at_wall.toml",
        &["start_at_wall.toml:5:1", "key `start.position`", "0.300 m from the top wall (world.bounds_are_walls)"],
    ),
    (
        "body_in_obstacle.toml",
        &[
            "body_in_obstacle.toml:9:1",
            "key `start.position`",
            "the spring between leaders 4 and 6 touches obstacle world.obstacles[0]",
        ],
    ),
    (
        "post_inside_body.toml",
        &["post_inside_body.toml:9:1", "key `start.position`", "obstacle world.obstacles[0] lies between its rails"],
    ),
    ("walls_not_bool.toml", &["walls_not_bool.toml:3:", "key `world.bounds_are_walls`", "expected a boolean"]),
    (
        "key_not_for_shape.toml",
        &["key_not_for_shape.toml:7:1", "key `world.obstacles[0].half_extents`", "not used by shape = \"circle\""],
    ),
    (
        "start_in_obstacle.toml",
        &["start_in_obstacle.toml:8:1", "key `start.position`", "inside obstacle world.obstacles[0]"],
    ),
    ("goal_outside_bounds.toml", &["goal_outside_bounds.toml:10:1", "key `goal.position`", "outside the world bounds"]),
    ("unknown_planner.toml", &["unknown_planner.toml:12:1", "key `planner.kind`", "rrt-connect"]),
    ("odd_leaders.toml", &["odd_leaders.toml:12:1", "key `leaders.count`", "7"]),
    ("unknown_law.toml", &["unknown_law.toml:12:", "key `followers.law`", "magic"]),
    ("every_not_multiple.toml", &["every_not_multiple.toml:12:1", "key `output.every_s`", "multiple of sim.dt_s"]),
    ("negative_dt.toml", &["negative_dt.toml:12:1", "key `sim.dt_s`", "must be > 0, got -0.001"]),
    ("bad_syntax.toml", &["bad_syntax.toml:1:"]),
    ("extra_array_element.toml", &["extra_array_element.toml:4:", "key `start.position`", "2 numbers"]),
    ("empty.toml", &["empty.toml", "missing field `world`"]),
];

fn herd(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_herd")).args(args).output().expect("run herd")
}

#[test]
fn every_broken_file_is_rejected_with_its_key_and_exit_code_2() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenarios");
    let mut listed: Vec<&str> = CASES.iter().map(|c| c.0).collect();
    listed.sort_unstable();
    let mut on_disk: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    on_disk.sort_unstable();
    assert_eq!(listed, on_disk, "every file in tests/bad_scenarios has a row in CASES");
    let mut failures = vec![];
    for (file, fragments) in CASES {
        let path = dir.join(file);
        for cmd in ["check", "plan"] {
            let out_dir = tempfile::tempdir().unwrap();
            let out = herd(
                &[cmd, path.to_str().unwrap(), "-o", out_dir.path().to_str().unwrap()]
                    [..if cmd == "check" { 2 } else { 4 }],
            );
            let stderr = String::from_utf8_lossy(&out.stderr);
            if out.status.code() != Some(2) {
                failures.push(format!("{cmd} {file}: exit {:?}, stderr: {stderr}", out.status.code()));
            }
            for f in fragments.iter() {
                if !stderr.contains(f) {
                    failures.push(format!("{cmd} {file}: message lacks {f:?}: {stderr}"));
                }
            }
            if stderr.contains("panicked") || !out.stdout.is_empty() {
                failures.push(format!("{cmd} {file}: panicked or printed output"));
            }
            assert!(std::fs::read_dir(out_dir.path()).unwrap().next().is_none(), "{cmd} {file} wrote output");
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn an_unwritable_output_folder_is_a_clear_error_said_once() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not-a-folder");
    std::fs::write(&file, "x").unwrap();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml");
    let out = herd(&["run", scenario.to_str().unwrap(), "-o", file.join("sub").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("not-a-folder/sub") && stderr.contains("writing output"), "{stderr}");
    assert_eq!(stderr.matches("Not a directory").count(), 1, "cause repeated: {stderr}");
    assert!(!stderr.contains("panicked"));
}

#[test]
fn missing_file_is_a_clear_error() {
    let out = herd(&["check", "no/such/scenario.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no/such/scenario.toml: cannot read scenario"), "{stderr}");
}

#[test]
fn unreachable_goal_fails_with_exit_1_and_leaves_no_files() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/unreachable.toml");
    for kind in ["a-star", "dijkstra", "potential-field"] {
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace("clearance_m = 0.5", &format!("clearance_m = 0.5\nkind = \"{kind}\""));
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("wall.toml");
        std::fs::write(&file, text).unwrap();
        let out_dir = dir.path().join("out");
        let out = herd(&["plan", file.to_str().unwrap(), "-o", out_dir.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{kind}: {stderr}");
        assert!(stderr.contains("wall.toml") && stderr.contains(kind), "{kind}: {stderr}");
        assert!(stderr.contains("unreachable") || stderr.contains("local minimum"), "{kind}: {stderr}");
        assert_eq!(
            stderr.matches("goal unreachable").count().max(stderr.matches("local minimum").count()),
            1,
            "{kind}: cause repeated: {stderr}"
        );
        assert!(!out_dir.join("path.csv").exists() && !out_dir.join("path.svg").exists());
    }
}

/// Values that used to crash, hang or pass unnoticed are clear errors with exit status 2.
#[test]
fn hostile_values_are_clear_errors_with_exit_code_2() {
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml");
    let paper = paper.to_str().unwrap();
    let cases: [(&[&str], &[&str]); 3] = [
        (&["bench", paper, "--t-max-s", "nan"], &["--t-max-s NaN", "key `sim.t_max_s`", "finite"]),
        (&["bench", paper, "--t-max-s", "1e308"], &["--t-max-s 1e308", "key `sim.dt_s`", "too many"]),
        (&["batch", "scenarios/batches/gain-sweep.toml", "-j", "100000"], &["--jobs", "1..=1024"]),
    ];
    for (args, fragments) in cases {
        let out = herd(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "herd {args:?}: {stderr}");
        for f in fragments {
            assert!(stderr.contains(f), "herd {args:?}: {f:?} missing from {stderr}");
        }
        assert!(stderr.len() < 400, "herd {args:?}: a long message: {stderr}");
    }
    // An input that never ends is refused after a bounded read.
    #[cfg(unix)]
    {
        let out = herd(&["check", "/dev/zero"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("/dev/zero") && stderr.contains("larger than 16 MiB"), "{stderr}");
    }
    // A mass that overflows the stability analysis names the key instead of running.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tiny-mass.toml");
    let text = "[world]\nbounds = [[-2.0, -3.0], [12.0, 3.0]]\n[start]\nposition = [0.0, 0.0]\n[goal]\n\
                position = [10.0, 0.0]\n[leaders]\nmass_kg = 1e-308\n";
    std::fs::write(&file, text).unwrap();
    let out = herd(&["run", file.to_str().unwrap(), "-o", dir.path().join("out").to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("key `leaders.mass_kg`") && stderr.contains("stability limit"), "{stderr}");
}

/// `herd check` runs the start-up of `herd run` (one code path): what `herd run` would reject
/// before its first step, `herd check` rejects, with the file, line and column of the key.
#[test]
fn check_rejects_what_run_rejects_at_start() {
    let dir = tempfile::tempdir().unwrap();
    let base = "[world]\nbounds = [[-2.0, -3.0], [12.0, 3.0]]\n[start]\nposition = [0.0, 0.0]\n[goal]\n\
                position = [10.0, 0.0]\n";
    let cases: [(&str, &[&str]); 4] = [
        // A time step far above the stability limit of a very stiff ladder (short number).
        ("[leaders]\nstiffness = 1e9\n", &["key `sim.dt_s`", "stability limit 2.689e-5 s"]),
        // A stability analysis that overflows, located at its line.
        ("[leaders]\nmass_kg = 1e-308\n", &[":8:1: key `leaders.mass_kg`", "stability limit"]),
        // Names that cannot name a folder on any file system.
        ("name = \"a\\u0000b\"\n", &["key `name`", "control"]),
        ("name = \"\\u001b[31mred\"\n", &["key `name`", "control"]),
    ];
    for (i, (extra, fragments)) in cases.iter().enumerate() {
        let file = dir.path().join(format!("case{i}.toml"));
        let text = if extra.starts_with("name") { format!("{extra}{base}") } else { format!("{base}{extra}") };
        std::fs::write(&file, text).unwrap();
        for cmd in ["check", "run"] {
            let out_dir = dir.path().join(format!("out{i}"));
            let out = herd(
                &[cmd, file.to_str().unwrap(), "-o", out_dir.to_str().unwrap()][..if cmd == "check" { 2 } else { 4 }],
            );
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "herd {cmd} case {i}: {stderr}");
            for f in *fragments {
                assert!(stderr.contains(f), "herd {cmd} case {i}: {f:?} missing from {stderr}");
            }
            assert!(!out_dir.join("summary.json").exists());
        }
    }
    let long = format!("name = \"{}\"\n{base}", "x".repeat(300));
    let file = dir.path().join("long.toml");
    std::fs::write(&file, long).unwrap();
    let out = herd(&["check", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("key `name`"));
}
