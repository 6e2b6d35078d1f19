//! Golden output sums: every output file of the bundled scenarios (`herd run` of each, a 1 s
//! cut of `crowd-20k`, `herd leaders` and `herd plan` of `paper`, and the `gain-sweep` batch)
//! hashed with SHA-256 and compared with `tests/golden/sums.txt`.
//!
//! A change that alters any output on purpose updates the sums in the same commit and says
//! why in its message: `HERD_UPDATE_GOLDEN=1 cargo test --release --test golden` rewrites the
//! file. The one measured value, `wall_time_s` (in `summary.json`, `batch.json` and the last
//! column of `batch.csv`), is blanked before hashing.

mod common;

use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const SUMS_FILE: &str = "tests/golden/sums.txt";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn herd(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_herd")).args(args).output().expect("run herd");
    assert!(out.status.success(), "herd {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
}

fn collect(dir: &Path, base: &Path, out: &mut BTreeMap<String, String>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect(&path, base, out);
            continue;
        }
        let rel = path.strip_prefix(base).unwrap().to_string_lossy().replace('\\', "/");
        if rel.ends_with(".toml") && !rel.ends_with("scenario.toml") {
            continue; // the inputs this test wrote
        }
        if path.file_name().is_some_and(|n| n.to_string_lossy().starts_with(".herd.")) {
            continue; // the folder locks (they name the process that wrote the folder)
        }
        let sum = Sha256::digest(common::without_wall_time(&rel, &std::fs::read(&path).unwrap()));
        out.insert(rel, sum.iter().map(|b| format!("{b:02x}")).collect());
    }
}

#[test]
fn bundled_scenario_outputs_match_their_golden_sums() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path();
    let scenarios = root().join("scenarios");
    let p = |s: &Path| s.to_str().unwrap().to_owned();
    for name in ["paper", "open-field", "gate", "slalom", "crowd", "squeeze", "blocked", "unknown", "traffic", "maze"] {
        let file = scenarios.join(format!("{name}.toml"));
        herd(&["run", &p(&file), "-o", &p(&out.join(format!("run-{name}")))]);
    }
    let crowd20k = std::fs::read_to_string(scenarios.join("crowd-20k.toml")).unwrap();
    assert!(crowd20k.contains("\nt_max_s = 60.0\n"), "crowd-20k.toml changed: update this test");
    let cut = out.join("crowd-20k-1s.toml");
    std::fs::write(&cut, crowd20k.replace("\nt_max_s = 60.0\n", "\nt_max_s = 1.0\n")).unwrap();
    herd(&["run", &p(&cut), "-o", &p(&out.join("run-crowd-20k-1s"))]);
    let paper = p(&scenarios.join("paper.toml"));
    herd(&["leaders", &paper, "-o", &p(&out.join("leaders-paper"))]);
    herd(&["plan", &paper, "-o", &p(&out.join("plan-paper"))]);
    let batch = p(&scenarios.join("batches/gain-sweep.toml"));
    herd(&["batch", &batch, "-j", "2", "-o", &p(&out.join("batch-gain-sweep"))]);

    let mut actual = BTreeMap::new();
    collect(out, out, &mut actual);
    let text: String = actual.iter().map(|(f, s)| format!("{s}  {f}\n")).collect();
    if std::env::var_os("HERD_UPDATE_GOLDEN").is_some() {
        std::fs::write(root().join(SUMS_FILE), &text).unwrap();
        return;
    }
    let golden = std::fs::read_to_string(root().join(SUMS_FILE)).unwrap();
    let expected: BTreeMap<String, String> =
        golden.lines().filter_map(|l| l.split_once("  ")).map(|(s, f)| (f.to_owned(), s.to_owned())).collect();
    let mut problems = vec![];
    for (file, sum) in &expected {
        match actual.get(file) {
            None => problems.push(format!("missing: {file}")),
            Some(s) if s != sum => problems.push(format!("changed: {file}")),
            Some(_) => {}
        }
    }
    problems.extend(actual.keys().filter(|f| !expected.contains_key(*f)).map(|f| format!("new: {f}")));
    assert!(
        problems.is_empty(),
        "{} outputs differ from {SUMS_FILE} (if on purpose, rerun with HERD_UPDATE_GOLDEN=1 and say why in the \
         commit):\n{}",
        problems.len(),
        problems.join("\n")
    );
}
