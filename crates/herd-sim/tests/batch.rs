//! Batch runs: expansion, validation before anything runs, reproduction of a member alone,
//! resume after deleted or half-written files and after SIGKILL, shards whose union is the
//! whole batch, and failed runs recorded without stopping the batch.

use herd_sim::batch::{BatchObserver, BatchRun, FailureKind, RunOutcome, read_outcome, run_dir};
use herd_sim::{BatchOptions, Shard, load_batch, load_scenario, merge_batch, run_batch, run_scenario};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant, SystemTime};

/// A short version of the paper scenario, written as `base.toml` in `dir`.
fn write_base(dir: &Path, t_max_s: f64) {
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let text = std::fs::read_to_string(paper).unwrap();
    std::fs::write(dir.join("base.toml"), format!("{text}\n[sim]\nt_max_s = {t_max_s}\n")).unwrap();
}

fn write_batch(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("b.toml");
    std::fs::write(&path, body).unwrap();
    path
}

const SWEEP: &str = r#"
name = "t"
base = "base.toml"
seeds = [1, 2]
[sweep]
"leaders.stiffness" = [150, 200.0]
"followers.law" = ["lloyd", "tvd-d1"]
[[cases]]
"followers.count" = 12
"#;

#[path = "../../../tests/common/mod.rs"]
mod common;

/// `batch.csv` without its last field (wall_time_s) on every line.
fn without_wall_time(csv: &str) -> Vec<u8> {
    common::without_wall_time("batch.csv", csv.as_bytes())
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn mtime(path: &Path) -> SystemTime {
    std::fs::metadata(path).unwrap().modified().unwrap()
}

#[test]
fn expansion_is_ordered_with_stable_ids_named_after_themselves() {
    let dir = tempfile::tempdir().unwrap();
    write_base(dir.path(), 1.0);
    let batch = write_batch(dir.path(), SWEEP);
    let plan = load_batch(&batch).unwrap();
    // 2 stiffnesses × 2 laws × 2 seeds, then the case once per seed.
    assert_eq!(plan.runs.len(), 10);
    let columns: Vec<String> = plan.columns.iter().map(|k| k.to_string()).collect();
    assert_eq!(columns, ["leaders.stiffness", "followers.law", "followers.count"]);
    let expect =
        [(150.0, "lloyd", 1), (150.0, "lloyd", 2), (150.0, "tvd-d1", 1), (150.0, "tvd-d1", 2), (200.0, "lloyd", 1)];
    for (run, (k, law, seed)) in plan.runs.iter().zip(expect) {
        let c = &run.scenario.config;
        assert_eq!((c.leaders.stiffness, c.sim.seed, run.seed), (k, seed, seed));
        assert_eq!(toml::Value::try_from(&c.followers.law).unwrap().as_str(), Some(law));
        assert_eq!(run.case, None);
    }
    let case = &plan.runs[8];
    assert_eq!((case.case, case.scenario.config.followers.count, case.seed), (Some(0), 12, 1));
    // The case keeps the base's values of the swept keys (shown in its row).
    assert_eq!(case.values[0], Some(toml::Value::Float(200.0)));
    for (i, run) in plan.runs.iter().enumerate() {
        assert_eq!(run.index, i);
        assert_eq!(run.id.len(), 12);
        assert!(run.id.chars().all(|c| c.is_ascii_hexdigit()));
        assert_eq!(run.scenario.config.name, run.id);
        assert!(!run.scenario.config.output.figures && !run.scenario.config.output.replay, "figures off by default");
    }
    let mut ids: Vec<&str> = plan.runs.iter().map(|r| r.id.as_str()).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), 10, "ids are unique");
    // Stable: the same file gives the same ids; a value written as an integer or a float is
    // the same run; another base value changes every id.
    let again = load_batch(&batch).unwrap();
    assert!(plan.runs.iter().zip(&again.runs).all(|(a, b)| a.id == b.id));
    let floats = write_batch(dir.path(), &SWEEP.replace("[150, 200.0]", "[150.0, 200]"));
    assert!(plan.runs.iter().zip(&load_batch(&floats).unwrap().runs).all(|(a, b)| a.id == b.id));
    write_base(dir.path(), 2.0);
    let other = load_batch(&batch).unwrap();
    assert!(plan.runs.iter().zip(&other.runs).all(|(a, b)| a.id != b.id));
}

#[test]
fn batch_member_alone_gives_the_same_bytes_and_the_batch_files_are_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    write_base(dir.path(), 1.5);
    let batch = write_batch(dir.path(), SWEEP);
    let plan = load_batch(&batch).unwrap();
    let out = dir.path().join("out");
    let report =
        run_batch(&plan, &out, &BatchOptions { jobs: 2, shard: None, ..BatchOptions::default() }, &()).unwrap();
    assert_eq!((report.total, report.ran, report.skipped), (10, 10, 0));
    assert!(report.missing.is_empty());
    for name in ["batch.csv", "batch.json", "sweep.svg"] {
        assert!(out.join(name).is_file(), "{name}");
    }
    let csv = read(&out.join("batch.csv"));
    let header = csv.lines().next().unwrap();
    assert!(
        header
            .starts_with("id,seed,case,leaders.stiffness,followers.law,followers.count,status,error,sim_time_s,steps,")
    );
    assert!(header.ends_with(",wall_time_s"));
    for metric in [
        "tracking_error_max_m",
        "coverage_error_final",
        "max_strain",
        "min_leader_clearance_m",
        "max_followers_outside",
    ] {
        assert!(header.contains(metric), "{metric}");
    }
    assert_eq!(csv.lines().count(), 11);
    assert!(csv.lines().nth(1).unwrap().contains(",150.0,lloyd,20,time_limit,,"), "{csv}");

    // `herd run <run dir>/scenario.toml` (load + run, as the CLI does) reproduces a member.
    let member = &plan.runs[5];
    let member_dir = run_dir(&out, &member.id);
    let alone = dir.path().join("alone");
    let loaded = load_scenario(&member_dir.join("scenario.toml")).unwrap();
    assert_eq!(loaded.config, member.scenario.config);
    run_scenario(&loaded, &alone, herd_sim::RunMode::Full, &mut ()).unwrap();
    let names = common::output_names(&member_dir);
    assert_eq!(
        names,
        [
            "followers.csv",
            "leaders.csv",
            "metrics.csv",
            "path.csv",
            "paths.csv",
            "reference.csv",
            "replans.csv",
            "scenario.toml",
            "summary.json"
        ]
    );
    for name in &names {
        let (a, b) = (read(&member_dir.join(name)), read(&alone.join(name)));
        let strip = |t: &str| common::without_wall_time(name, t.as_bytes());
        assert!(strip(&a) == strip(&b), "{name} differs between the batch member and the run alone");
    }

    // Assembling again gives the same bytes (wall times are read back from the runs).
    let (csv0, json0, svg0) = (csv, read(&out.join("batch.json")), read(&out.join("sweep.svg")));
    merge_batch(&plan, &out).unwrap();
    assert_eq!(csv0, read(&out.join("batch.csv")));
    assert_eq!(json0, read(&out.join("batch.json")));
    assert_eq!(svg0, read(&out.join("sweep.svg")));
    assert!(svg0.contains("leaders.stiffness") && svg0.contains("tvd-d1"));
}

#[test]
fn resume_redoes_only_incomplete_runs() {
    let dir = tempfile::tempdir().unwrap();
    write_base(dir.path(), 1.0);
    let batch = write_batch(dir.path(), SWEEP);
    let plan = load_batch(&batch).unwrap();
    let out = dir.path().join("out");
    run_batch(&plan, &out, &BatchOptions { jobs: 2, shard: None, ..BatchOptions::default() }, &()).unwrap();
    let before = read(&out.join("batch.csv"));
    let summaries: Vec<PathBuf> = plan.runs.iter().map(|r| run_dir(&out, &r.id).join("summary.json")).collect();
    let times: Vec<SystemTime> = summaries.iter().map(|p| mtime(p)).collect();

    // Run 2: summary deleted. Run 6: killed mid-write (a temporary file, no summary).
    // Run 7: a corrupt summary. Run 4: a summary of another run (foreign id).
    std::fs::remove_file(&summaries[2]).unwrap();
    let d6 = run_dir(&out, &plan.runs[6].id);
    std::fs::remove_file(&summaries[6]).unwrap();
    std::fs::write(d6.join(".leaders.csv.partial"), "t,id,x\n0,1,").unwrap();
    std::fs::write(&summaries[7], "{\"name\": ").unwrap();
    std::fs::copy(&summaries[0], &summaries[4]).unwrap();
    std::thread::sleep(Duration::from_millis(20));

    let report =
        run_batch(&plan, &out, &BatchOptions { jobs: 2, shard: None, ..BatchOptions::default() }, &()).unwrap();
    assert_eq!((report.ran, report.skipped), (4, 6));
    for (i, p) in summaries.iter().enumerate() {
        assert!(p.is_file());
        let redone = [2, 4, 6, 7].contains(&i);
        assert_eq!(mtime(p) != times[i], redone, "run {i}: redone = {redone}");
    }
    assert!(!d6.join(".leaders.csv.partial").exists(), "the incomplete folder was cleared");
    assert_eq!(without_wall_time(&before), without_wall_time(&read(&out.join("batch.csv"))));
    // Nothing left to do.
    let report =
        run_batch(&plan, &out, &BatchOptions { jobs: 1, shard: None, ..BatchOptions::default() }, &()).unwrap();
    assert_eq!((report.ran, report.skipped), (0, 10));
}

#[test]
fn a_failing_run_is_recorded_and_never_stops_the_batch() {
    let dir = tempfile::tempdir().unwrap();
    write_base(dir.path(), 1.0);
    // The case walls off the goal: planning fails for it, the others run.
    let body = r#"
base = "base.toml"
[sweep]
"leaders.stiffness" = [150.0, 200.0]
[[cases]]
"world.obstacles" = [{ shape = "rectangle", center = [12.0, 0.0], half_extents = [0.3, 6.0] }]
"#;
    let batch = write_batch(dir.path(), body);
    let plan = load_batch(&batch).unwrap();
    assert_eq!(plan.runs.len(), 3);
    let out = dir.path().join("out");
    struct Count(AtomicUsize, AtomicUsize);
    impl BatchObserver for Count {
        fn finished(&self, _run: &BatchRun, outcome: &RunOutcome) {
            self.0.fetch_add(1, Ordering::Relaxed);
            if matches!(outcome, RunOutcome::Failed(_)) {
                self.1.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
    let count = Count(AtomicUsize::new(0), AtomicUsize::new(0));
    let report =
        run_batch(&plan, &out, &BatchOptions { jobs: 2, shard: None, ..BatchOptions::default() }, &count).unwrap();
    assert_eq!((count.0.load(Ordering::Relaxed), count.1.load(Ordering::Relaxed)), (3, 1));
    assert_eq!(report.counts.get("failed"), Some(&1));
    assert_eq!(report.counts.get("time_limit"), Some(&2));
    let failed = run_dir(&out, &plan.runs[2].id);
    let RunOutcome::Failed(f) = read_outcome(&failed, &plan.runs[2].id) else { panic!("run 2 should have failed") };
    assert_eq!(f.kind, FailureKind::Plan);
    assert!(read(&failed.join("failure.json")).contains("\"kind\": \"plan\""));
    assert!(f.error.contains("planning failed"), "{}", f.error);
    let csv = read(&out.join("batch.csv"));
    assert!(csv.lines().nth(3).unwrap().contains(",failed,planning failed: goal unreachable"), "{csv}");
    let json: serde_json::Value = serde_json::from_str(&read(&out.join("batch.json"))).unwrap();
    assert_eq!(json["counts"]["failed"], 1);
    assert_eq!(json["runs"][2]["status"], "failed");
    // A re-run treats the failure as done.
    let report =
        run_batch(&plan, &out, &BatchOptions { jobs: 2, shard: None, ..BatchOptions::default() }, &()).unwrap();
    assert_eq!((report.ran, report.skipped), (0, 3));
}

#[test]
fn the_union_of_the_shards_is_exactly_the_full_batch() {
    let dir = tempfile::tempdir().unwrap();
    write_base(dir.path(), 1.0);
    let batch = write_batch(dir.path(), SWEEP);
    let plan = load_batch(&batch).unwrap();
    let full = dir.path().join("full");
    run_batch(&plan, &full, &BatchOptions { jobs: 2, shard: None, ..BatchOptions::default() }, &()).unwrap();

    let sharded = dir.path().join("sharded");
    let mut seen = vec![];
    for k in 0..3 {
        let shard = Shard { index: k, count: 3 };
        let ids: Vec<String> = plan.selected(Some(shard)).map(|r| r.id.clone()).collect();
        let report =
            run_batch(&plan, &sharded, &BatchOptions { jobs: 1, shard: Some(shard), ..BatchOptions::default() }, &())
                .unwrap();
        assert_eq!((report.total, report.ran), (ids.len(), ids.len()));
        assert!(report.files.is_empty(), "a shard does not write the batch files");
        if k == 0 {
            assert!(!sharded.join("batch.csv").exists());
        }
        if k == 1 {
            // Merging early reports exactly the runs of the shard still to come.
            let early = merge_batch(&plan, &sharded).unwrap();
            let rest: Vec<String> = plan.selected(Some(Shard { index: 2, count: 3 })).map(|r| r.id.clone()).collect();
            assert_eq!(early.missing, rest);
            assert!(read(&sharded.join("batch.csv")).contains(",missing,"));
        }
        seen.extend(ids);
    }
    let mut all: Vec<String> = plan.runs.iter().map(|r| r.id.clone()).collect();
    assert_eq!(seen.len(), all.len(), "no run is in two shards");
    seen.sort();
    all.sort();
    assert_eq!(seen, all, "every run is in a shard");
    let report = merge_batch(&plan, &sharded).unwrap();
    assert!(report.missing.is_empty());
    assert_eq!(without_wall_time(&read(&full.join("batch.csv"))), without_wall_time(&read(&sharded.join("batch.csv"))));
}

/// (batch file body, fragments of the message). Every body is invalid; `base.toml` exists.
const BROKEN: &[(&str, &[&str])] = &[
    (
        "base = \"base.toml\"\n[sweep]\n\"leaders.stifness\" = [1.0]\n",
        &["b.toml:3:23", "key `leaders.stifness`", "unknown field `stifness`"],
    ),
    (
        "base = \"base.toml\"\n[sweep]\n\"leaders.stiffness\" = [100.0, \"stiff\"]\n",
        &["b.toml:3:", "key `leaders.stiffness`", "invalid type", "\"stiff\""],
    ),
    (
        "base = \"base.toml\"\n[sweep]\n\"leaders.stiffness\" = []\n",
        &["b.toml:3:1", "key `leaders.stiffness`", "empty"],
    ),
    (
        "base = \"base.toml\"\n[sweep]\n\"leaders.stiffness\" = 100.0\n",
        &["b.toml:3:1", "key `leaders.stiffness`", "needs a list"],
    ),
    ("seeds = [1]\n", &["b.toml", "missing field `base`"]),
    ("base = \"nope.toml\"\n", &["b.toml:1:1", "key `base`", "cannot read base scenario", "nope.toml"]),
    ("base = \"base.toml\"\ncolour = \"red\"\n", &["b.toml:2:1", "unknown field `colour`"]),
    (
        "base = \"base.toml\"\n[sweep]\n\"followers.law\" = [\"lloyd\", \"magic\"]\n",
        &["b.toml:3:", "key `followers.law`", "magic"],
    ),
    ("base = \"base.toml\"\n[sweep]\n\"leaders.count\" = [10, 7]\n", &["b.toml:3:", "key `leaders.count`", "7"]),
    (
        "base = \"base.toml\"\n[sweep]\n\"leaders.stiffness\" = [200.0, 1e9]\n",
        &["b.toml:3:", "key `sim.dt_s`", "stability limit", "leaders.stiffness = 1000000000.0"],
    ),
    (
        "base = \"base.toml\"\n[sweep]\n\"world.obstacles[9].radius\" = [1.0]\n",
        &["b.toml:3:", "key `world.obstacles[9].radius`", "has 6 entries"],
    ),
    ("base = \"base.toml\"\n[sweep]\nname = [\"a\", \"b\"]\n", &["b.toml:3:1", "key `name`", "set by the batch"]),
    (
        "base = \"base.toml\"\nseeds = [1]\n[sweep]\n\"sim.seed\" = [1, 2]\n",
        &["b.toml:4:1", "key `sim.seed`", "set by `seeds`"],
    ),
    ("base = \"base.toml\"\nseeds = []\n", &["b.toml:2:1", "key `seeds`", "at least one"]),
    ("base = \"base.toml\"\nseeds = [1, 2, 1]\n", &["b.toml:2:", "key `seeds`", "listed twice"]),
    ("base = \"base.toml\"\nseeds = [\"one\"]\n", &["b.toml:2:", "invalid type"]),
    ("base = \"base.toml\"\nfigures = \"yes\"\n", &["b.toml:2:", "figures", "invalid type"]),
    (
        "base = \"base.toml\"\n[[cases]]\n\"followers.cont\" = 20\n",
        &["b.toml:3:1", "key `followers.cont`", "[[cases]] entry 1", "unknown field"],
    ),
    ("base = \"base.toml\"\n[[cases]]\n\"leaders.stiffness\" = 200.0\n", &["b.toml:3:1", "same scenario as run 1"]),
    ("base = \"base.toml\"\n[sweep\n", &["b.toml:2:"]),
];

#[test]
fn broken_batch_files_are_rejected_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    write_base(dir.path(), 1.0);
    let mut failures = vec![];
    for (body, fragments) in BROKEN {
        let batch = write_batch(dir.path(), body);
        match load_batch(&batch) {
            Ok(plan) => failures.push(format!("accepted ({} runs):\n{body}", plan.runs.len())),
            Err(e) => {
                let msg = anyhow_like(&e);
                for f in *fragments {
                    if !msg.contains(f) {
                        failures.push(format!("message lacks {f:?}:\n  {msg}\nfor:\n{body}"));
                    }
                }
                assert!(matches!(e, herd_sim::BatchError::Input(_)), "invalid input: {msg}");
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    // A missing batch file is invalid input too.
    assert!(matches!(load_batch(&dir.path().join("none.toml")), Err(herd_sim::BatchError::Input(_))));
}

/// The error and its sources joined as `anyhow` prints them (`{:#}`).
fn anyhow_like(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cur = c.source();
    }
    s
}

/// Set by [`sigkill_loses_no_finished_run`] in the child process it kills.
const CHILD_ENV: &str = "HERD_BATCH_TEST_CHILD_OUT";

/// In the child process only: runs the batch in `$HERD_BATCH_TEST_CHILD_OUT` until killed.
#[test]
fn sigkill_child_process() {
    let Ok(out) = std::env::var(CHILD_ENV) else { return };
    let out = PathBuf::from(out);
    let plan = load_batch(&out.join("b.toml")).unwrap();
    run_batch(&plan, &out.join("out"), &BatchOptions { jobs: 2, shard: None, ..BatchOptions::default() }, &()).unwrap();
}

#[test]
fn sigkill_loses_no_finished_run() {
    let dir = tempfile::tempdir().unwrap();
    write_base(dir.path(), 2.0);
    let body = SWEEP.replace("[1, 2]", "[1, 2, 3]");
    let batch = write_batch(dir.path(), &body);
    let plan = load_batch(&batch).unwrap();
    assert_eq!(plan.runs.len(), 15);
    let out = dir.path().join("out");
    let summaries: Vec<PathBuf> = plan.runs.iter().map(|r| run_dir(&out, &r.id).join("summary.json")).collect();

    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "sigkill_child_process", "--nocapture", "--test-threads", "1"])
        .env(CHILD_ENV, dir.path())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while summaries.iter().filter(|p| p.exists()).count() < 3 {
        assert!(start.elapsed() < Duration::from_secs(300), "the child batch made no progress");
        assert!(child.try_wait().unwrap().is_none(), "the child batch ended before it was killed");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let finished: Vec<usize> = (0..summaries.len()).filter(|&i| summaries[i].exists()).collect();
    assert!(finished.len() < summaries.len(), "killed before the end");
    let times: Vec<SystemTime> = finished.iter().map(|&i| mtime(&summaries[i])).collect();
    assert!(!out.join("batch.csv").exists());

    std::thread::sleep(Duration::from_millis(20));
    let report =
        run_batch(&plan, &out, &BatchOptions { jobs: 2, shard: None, ..BatchOptions::default() }, &()).unwrap();
    assert_eq!(report.skipped, finished.len(), "every run finished before the kill is kept");
    assert_eq!(report.ran, summaries.len() - finished.len());
    for (&i, t) in finished.iter().zip(&times) {
        assert_eq!(mtime(&summaries[i]), *t, "run {i} finished before the kill and was not redone");
    }
    for r in &plan.runs {
        let names: Vec<String> = std::fs::read_dir(run_dir(&out, &r.id))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(!names.iter().any(|n| n.ends_with(".partial")), "{names:?}");
    }
    // The resumed batch equals a batch run without interruption.
    let clean = dir.path().join("clean");
    run_batch(&plan, &clean, &BatchOptions { jobs: 2, shard: None, ..BatchOptions::default() }, &()).unwrap();
    assert_eq!(without_wall_time(&read(&clean.join("batch.csv"))), without_wall_time(&read(&out.join("batch.csv"))));
}
