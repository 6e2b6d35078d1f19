//! Inputs that used to crash the program, hang it or pass unnoticed (issue 12): each is now a
//! clear error with exit status 2 that names the key, its line and column, before anything
//! is allocated or written; a batch survives any one run failing; a batch expands only what
//! it needs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn herd(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_herd"));
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("run herd")
}

const BASE: &str = "[world]\nbounds = [[-2.0, -3.0], [12.0, 3.0]]\n[start]\nposition = [0.0, 0.0]\n[goal]\n\
                    position = [10.0, 0.0]\n";

/// Writes `text` as `name` in `dir`.
fn file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn assert_rejected(out: &Output, fragments: &[&str], what: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{what}: {stderr}");
    for f in fragments {
        assert!(stderr.contains(f), "{what}: {f:?} missing from {stderr}");
    }
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    assert!(stderr.len() < 1200, "{what}: a long message: {stderr}");
}

/// Case 1: a recording that cannot fit (`t_max_s = 1e6`, `every_s = 0.001` with figures) is
/// refused by `herd check` and `herd run` alike, naming the keys, and `herd run` leaves no
/// file behind (it used to abort allocating 80 GB, leaving `.partial` files).
#[test]
fn a_recording_that_cannot_fit_is_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{BASE}[sim]\nt_max_s = 1e6\n[output]\nevery_s = 0.001\n");
    let path = file(dir.path(), "long.toml", &text);
    let out_dir = dir.path().join("out");
    for args in
        [vec!["check", path.to_str().unwrap()], vec!["run", path.to_str().unwrap(), "-o", out_dir.to_str().unwrap()]]
    {
        let out = herd(&args, &[("HERD_MEMORY_BUDGET", "16G")]);
        assert_rejected(
            &out,
            &[
                "long.toml:10:1: key `output.every_s`",
                "more than the 16 GiB available",
                "1000000001 frames",
                "sim.t_max_s",
            ],
            args[0],
        );
    }
    let left: Vec<_> =
        std::fs::read_dir(&out_dir).map(|d| d.flatten().map(|e| e.file_name()).collect()).unwrap_or_default();
    assert!(left.iter().all(|n| n.to_string_lossy().starts_with(".herd")), "files left: {left:?}");
    // The same run without figures and replay fits: the CSV files are streamed.
    let text = text.replace("every_s = 0.001\n", "every_s = 0.001\nfigures = false\nreplay = false\n");
    let path = file(dir.path(), "long-csv.toml", &text);
    let out = herd(&["check", path.to_str().unwrap()], &[("HERD_MEMORY_BUDGET", "16G")]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}

/// Case 1: `followers.count = 10⁷` (allowed) is refused where it does not fit, naming
/// `followers.count` at its line, instead of aborting at 8 GB.
#[test]
fn followers_that_cannot_fit_are_refused_with_their_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{BASE}[followers]\ncount = 10000000\n[output]\nfigures = false\nreplay = false\n");
    let path = file(dir.path(), "many.toml", &text);
    let out = herd(&["check", path.to_str().unwrap()], &[("HERD_MEMORY_BUDGET", "2G")]);
    assert_rejected(
        &out,
        &["many.toml:8:1: key `followers.count`", "10000000 followers", "lower followers.count"],
        "check",
    );
    let out = herd(&["check", path.to_str().unwrap()], &[("HERD_MEMORY_BUDGET", "lots")]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("HERD_MEMORY_BUDGET = \"lots\""));
}

/// Case 1, in a batch: a run that cannot fit is one failed run in `batch.csv`; the batch
/// finishes, and a rerun does not try it again.
#[test]
fn a_batch_survives_a_run_that_cannot_fit() {
    let dir = tempfile::tempdir().unwrap();
    let base = file(dir.path(), "base.toml", &format!("{BASE}[followers]\ncount = 6\n[output]\nevery_s = 0.001\n"));
    let batch = format!(
        "name = \"fit\"\nbase = \"{}\"\nfigures = true\n[sweep]\n\"sim.t_max_s\" = [0.5, 1e6]\n",
        base.file_name().unwrap().to_string_lossy()
    );
    let batch = file(dir.path(), "fit.toml", &batch);
    let out_dir = dir.path().join("out");
    for round in 0..2 {
        let out = herd(
            &["batch", batch.to_str().unwrap(), "-o", out_dir.to_str().unwrap(), "-j", "1"],
            &[("HERD_MEMORY_BUDGET", "8G")],
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "round {round}: {stderr}");
        let csv = std::fs::read_to_string(out_dir.join("batch.csv")).unwrap();
        assert_eq!(csv.lines().count(), 3, "{csv}");
        assert!(csv.lines().nth(2).unwrap().contains(",failed,"), "{csv}");
        if round == 0 {
            assert!(stderr.contains("failed") && stderr.contains("output.every_s"), "{stderr}");
        } else {
            assert!(String::from_utf8_lossy(&out.stdout).contains("skipped 2 already complete"));
        }
    }
}

/// Cases 5 and 6: values that hung the start-up or slipped through are clear errors.
#[test]
fn absurd_values_are_rejected_at_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let offset = "[world]\nbounds = [[1e9, 1e9], [1.00000003e9, 1.00000002e9]]\n[start]\nposition = [1.000000001e9, \
                  1.000000001e9]\n[goal]\nposition = [1.000000016e9, 1.000000006e9]\n";
    let cases: Vec<(String, Vec<&str>)> = vec![
        // A world far from the origin: every mesh would be degenerate in f64.
        (offset.to_owned(), vec![":2:12: key `world.bounds[0][0]`", "within ±1e6 m", "got 1e9"]),
        // A grid over the cell limit names the resolution (given the memory, it is the grid's
        // own limit that refuses it).
        (
            format!("{BASE}[planner]\nkind = \"a-star\"\nresolution_m = 0.0001\n"),
            vec![":9:1: key `planner.resolution_m`", "50000000 cells"],
        ),
        // A duplicated key is named.
        (format!("{BASE}[leaders]\ncount = 10\ncount = 12\n"), vec![":9:1: key `leaders.count`", "duplicate key"]),
        // A perturbation that folds the first mesh: rejected by check as by run, at its line.
        (
            format!("{BASE}[leaders]\ninit_perturbation_m = 0.9\n"),
            vec![":8:1: key `leaders.init_perturbation_m`", "not strictly convex"],
        ),
        // A key the file does not set (sim.dt_s) blamed at the key it does set.
        (
            format!("{BASE}[leaders]\nstiffness = 1e9\n"),
            vec![":8:1: key `sim.dt_s`", "2.689e-5 s", "the place shown is `leaders.stiffness`"],
        ),
        // Tiny and huge values print short.
        (format!("{BASE}[sim]\ndt_s = -1e-308\n"), vec![":8:1: key `sim.dt_s`", "got -1e-308"]),
        (BASE.replace("[goal]\n", "[goal]\nradius = 1e300\n"), vec![":6:1: key `goal.radius`", "got 1e300"]),
        // serde's own messages too (it prints 1e308 with 309 digits).
        (format!("{BASE}[leaders]\ncount = 1e308\n"), vec![":8:", "key `leaders.count`", "floating point `1e308`"]),
        // Found by tests/mutations.rs: a seed TOML cannot write back (the batch panicked on it).
        (
            format!("{BASE}[sim]\nseed = 9223372036854775808\n"),
            vec![":8:1: key `sim.seed`", "must be <= 9223372036854775807"],
        ),
        // The goal on the start (planning failed with exit 1).
        (
            BASE.replace("position = [10.0, 0.0]", "position = [0.0, 0.0]"),
            vec![":6:1: key `goal.position`", "coincides with the start"],
        ),
        // Spacings that fold the meshes or overflow (blamed on init_perturbation_m, or exit 1).
        (
            format!("{BASE}[leaders]\nspacing_m = 1e-300\n"),
            vec![":8:1: key `leaders.spacing_m`", "must be >= 0.001 m, got 1e-300"],
        ),
        (
            format!("{BASE}[leaders]\nspacing_m = 1e308\n"),
            vec![":8:1: key `leaders.spacing_m`", "must be <= 10000 m, got 1e308"],
        ),
        // Planner lengths beyond any world.
        (format!("{BASE}[planner]\nmargin_m = 1e9\n"), vec![":8:1: key `planner.margin_m`", "got 1e9"]),
        (
            format!("{BASE}[planner]\nmax_smoothing_iterations = 18446744073709551615\n"),
            vec![":8:1: key `planner.max_smoothing_iterations`"],
        ),
    ];
    for (i, (text, fragments)) in cases.iter().enumerate() {
        let path = file(dir.path(), &format!("case{i}.toml"), text);
        let out_dir = dir.path().join(format!("out{i}"));
        for args in [
            vec!["check", path.to_str().unwrap()],
            vec!["run", path.to_str().unwrap(), "-o", out_dir.to_str().unwrap()],
        ] {
            let out = herd(&args, &[("HERD_MEMORY_BUDGET", "1T")]);
            assert_rejected(&out, fragments, &format!("{} case {i}", args[0]));
            assert!(!out_dir.join("summary.json").exists());
        }
    }
}

/// Case 5: a sweep of 10⁶ runs expands lazily: a shard builds and validates only its own
/// runs (one thousandth here), and a sweep beyond the batch limit is refused at `[sweep]`.
#[test]
fn a_shard_of_a_million_run_sweep_expands_only_its_runs() {
    let dir = tempfile::tempdir().unwrap();
    file(dir.path(), "base.toml", &format!("{BASE}[followers]\ncount = 4\n"));
    let values = |n: usize, scale: f64| {
        (0..n).map(|i| format!("{:.1}", 100.0 + scale * i as f64)).collect::<Vec<_>>().join(", ")
    };
    let batch = format!(
        "name = \"million\"\nbase = \"base.toml\"\n[sweep]\n\"leaders.stiffness\" = [{}]\n\"sim.t_max_s\" = [{}]\n",
        values(1000, 1.0),
        values(1000, 0.1)
    );
    let path = file(dir.path(), "million.toml", &batch);
    let plan = herd_sim::load_batch_shard(&path, &Default::default(), Some("7/1000".parse().unwrap())).unwrap();
    assert_eq!(plan.total, 1_000_000);
    assert_eq!(plan.runs.len(), 1000);
    assert!(plan.runs.iter().all(|r| r.index % 1000 == 7));
    // The run a shard built is the run the whole batch builds.
    let first = &plan.runs[0];
    assert_eq!(first.index, 7);
    assert_eq!(first.levels.as_deref(), Some(&[0, 7][..]));

    // `herd check` does the same for a batch file.
    let out = herd(&["check", path.to_str().unwrap(), "--shard", "7/1000"], &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(stdout.trim(), "batch `million`: 1000000 runs valid (shard 7/1000: 1000 runs)");
    for bundled in ["scenarios/batches/gain-sweep.toml", "scenarios/batches/bench-60.toml"] {
        let out = herd(&["check", bundled], &[]);
        assert!(out.status.success(), "{bundled}: {}", String::from_utf8_lossy(&out.stderr));
    }

    let huge = format!(
        "base = \"base.toml\"\n[sweep]\n\"leaders.stiffness\" = [{}]\n\"sim.t_max_s\" = [{}]\n\"sim.seed\" = [{}]\n",
        values(1000, 1.0),
        values(1000, 0.1),
        (0..100).map(|i| i.to_string()).collect::<Vec<_>>().join(", ")
    );
    let path = file(dir.path(), "huge.toml", &huge);
    let out = herd(&["batch", path.to_str().unwrap(), "--shard", "0/1000"], &[]);
    assert_rejected(&out, &["huge.toml:2:2: key `sweep`", "more than the 1000000 runs"], "huge sweep");
}

/// Case 5: a ladder of 100 000 leaders (allowed) is checked in bounded time: the stability
/// analysis no longer needs O(M²) work.
#[test]
fn a_huge_ladder_is_checked_without_hanging() {
    let dir = tempfile::tempdir().unwrap();
    // The ladder trails 25 km behind the start, outside the bounds (not obstacles for leaders).
    let text = &format!(
        "{BASE}[leaders]\ncount = 100000\nspacing_m = 0.5\n[followers]\ncount = 10\n[output]\nfigures = false\nreplay = false\n"
    );
    let path = file(dir.path(), "long-ladder.toml", text);
    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_herd"))
        .args(["check", path.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Generous: this is a hang detector, not a timing test (it takes about a second).
    let limit = Duration::from_secs(300);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            panic!("herd check of 100 000 leaders still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert!(status.success(), "{stderr}");
}

/// Ctrl-C during a batch says how many runs are complete and that a rerun resumes; the
/// rerun then finishes the batch.
#[cfg(unix)]
#[test]
fn an_interrupted_batch_says_what_is_complete_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    // Runs of about 3 s each: the signal comes before the last.
    file(dir.path(), "base.toml", &format!("{BASE}[followers]\ncount = 4000\n"));
    let batch = "name = \"stop\"\nbase = \"base.toml\"\nseeds = [1, 2, 3, 4]\n";
    let path = file(dir.path(), "stop.toml", batch);
    let out_dir = dir.path().join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_herd"))
        .args(["batch", path.to_str().unwrap(), "-j", "1", "-o", out_dir.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the first run to finish, then interrupt.
    let started = Instant::now();
    while std::fs::read_dir(out_dir.join("runs"))
        .map(|d| d.flatten().filter(|e| e.path().join("summary.json").exists()).count())
        .unwrap_or(0)
        == 0
    {
        assert!(started.elapsed() < Duration::from_secs(120), "no run finished");
        std::thread::sleep(Duration::from_millis(20));
    }
    let killed = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted: ") && stderr.contains(" of 4 runs are complete"), "{stderr}");
    assert!(stderr.contains("to resume"), "{stderr}");
    let out = herd(&["batch", path.to_str().unwrap(), "-o", out_dir.to_str().unwrap()], &[]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("already complete"));
    assert_eq!(std::fs::read_to_string(out_dir.join("batch.csv")).unwrap().lines().count(), 5);
}
