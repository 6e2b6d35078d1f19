//! Outputs that nothing can corrupt: a planted symbolic link is never written through, a
//! second writer of a folder fails at once, and a run killed while it rewrites a folder leaves
//! no complete-looking mix of two runs.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scenario(name: &str) -> String {
    root().join("scenarios").join(format!("{name}.toml")).to_string_lossy().into_owned()
}

fn herd(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_herd")).args(args).output().expect("run herd")
}

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_herd"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn herd")
}

/// Waits until `dir`'s lock names `child` (it has planned and holds the folder).
fn wait_for_lock(dir: &Path, child: &Child) {
    let want = format!("pid {}", child.id());
    let start = Instant::now();
    while !std::fs::read_to_string(dir.join(".herd.lock")).is_ok_and(|t| t.contains(&want)) {
        assert!(start.elapsed() < Duration::from_secs(60), "herd never locked {}", dir.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[cfg(unix)]
#[test]
fn planted_links_are_never_written_through() {
    let tmp = tempfile::tempdir().unwrap();
    let victim = tmp.path().join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let out = tmp.path().join("out");
    std::fs::create_dir(&out).unwrap();
    for name in [".summary.json.partial", ".leaders.csv.partial", ".metrics.csv.partial", "summary.json", "path.csv"] {
        std::os::unix::fs::symlink(&victim, out.join(name)).unwrap();
    }
    let o = herd(&["run", &scenario("open-field"), "-o", out.to_str().unwrap(), "--no-figures", "--no-replay"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    for name in ["summary.json", "path.csv", "leaders.csv"] {
        let meta = std::fs::symlink_metadata(out.join(name)).unwrap();
        assert!(meta.file_type().is_file(), "{name} is not a regular file");
    }
}

#[test]
fn a_second_writer_of_a_run_folder_fails_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("shared");
    let dir = out.to_str().unwrap();
    let mut first = spawn(&["run", &scenario("crowd"), "-o", dir, "--no-figures", "--no-replay"]);
    wait_for_lock(&out, &first);
    let started = Instant::now();
    let second = herd(&["run", &scenario("paper"), "-o", dir]);
    assert!(started.elapsed() < Duration::from_secs(20), "the second writer waited");
    assert_eq!(second.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(stderr.contains(dir) && stderr.contains(&format!("pid {}", first.id())), "{stderr}");
    assert!(first.wait().unwrap().success());
    // The folder holds the first run alone: its summary, one row per follower per record.
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["name"], "crowd");
    let records = std::fs::read_to_string(out.join("metrics.csv")).unwrap().lines().count() - 1;
    let followers = std::fs::read_to_string(out.join("followers.csv")).unwrap().lines().count() - 1;
    assert_eq!(followers, 2000 * records);
}

#[test]
fn a_second_batch_on_a_batch_folder_fails_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("batch");
    let dir = out.to_str().unwrap();
    let batch = root().join("scenarios/batches/gain-sweep.toml");
    let batch = batch.to_str().unwrap();
    let first = spawn(&["batch", batch, "-j", "1", "-o", dir]);
    wait_for_lock(&out, &first);
    let second = herd(&["batch", batch, "-j", "1", "-o", dir]);
    assert_eq!(second.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(stderr.contains(&format!("pid {}", first.id())), "{stderr}");
    let first = first.wait_with_output().unwrap();
    assert!(first.status.success());
    // stderr is not a terminal: one line per finished run (cluster logs).
    let log = String::from_utf8_lossy(&first.stderr);
    assert_eq!(log.lines().filter(|l| l.starts_with("run ") && l.ends_with(" goal_reached")).count(), 30, "{log}");
    let csv = std::fs::read_to_string(out.join("batch.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 30, "every run of the batch, once");
    assert!(!csv.contains(",missing,") && !csv.contains(",failed,"), "{csv}");
}

#[test]
fn a_run_killed_while_rewriting_a_folder_leaves_no_summary_and_no_old_files() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let dir = out.to_str().unwrap();
    let o = herd(&["run", &scenario("paper"), "-o", dir]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    assert!(out.join("replay.html").exists() && out.join("summary.json").exists());
    // Rerun into the same folder, killed in the middle.
    let mut rerun = spawn(&["run", &scenario("crowd"), "-o", dir, "--no-replay"]);
    wait_for_lock(&out, &rerun);
    std::thread::sleep(Duration::from_millis(500));
    rerun.kill().unwrap();
    rerun.wait().unwrap();
    let left = common::output_names(&out);
    assert!(!left.iter().any(|n| n == "summary.json"), "a complete-looking folder: {left:?}");
    for old in ["leaders.csv", "followers.csv", "metrics.csv", "replay.html", "snapshots.png", "scenario.toml"] {
        assert!(!left.iter().any(|n| n == old), "{old} of the previous run survived: {left:?}");
    }
    assert!(left.iter().any(|n| n == "notes.txt"), "a user's file was removed: {left:?}");
    // The next run into the folder is complete, alone, and cleans the killed run's leftovers.
    let o = herd(&["run", &scenario("paper"), "-o", dir, "--no-replay"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let left = common::output_names(&out);
    assert!(left.iter().any(|n| n == "summary.json"));
    assert!(!left.iter().any(|n| n == "replay.html"), "--no-replay left the old replay: {left:?}");
    assert!(!left.iter().any(|n| n.ends_with(".partial")), "temporary files left: {left:?}");
}
