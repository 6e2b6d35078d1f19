//! Batch runs: one TOML file expands to an ordered list of scenario runs (a parameter sweep
//! times a list of seeds, plus explicit cases), run in parallel, resumable and shardable.
//! `docs/cluster.md` describes the file format and the on-disk layout.
//!
//! The protocol, in short:
//!
//! - [`load_batch`] reads the batch file, applies each run's overrides to the base scenario's
//!   resolved TOML table, and parses and validates **every** run before anything runs; an error
//!   names the batch file, the key, its line and column, and the problem.
//! - Each run's id is the first 12 hex digits of the SHA-256 of its resolved scenario TOML
//!   with the name blanked; the run's name is then set to the id, so
//!   `herd run OUT/runs/<id>/scenario.toml` reproduces it.
//! - [`run_batch`] runs the runs (or one shard of them) on a dedicated rayon pool, each into
//!   `OUT/runs/<id>/`. A run is done when its `summary.json` (written last by the run) or its
//!   `failure.json` (a run that failed, e.g. no path) is present and parses with the same id;
//!   anything else in a run folder is cleared and the run redone.
//! - [`merge_batch`] (and the end of an unsharded [`run_batch`]) assembles `batch.csv`,
//!   `batch.json` and `sweep.svg` from the run folders. Every file is written atomically.

use crate::docindex::DocIndex;
use crate::output::{OutputError, ensure_dir, fmt_f64, write_atomic};
use crate::scenario::{LoadedScenario, Location, ScenarioError, parse_scenario};
use crate::summary::{RunSummary, SummaryMetrics};
use crate::{RunMode, SimError, run_scenario};
use herd_core::rng::{Stream, seeded_stream};
use herd_leaders::{LeaderError, LeaderNetwork};
use herd_render::sweep::{SweepAxis, SweepPlot, SweepPoint, render_sweep_svg};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::fmt;
use std::fs;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use toml::Value;

/// Why a batch could not be loaded, run or assembled.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// The batch file (or a run it describes) is invalid; the source names the batch file,
    /// the key, its line and column, and the problem. Nothing has run.
    #[error("invalid batch")]
    Input(#[source] ScenarioError),
    /// A batch output file could not be written.
    #[error("writing batch output: {0}")]
    Output(#[from] OutputError),
    /// `sweep.svg` could not be drawn.
    #[error("rendering sweep.svg: {0}")]
    Render(String),
    /// The worker pool could not be started.
    #[error("starting {jobs} worker threads: {message}")]
    Pool {
        /// Requested threads (0 = all cores).
        jobs: usize,
        /// The cause.
        message: String,
    },
}

/// `--shard K/N`: slice `index` of `count` deterministic slices (run `i` belongs to slice
/// `i mod count`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// K, 0 ≤ K < N (e.g. `SLURM_ARRAY_TASK_ID`).
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

/// A `--shard` value that is not `K/N` with 0 ≤ K < N.
#[derive(Debug, thiserror::Error)]
#[error("shard `{value}`: {message} (expected K/N with 0 <= K < N, e.g. 0/4)")]
pub struct ShardParseError {
    value: String,
    message: &'static str,
}

impl FromStr for Shard {
    type Err = ShardParseError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = |message| ShardParseError { value: s.to_owned(), message };
        let (k, n) = s.split_once('/').ok_or_else(|| err("no `/`"))?;
        let index: usize = k.trim().parse().map_err(|_| err("K is not a whole number"))?;
        let count: usize = n.trim().parse().map_err(|_| err("N is not a whole number"))?;
        if count == 0 {
            return Err(err("N must be at least 1"));
        }
        if index >= count {
            return Err(err("K must be below N"));
        }
        Ok(Self { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// Whether run number `index` (0-based, batch order) belongs to this shard.
    pub fn contains(&self, index: usize) -> bool {
        index % self.count == self.index
    }
}

/// The batch file as written (`deny_unknown_fields`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BatchToml {
    name: Option<String>,
    base: String,
    seeds: Option<Vec<u64>>,
    #[serde(default)]
    sweep: toml::Table,
    #[serde(default)]
    cases: Vec<toml::Table>,
    #[serde(default)]
    figures: bool,
    #[serde(default)]
    replay: bool,
}

/// One swept key and its values, in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepKey {
    /// Dotted scenario key (`leaders.stiffness`, `world.obstacles[0].radius`).
    pub key: String,
    /// The values, in file order.
    pub values: Vec<Value>,
}

/// One run of a batch.
#[derive(Clone, Debug)]
pub struct BatchRun {
    /// Position in the batch (0-based): product combinations first (last key varying
    /// fastest, seeds innermost), then the cases.
    pub index: usize,
    /// Stable id: 12 hex digits of the SHA-256 of the resolved scenario with the name blanked.
    pub id: String,
    /// `sim.seed` of the run.
    pub seed: u64,
    /// Which `[[cases]]` entry (0-based), or `None` for a sweep combination.
    pub case: Option<usize>,
    /// For sweep combinations: the index of each swept key's value.
    pub levels: Option<Vec<usize>>,
    /// The value of every column key (swept keys, then case keys) in the resolved scenario.
    pub values: Vec<Option<Value>>,
    /// The scenario, validated, with `name` = `id`.
    pub scenario: LoadedScenario,
}

/// A loaded, expanded and validated batch.
#[derive(Debug)]
pub struct BatchPlan {
    /// The batch file.
    pub path: PathBuf,
    /// `name` (default: the file stem).
    pub name: String,
    /// `base` as written in the file.
    pub base: String,
    /// `[sweep]`, in file order.
    pub sweep: Vec<SweepKey>,
    /// The CSV value columns: swept keys, then keys set only by cases (first appearance).
    pub columns: Vec<String>,
    /// Every run, in batch order.
    pub runs: Vec<BatchRun>,
}

impl BatchPlan {
    /// The default output folder, `out/<name>/`.
    pub fn default_out_dir(&self) -> PathBuf {
        Path::new("out").join(&self.name)
    }

    /// The runs of `shard` (all runs without one), in batch order.
    pub fn selected(&self, shard: Option<Shard>) -> impl Iterator<Item = &BatchRun> {
        self.runs.iter().filter(move |r| shard.is_none_or(|s| s.contains(r.index)))
    }
}

/// `failure.json`: a run that ended in an error instead of a summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunFailure {
    /// Run id.
    pub id: String,
    /// `plan`, `invalid`, `leaders`, `followers`, `render` or `output` (`output` failures,
    /// e.g. a full disk, are retried by the next invocation; the others are final).
    pub kind: String,
    /// The error message.
    pub error: String,
}

/// The state of one run on disk.
#[derive(Clone, Debug, PartialEq)]
pub enum RunOutcome {
    /// `summary.json` (goal reached, time limit or diverged).
    Done(RunSummary),
    /// `failure.json`.
    Failed(RunFailure),
    /// Neither (not run yet, or interrupted).
    Missing,
}

impl RunOutcome {
    /// The status string of `batch.csv`.
    pub fn status(&self) -> &'static str {
        match self {
            RunOutcome::Done(s) => s.status.as_str(),
            RunOutcome::Failed(_) => "failed",
            RunOutcome::Missing => "missing",
        }
    }
}

/// How [`run_batch`] runs.
#[derive(Clone, Copy, Debug, Default)]
pub struct BatchOptions {
    /// Worker threads; 0 = all cores.
    pub jobs: usize,
    /// Run only this slice, and do not assemble the batch files (see [`merge_batch`]).
    pub shard: Option<Shard>,
}

/// Receives progress from [`run_batch`] (called from worker threads).
pub trait BatchObserver: Sync {
    /// Before any run: `to_run` runs will run, `already_done` were complete on disk.
    fn start(&self, _to_run: usize, _already_done: usize) {}
    /// A run finished (or failed).
    fn finished(&self, _run: &BatchRun, _outcome: &RunOutcome) {}
}

impl BatchObserver for () {}

/// What a batch invocation did and found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BatchReport {
    /// Runs in the batch (or in the shard).
    pub total: usize,
    /// Runs executed by this invocation.
    pub ran: usize,
    /// Runs found complete on disk and skipped.
    pub skipped: usize,
    /// Count per status (`goal_reached`, `time_limit`, `diverged`, `failed`, `missing`).
    pub counts: BTreeMap<String, usize>,
    /// Ids of runs without results (only after assembling).
    pub missing: Vec<String>,
    /// Batch files written (`batch.csv`, `batch.json`, `sweep.svg`).
    pub files: Vec<PathBuf>,
}

// ---------------------------------------------------------------------------------------
// Loading

/// Builds the error of a key of the batch file, located through `index`.
fn batch_err(path: &Path, index: &DocIndex, doc_key: &str, key: &str, message: String) -> BatchError {
    BatchError::Input(ScenarioError::Invalid {
        location: Location { path: path.to_owned(), line_col: index.span_of(doc_key).map(|s| index.line_col(s.start)) },
        key: key.to_owned(),
        message,
    })
}

/// One part of a dotted key path.
#[derive(Debug, PartialEq)]
enum Part<'a> {
    Key(&'a str),
    Index(usize),
}

/// Splits `a.b[2].c` into parts; `None` for a malformed path.
fn parse_key(key: &str) -> Option<Vec<Part<'_>>> {
    let mut parts = vec![];
    for seg in key.split('.') {
        let (name, mut rest) = seg.split_at(seg.find('[').unwrap_or(seg.len()));
        if name.is_empty() {
            return None;
        }
        parts.push(Part::Key(name));
        while !rest.is_empty() {
            let close = rest.find(']')?;
            let i = rest.get(1..close)?.parse().ok()?;
            if !rest.starts_with('[') {
                return None;
            }
            parts.push(Part::Index(i));
            rest = &rest[close + 1..];
        }
    }
    Some(parts)
}

/// Sets `key` in `table` to `value` (an integer becomes a float where the table holds a
/// float). Creates missing tables; fails on a path through a non-table or past an array end.
fn set_key(table: &mut toml::Table, key: &str, value: &Value) -> Result<(), String> {
    let parts = parse_key(key).ok_or_else(|| format!("`{key}` is not a dotted key path like `leaders.stiffness`"))?;
    let mut slot: Option<&mut Value> = None;
    let mut walked = String::new();
    for part in &parts {
        let next = match (slot.take(), part) {
            (None, Part::Key(k)) => table.entry(k.to_string()).or_insert_with(|| Value::Table(Default::default())),
            (Some(Value::Table(t)), Part::Key(k)) => {
                t.entry(k.to_string()).or_insert_with(|| Value::Table(Default::default()))
            }
            (Some(Value::Array(a)), Part::Index(i)) => {
                let len = a.len();
                a.get_mut(*i).ok_or_else(|| format!("`{walked}` has {len} entries in the base scenario, no [{i}]"))?
            }
            (_, Part::Index(i)) => {
                return Err(format!("`{walked}` is not an array in the base scenario, cannot take [{i}]"));
            }
            (_, Part::Key(_)) => return Err(format!("`{walked}` is not a table in the base scenario")),
        };
        match part {
            Part::Key(k) if walked.is_empty() => walked.push_str(k),
            Part::Key(k) => {
                walked.push('.');
                walked.push_str(k);
            }
            Part::Index(i) => walked.push_str(&format!("[{i}]")),
        }
        slot = Some(next);
    }
    let slot = slot.expect("a parsed key has at least one part");
    *slot = match (&*slot, value) {
        (Value::Float(_), Value::Integer(i)) => Value::Float(*i as f64),
        _ => value.clone(),
    };
    Ok(())
}

/// The value at `key` in `table`, if present.
fn get_key<'a>(table: &'a toml::Table, key: &str) -> Option<&'a Value> {
    let mut cur: Option<&Value> = None;
    for part in parse_key(key)? {
        cur = match (cur, part) {
            (None, Part::Key(k)) => table.get(k),
            (Some(Value::Table(t)), Part::Key(k)) => t.get(k),
            (Some(Value::Array(a)), Part::Index(i)) => a.get(i),
            _ => None,
        };
        cur?;
    }
    cur
}

/// Flattens nested tables into dotted keys (`[sweep.leaders] stiffness = …` is the same as
/// `[sweep] "leaders.stiffness" = …`).
fn flatten(prefix: &str, table: &toml::Table, out: &mut Vec<(String, Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            Value::Table(t) if !t.is_empty() => flatten(&key, t, out),
            _ => out.push((key, v.clone())),
        }
    }
}

/// A value as a short label: strings bare, everything else as inline TOML.
pub fn value_label(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// One override of one run, with where it is written in the batch file.
struct Override<'a> {
    key: &'a str,
    value: &'a Value,
    /// DocIndex path of the value (`sweep.leaders.stiffness[2]`, `cases[0].followers.count`).
    doc_key: String,
    /// How the message introduces it.
    what: String,
}

/// One variant of the base scenario before seeds: (case number, sweep levels, overrides).
type Variant<'a> = (Option<usize>, Option<Vec<usize>>, Vec<Override<'a>>);

/// Whether scenario error key `err` is about override key `key`.
fn concerns(err: &str, key: &str) -> bool {
    let under = |a: &str, b: &str| a.strip_prefix(b).is_some_and(|r| r.starts_with(['.', '[']));
    err == key || under(err, key) || under(key, err)
}

/// The first 12 hex digits of the SHA-256 of `text`.
fn short_hash(text: &str) -> String {
    let digest = Sha256::digest(text.as_bytes());
    digest.iter().take(6).map(|b| format!("{b:02x}")).collect()
}

/// Reads, expands and validates a batch file: every run is parsed and checked (including the
/// leader integrator's stability limit) before this returns.
pub fn load_batch(path: &Path) -> Result<BatchPlan, BatchError> {
    let text = fs::read_to_string(path).map_err(|e| {
        BatchError::Input(ScenarioError::Parse {
            location: Location { path: path.to_owned(), line_col: None },
            key: None,
            message: format!("cannot read batch file: {e}"),
        })
    })?;
    parse_batch(&text, path)
}

/// [`load_batch`] on text; `path` names the file in messages and anchors `base`.
pub fn parse_batch(text: &str, path: &Path) -> Result<BatchPlan, BatchError> {
    let index = DocIndex::new(text);
    let file: BatchToml = toml::from_str(text).map_err(|e| {
        let offset = e.span().map(|s| s.start);
        BatchError::Input(ScenarioError::Parse {
            location: Location { path: path.to_owned(), line_col: offset.map(|o| index.line_col(o)) },
            key: offset.and_then(|o| index.key_at(o)).map(str::to_owned),
            message: e.message().trim().to_owned(),
        })
    })?;
    let err = |doc_key: &str, key: &str, message: String| batch_err(path, &index, doc_key, key, message);
    let position = |doc_key: &str| index.span_of(doc_key).map_or(usize::MAX, |s: Range<usize>| s.start);

    let name = match file.name {
        Some(n) => n,
        None => path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "batch".into()),
    };
    if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." {
        return Err(err("name", "name", format!("{name:?} cannot name an output folder")));
    }

    // The base scenario, resolved: every default filled in, so integer overrides of float
    // keys can be coerced and every run starts from the same complete table.
    let base_path = path.parent().unwrap_or(Path::new("")).join(&file.base);
    let base_text = fs::read_to_string(&base_path)
        .map_err(|e| err("base", "base", format!("cannot read base scenario {}: {e}", base_path.display())))?;
    let base = parse_scenario(&base_text, &base_path)
        .map_err(|e| err("base", "base", format!("base scenario is invalid: {e}")))?;
    let mut base_table: toml::Table =
        toml::from_str(&base.resolved_toml()).expect("a resolved scenario parses as TOML");
    base_table.insert("name".into(), Value::String("batch-run".into()));
    set_key(&mut base_table, "output.figures", &Value::Boolean(file.figures)).expect("output is a table");
    set_key(&mut base_table, "output.replay", &Value::Boolean(file.replay)).expect("output is a table");

    let check_key = |doc_key: &str, key: &str| -> Result<(), BatchError> {
        if parse_key(key).is_none() {
            return Err(err(doc_key, key, format!("`{key}` is not a dotted scenario key like `leaders.stiffness`")));
        }
        if key == "name" {
            return Err(err(doc_key, key, "the run name is set by the batch (to the run id)".into()));
        }
        if file.seeds.is_some() && (key == "sim" || key == "sim.seed") {
            return Err(err(doc_key, key, "sim.seed is set by `seeds`; sweep it there or drop `seeds`".into()));
        }
        Ok(())
    };

    let seeds = match &file.seeds {
        Some(s) if s.is_empty() => return Err(err("seeds", "seeds", "must list at least one seed".into())),
        Some(s) => {
            for (i, x) in s.iter().enumerate() {
                if s[..i].contains(x) {
                    return Err(err(&format!("seeds[{i}]"), "seeds", format!("seed {x} is listed twice")));
                }
            }
            s.iter().map(|&x| Some(x)).collect()
        }
        None => vec![None],
    };

    let mut flat = vec![];
    flatten("", &file.sweep, &mut flat);
    flat.sort_by_key(|(k, _)| position(&format!("sweep.{k}")));
    let mut sweep = vec![];
    for (key, value) in flat {
        let doc_key = format!("sweep.{key}");
        check_key(&doc_key, &key)?;
        let Value::Array(values) = value else {
            return Err(err(&doc_key, &key, format!("a swept key needs a list of values, got {}", value.type_str())));
        };
        if values.is_empty() {
            return Err(err(&doc_key, &key, "the list of values is empty".into()));
        }
        for (i, v) in values.iter().enumerate() {
            if values[..i].contains(v) {
                return Err(err(&format!("{doc_key}[{i}]"), &key, format!("value {v} is listed twice")));
            }
        }
        sweep.push(SweepKey { key, values });
    }
    let mut cases = vec![];
    for (c, table) in file.cases.iter().enumerate() {
        let mut flat = vec![];
        flatten("", table, &mut flat);
        flat.sort_by_key(|(k, _)| position(&format!("cases[{c}].{k}")));
        for (key, _) in &flat {
            check_key(&format!("cases[{c}].{key}"), key)?;
        }
        cases.push(flat);
    }
    let mut columns: Vec<String> = sweep.iter().map(|s| s.key.clone()).collect();
    for (key, _) in cases.iter().flatten() {
        if !columns.contains(key) {
            columns.push(key.clone());
        }
    }

    // Expand: the product of the sweep lists (last key fastest), each once per seed; then
    // every case once per seed.
    let mut variants: Vec<Variant<'_>> = vec![];
    let combos: usize = sweep.iter().map(|s| s.values.len()).product();
    for n in 0..combos {
        let mut rest = n;
        let mut levels = vec![0; sweep.len()];
        for (k, s) in sweep.iter().enumerate().rev() {
            levels[k] = rest % s.values.len();
            rest /= s.values.len();
        }
        let overrides = sweep
            .iter()
            .zip(&levels)
            .map(|(s, &l)| Override {
                key: &s.key,
                value: &s.values[l],
                doc_key: format!("sweep.{}[{l}]", s.key),
                what: format!("[sweep] value {}", s.values[l]),
            })
            .collect();
        variants.push((None, Some(levels), overrides));
    }
    for (c, flat) in cases.iter().enumerate() {
        let overrides = flat
            .iter()
            .map(|(k, v)| Override {
                key: k,
                value: v,
                doc_key: format!("cases[{c}].{k}"),
                what: format!("[[cases]] entry {} value {v}", c + 1),
            })
            .collect();
        variants.push((Some(c), None, overrides));
    }

    let mut runs: Vec<BatchRun> = vec![];
    for (case, levels, overrides) in &variants {
        for (j, seed) in seeds.iter().enumerate() {
            let mut table = base_table.clone();
            for o in overrides {
                set_key(&mut table, o.key, o.value).map_err(|m| err(&o.doc_key, o.key, m))?;
            }
            if let Some(s) = seed {
                let seed = i64::try_from(*s)
                    .map_err(|_| err(&format!("seeds[{j}]"), "seeds", format!("seed {s} is above {}", i64::MAX)))?;
                set_key(&mut table, "sim.seed", &Value::Integer(seed)).expect("sim is a table");
            }
            let describe = || {
                let mut parts: Vec<String> = overrides.iter().map(|o| format!("{} = {}", o.key, o.value)).collect();
                if let Some(s) = seed {
                    parts.push(format!("seed {s}"));
                }
                if parts.is_empty() { "the base scenario".to_owned() } else { parts.join(", ") }
            };
            // Blame the override the scenario error is about, else the whole combination.
            let blame = |key: &str, message: &str| -> BatchError {
                match overrides.iter().find(|o| concerns(key, o.key)) {
                    Some(o) => err(&o.doc_key, key, format!("{}: {message}", o.what)),
                    None => {
                        let doc_key = overrides.first().map_or("base".to_owned(), |o| o.doc_key.clone());
                        err(&doc_key, key, format!("run with {}: {message}", describe()))
                    }
                }
            };
            let text = toml::to_string(&table).expect("a TOML table serialises");
            let mut scenario = parse_scenario(&text, path).map_err(|e| match &e {
                ScenarioError::Parse { key, message, .. } => blame(key.as_deref().unwrap_or(""), message),
                ScenarioError::Invalid { key, message, .. } => blame(key, message),
                ScenarioError::Read { .. } => BatchError::Input(e),
            })?;
            check_leaders(&scenario).map_err(|(key, message)| blame(&key, &message))?;
            scenario.config.name.clear();
            let id = short_hash(&toml::to_string(&scenario.config).expect("a validated scenario serialises"));
            scenario.config.name = id.clone();
            if let Some(other) = runs.iter().find(|r| r.id == id) {
                let doc_key = overrides.first().map_or("base".to_owned(), |o| o.doc_key.clone());
                return Err(err(
                    &doc_key,
                    overrides.first().map_or("base", |o| o.key),
                    format!(
                        "run with {} is the same scenario as run {} (id {id}); drop one",
                        describe(),
                        other.index + 1
                    ),
                ));
            }
            let resolved = toml::Table::try_from(&scenario.config).expect("a scenario serialises to a table");
            runs.push(BatchRun {
                index: runs.len(),
                id,
                seed: scenario.config.sim.seed,
                case: *case,
                levels: levels.clone(),
                values: columns.iter().map(|k| get_key(&resolved, k).cloned()).collect(),
                scenario,
            });
        }
    }
    Ok(BatchPlan { path: path.to_owned(), name, base: file.base, sweep, columns, runs })
}

/// The checks of a run's start that need no planning: the leader network can be built and
/// the time step is within its integrator's stability limit. Returns (scenario key, message).
fn check_leaders(s: &LoadedScenario) -> Result<(), (String, String)> {
    let cfg = &s.config;
    let built = LeaderNetwork::new(&cfg.leaders, s.start, &mut seeded_stream(cfg.sim.seed, Stream::LeaderInit))
        .and_then(|n| n.check_time_step(cfg.sim.dt_s));
    match built {
        Ok(()) => Ok(()),
        Err(e @ LeaderError::TimeStepTooLarge { .. }) => Err(("sim.dt_s".into(), format!("sim.dt_s = {e}"))),
        Err(LeaderError::Config(k)) => {
            let k = k.within("leaders");
            Err((k.key, k.message))
        }
        Err(e @ LeaderError::NonConvexMesh { .. }) => {
            Err(("leaders.init_perturbation_m".into(), format!("initial state rejected: {e}")))
        }
        // Anything else is a property of the run, recorded when it runs.
        Err(_) => Ok(()),
    }
}

// ---------------------------------------------------------------------------------------
// Running

/// The run folder of `id`.
pub fn run_dir(out_dir: &Path, id: &str) -> PathBuf {
    out_dir.join("runs").join(id)
}

/// The finished state of a run folder: `summary.json` or a final `failure.json` that parse
/// and carry `id`; `Missing` otherwise (including retryable `output` failures).
pub fn read_outcome(dir: &Path, id: &str) -> RunOutcome {
    let summary = fs::read(dir.join("summary.json")).ok().and_then(|b| serde_json::from_slice::<RunSummary>(&b).ok());
    if let Some(s) = summary.filter(|s| s.name == id) {
        return RunOutcome::Done(s);
    }
    let failure = fs::read(dir.join("failure.json")).ok().and_then(|b| serde_json::from_slice::<RunFailure>(&b).ok());
    if let Some(f) = failure.filter(|f| f.id == id && f.kind != "output") {
        return RunOutcome::Failed(f);
    }
    RunOutcome::Missing
}

fn failure_kind(e: &SimError) -> &'static str {
    match e {
        SimError::Plan(_) => "plan",
        SimError::Output(_) => "output",
        SimError::Render(_) => "render",
        SimError::Leaders(_) => "leaders",
        SimError::Followers(_) => "followers",
        SimError::Invalid(_) => "invalid",
    }
}

/// Runs one run into a cleared folder; a failure is recorded in `failure.json`.
fn execute(run: &BatchRun, dir: &Path) -> RunOutcome {
    let failed = |kind: &str, error: String| {
        let f = RunFailure { id: run.id.clone(), kind: kind.to_owned(), error };
        let mut text = serde_json::to_string_pretty(&f).expect("a failure serialises");
        text.push('\n');
        // If even the marker cannot be written, the run stays missing and is retried.
        let _ = ensure_dir(dir).and_then(|()| write_atomic(&dir.join("failure.json"), text.as_bytes()));
        RunOutcome::Failed(f)
    };
    if dir.exists()
        && let Err(e) = fs::remove_dir_all(dir)
    {
        return failed("output", format!("{}: cannot clear the incomplete run folder: {e}", dir.display()));
    }
    match run_scenario(&run.scenario, dir, RunMode::Full, &mut ()) {
        Ok(report) => RunOutcome::Done(report.summary),
        Err(e) => failed(failure_kind(&e), e.to_string()),
    }
}

/// Runs the batch (or `options.shard` of it) into `out_dir`, skipping complete runs; without
/// a shard, then assembles `batch.csv`, `batch.json` and `sweep.svg`. A failing or diverging
/// run never stops the batch.
pub fn run_batch(
    plan: &BatchPlan,
    out_dir: &Path,
    options: &BatchOptions,
    observer: &dyn BatchObserver,
) -> Result<BatchReport, BatchError> {
    ensure_dir(&out_dir.join("runs"))?;
    let selected: Vec<&BatchRun> = plan.selected(options.shard).collect();
    let todo: Vec<&BatchRun> = selected
        .iter()
        .copied()
        .filter(|r| read_outcome(&run_dir(out_dir, &r.id), &r.id) == RunOutcome::Missing)
        .collect();
    let skipped = selected.len() - todo.len();
    observer.start(todo.len(), skipped);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs)
        .thread_name(|i| format!("herd-batch-{i}"))
        .build()
        .map_err(|e| BatchError::Pool { jobs: options.jobs, message: e.to_string() })?;
    pool.install(|| {
        todo.par_iter().with_max_len(1).for_each(|run| {
            let outcome = execute(run, &run_dir(out_dir, &run.id));
            observer.finished(run, &outcome);
        });
    });
    let mut report = match options.shard {
        None => merge_batch(plan, out_dir)?,
        Some(shard) => {
            let mut r = BatchReport { total: selected.len(), ..Default::default() };
            for run in plan.selected(Some(shard)) {
                *r.counts.entry(read_outcome(&run_dir(out_dir, &run.id), &run.id).status().into()).or_default() += 1;
            }
            r
        }
    };
    report.ran = todo.len();
    report.skipped = skipped;
    Ok(report)
}

// ---------------------------------------------------------------------------------------
// Assembling

/// The metrics of a summary as `(name, JSON value)`, sorted by name.
fn metric_values(m: &SummaryMetrics) -> Vec<(String, serde_json::Value)> {
    match serde_json::to_value(m) {
        Ok(serde_json::Value::Object(map)) => map.into_iter().collect(),
        _ => vec![],
    }
}

/// The metric column names (from a summary's schema, so a new metric becomes a column).
fn metric_names() -> Vec<String> {
    let zero = SummaryMetrics {
        tracking_error_max_m: 0.0,
        tracking_error_final_m: 0.0,
        coverage_error_initial: None,
        coverage_error_final: None,
        max_strain: 0.0,
        min_leader_clearance_m: None,
        max_followers_outside: 0,
    };
    metric_values(&zero).into_iter().map(|(k, _)| k).collect()
}

fn json_cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::Number(n) if n.is_f64() => n.as_f64().map(fmt_f64).unwrap_or_default(),
        serde_json::Value::Number(n) => n.to_string(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Quotes a CSV field when it needs it (RFC 4180).
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_owned() }
}

fn batch_csv(plan: &BatchPlan, outcomes: &[RunOutcome]) -> String {
    let metrics = metric_names();
    let mut header: Vec<String> = vec!["id".into(), "seed".into(), "case".into()];
    header.extend(plan.columns.iter().cloned());
    header.extend(["status", "error", "sim_time_s", "steps"].map(String::from));
    header.extend(metrics.iter().cloned());
    header.push("wall_time_s".into());
    let mut out = String::new();
    let mut push_row = |cells: Vec<String>| {
        let row: Vec<String> = cells.iter().map(|c| csv_field(c)).collect();
        out.push_str(&row.join(","));
        out.push('\n');
    };
    push_row(header);
    for (run, outcome) in plan.runs.iter().zip(outcomes) {
        let mut row =
            vec![run.id.clone(), run.seed.to_string(), run.case.map(|c| (c + 1).to_string()).unwrap_or_default()];
        row.extend(run.values.iter().map(|v| v.as_ref().map(value_label).unwrap_or_default()));
        row.push(outcome.status().into());
        match outcome {
            RunOutcome::Done(s) => {
                row.push(String::new());
                row.push(fmt_f64(s.sim_time_s));
                row.push(s.steps.to_string());
                row.extend(metric_values(&s.metrics).iter().map(|(_, v)| json_cell(v)));
                row.push(fmt_f64(s.wall_time_s));
            }
            RunOutcome::Failed(f) => {
                row.push(f.error.clone());
                row.extend(std::iter::repeat_n(String::new(), 3 + metrics.len()));
            }
            RunOutcome::Missing => {
                row.push(String::new());
                row.extend(std::iter::repeat_n(String::new(), 3 + metrics.len()));
            }
        }
        push_row(row);
    }
    out
}

#[derive(Serialize)]
struct BatchJson<'a> {
    name: &'a str,
    batch_file: String,
    base: &'a str,
    keys: &'a [String],
    runs_total: usize,
    counts: &'a BTreeMap<String, usize>,
    missing: &'a [String],
    runs: Vec<RunJson<'a>>,
}

#[derive(Serialize)]
struct RunJson<'a> {
    index: usize,
    id: &'a str,
    dir: String,
    seed: u64,
    case: Option<usize>,
    values: BTreeMap<&'a str, &'a Value>,
    status: &'static str,
    error: Option<&'a str>,
    summary: Option<&'a RunSummary>,
}

fn sweep_plot(plan: &BatchPlan, outcomes: &[RunOutcome]) -> SweepPlot {
    let mut metrics = vec!["sim_time_s".to_owned()];
    metrics.extend(metric_names());
    let values = |s: &RunSummary| -> Vec<Option<f64>> {
        let mut v = vec![Some(s.sim_time_s)];
        v.extend(metric_values(&s.metrics).iter().map(|(_, x)| x.as_f64()));
        v
    };
    let mut points = vec![];
    let axes = if plan.sweep.is_empty() {
        // No swept key: one category per variant (the base, then each case).
        let mut labels = vec!["base".to_owned()];
        labels.extend(
            (1..=plan.runs.iter().filter_map(|r| r.case).max().map_or(0, |c| c + 1)).map(|c| format!("case {c}")),
        );
        for (run, outcome) in plan.runs.iter().zip(outcomes) {
            if let RunOutcome::Done(s) = outcome {
                points.push(SweepPoint { levels: vec![run.case.map_or(0, |c| c + 1)], values: values(s) });
            }
        }
        vec![SweepAxis { name: "variant".into(), labels, numeric: None }]
    } else {
        for (run, outcome) in plan.runs.iter().zip(outcomes) {
            if let (Some(levels), RunOutcome::Done(s)) = (&run.levels, outcome) {
                points.push(SweepPoint { levels: levels.clone(), values: values(s) });
            }
        }
        plan.sweep
            .iter()
            .map(|s| {
                let numeric: Option<Vec<f64>> = s
                    .values
                    .iter()
                    .map(|v| match v {
                        Value::Integer(i) => Some(*i as f64),
                        Value::Float(x) if x.is_finite() => Some(*x),
                        _ => None,
                    })
                    .collect();
                SweepAxis { name: s.key.clone(), labels: s.values.iter().map(value_label).collect(), numeric }
            })
            .collect()
    };
    SweepPlot { title: plan.name.clone(), axes, metrics, points }
}

/// Assembles `batch.csv`, `batch.json` and `sweep.svg` in `out_dir` from the run folders of
/// every run of the batch (e.g. after all shards ran). Runs without results appear with
/// status `missing` and are listed in the report; the caller decides whether that is an error.
pub fn merge_batch(plan: &BatchPlan, out_dir: &Path) -> Result<BatchReport, BatchError> {
    ensure_dir(out_dir)?;
    let outcomes: Vec<RunOutcome> = plan.runs.iter().map(|r| read_outcome(&run_dir(out_dir, &r.id), &r.id)).collect();
    let mut report = BatchReport { total: plan.runs.len(), ..Default::default() };
    for (run, o) in plan.runs.iter().zip(&outcomes) {
        *report.counts.entry(o.status().into()).or_default() += 1;
        if *o == RunOutcome::Missing {
            report.missing.push(run.id.clone());
        }
    }
    let csv_path = out_dir.join("batch.csv");
    write_atomic(&csv_path, batch_csv(plan, &outcomes).as_bytes())?;
    let json = BatchJson {
        name: &plan.name,
        batch_file: plan.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        base: &plan.base,
        keys: &plan.columns,
        runs_total: plan.runs.len(),
        counts: &report.counts,
        missing: &report.missing,
        runs: plan
            .runs
            .iter()
            .zip(&outcomes)
            .map(|(run, o)| RunJson {
                index: run.index,
                id: &run.id,
                dir: format!("runs/{}", run.id),
                seed: run.seed,
                case: run.case.map(|c| c + 1),
                values: plan
                    .columns
                    .iter()
                    .zip(&run.values)
                    .filter_map(|(k, v)| Some((k.as_str(), v.as_ref()?)))
                    .collect(),
                status: o.status(),
                error: match o {
                    RunOutcome::Failed(f) => Some(&f.error),
                    _ => None,
                },
                summary: match o {
                    RunOutcome::Done(s) => Some(s),
                    _ => None,
                },
            })
            .collect(),
    };
    let mut text = serde_json::to_string_pretty(&json).expect("batch.json serialises");
    text.push('\n');
    let json_path = out_dir.join("batch.json");
    write_atomic(&json_path, text.as_bytes())?;
    let svg = render_sweep_svg(&sweep_plot(plan, &outcomes)).map_err(|e| BatchError::Render(e.to_string()))?;
    let svg_path = out_dir.join("sweep.svg");
    write_atomic(&svg_path, svg.as_bytes())?;
    report.files = vec![csv_path, json_path, svg_path];
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_paths_parse_with_indices() {
        assert_eq!(parse_key("a.b[2].c"), Some(vec![Part::Key("a"), Part::Key("b"), Part::Index(2), Part::Key("c")]));
        for bad in ["", "a..b", ".a", "a[x]", "a[1", "a]1["] {
            assert_eq!(parse_key(bad), None, "{bad}");
        }
    }

    #[test]
    fn set_key_coerces_integers_into_float_keys_and_creates_tables() {
        let mut t: toml::Table = toml::from_str("[leaders]\nstiffness = 1.5\ncount = 4\n[[w]]\nr = 1.0\n").unwrap();
        set_key(&mut t, "leaders.stiffness", &Value::Integer(3)).unwrap();
        set_key(&mut t, "leaders.count", &Value::Integer(6)).unwrap();
        set_key(&mut t, "followers.law", &Value::String("lloyd".into())).unwrap();
        set_key(&mut t, "w[0].r", &Value::Integer(2)).unwrap();
        assert_eq!(get_key(&t, "leaders.stiffness"), Some(&Value::Float(3.0)));
        assert_eq!(get_key(&t, "leaders.count"), Some(&Value::Integer(6)));
        assert_eq!(get_key(&t, "followers.law"), Some(&Value::String("lloyd".into())));
        assert_eq!(get_key(&t, "w[0].r"), Some(&Value::Float(2.0)));
        assert!(set_key(&mut t, "w[3].r", &Value::Integer(2)).unwrap_err().contains("has 1 entries"));
        assert!(set_key(&mut t, "leaders.count.x", &Value::Integer(2)).unwrap_err().contains("not a table"));
    }

    #[test]
    fn shards_parse_and_partition() {
        assert_eq!("1/3".parse::<Shard>().unwrap(), Shard { index: 1, count: 3 });
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        let shards: Vec<Shard> = (0..3).map(|k| Shard { index: k, count: 3 }).collect();
        for i in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.contains(i)).count(), 1);
        }
    }

    #[test]
    fn error_keys_concern_their_override() {
        assert!(concerns("leaders.stiffness", "leaders.stiffness"));
        assert!(concerns("world.obstacles[0].radius", "world.obstacles"));
        assert!(concerns("leaders", "leaders.stifness"));
        assert!(!concerns("leaders.stiffness_x", "leaders.stiffness"));
        assert!(!concerns("sim.dt_s", "leaders.stiffness"));
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(csv_field("plain"), "plain");
    }
}
