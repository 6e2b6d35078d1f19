//! Expanding a batch file into its runs: the product of the `[sweep]` lists (last key
//! fastest), each once per seed, then every `[[cases]]` entry once per seed.
//!
//! Each run is the base scenario's resolved TOML table with the run's overrides set
//! ([`KeyPath::set`]), parsed and validated like a scenario file, plus the leader checks that
//! need no planning. Its id is the first 12 hex digits of the SHA-256 of that scenario's TOML
//! with the name blanked. An error names the batch file, the line and column of the
//! override (or value) it is about, the scenario key and the problem. The work per run is
//! independent of the number of runs (duplicates are found through hash maps).

use super::{BatchError, BatchPlan, BatchRun, Shard, SweepKey};
use crate::docindex::DocIndex;
use crate::keypath::KeyPath;
use crate::registry::Registries;
use crate::scenario::{
    LoadedScenario, Location, ScenarioError, is_folder_name, parse_scenario_with, read_input, scenario_from_table,
};
use crate::simulation::leader_start_key;
use herd_core::rng::{Stream, seeded_stream};
use herd_leaders::LeaderNetwork;
use rayon::prelude::*;
use serde::Deserialize;
use sha2::{Digest, Sha256};
use std::collections::hash_map::{DefaultHasher, Entry};
use std::collections::{HashMap, HashSet};
use std::fmt;
use std::hash::{Hash, Hasher};
use std::path::Path;
use toml::Value;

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

/// The most runs one batch file may expand to (`docs/cluster.md`).
pub const MAX_BATCH_RUNS: usize = 1_000_000;

/// Reads, expands and validates a batch file: every run is parsed and checked (including the
/// leader integrator's stability limit) before this returns. Names (`planner.kind`,
/// `followers.law`) are the built-ins; see [`load_batch_with`].
pub fn load_batch(path: &Path) -> Result<BatchPlan, BatchError> {
    load_batch_with(path, &Registries::default())
}

/// [`load_batch`] accepting the planner kinds and coverage laws of `registries` (run the
/// batch with the same registries in [`crate::BatchOptions`]).
pub fn load_batch_with(path: &Path, registries: &Registries) -> Result<BatchPlan, BatchError> {
    load_batch_shard(path, registries, None)
}

/// [`load_batch_with`] building and validating only the runs of `shard` (all without one):
/// what one job of a job array needs. The plan knows the batch's size
/// ([`BatchPlan::total`]) but holds only the shard's runs; a duplicate run is found among
/// them here and among all runs by `--merge` (which loads every run).
pub fn load_batch_shard(path: &Path, registries: &Registries, shard: Option<Shard>) -> Result<BatchPlan, BatchError> {
    let text = read_input(path).map_err(|e| {
        BatchError::Input(ScenarioError::Parse {
            location: Location { path: path.to_owned(), line_col: None },
            key: None,
            message: format!("cannot read batch file: {e}"),
        })
    })?;
    parse_batch_shard(&text, path, registries, shard)
}

/// [`load_batch`] on text; `path` names the file in messages and anchors `base`.
pub fn parse_batch(text: &str, path: &Path) -> Result<BatchPlan, BatchError> {
    parse_batch_with(text, path, &Registries::default())
}

/// [`load_batch_with`] on text.
pub fn parse_batch_with(text: &str, path: &Path, registries: &Registries) -> Result<BatchPlan, BatchError> {
    parse_batch_shard(text, path, registries, None)
}

/// [`load_batch_shard`] on text.
pub fn parse_batch_shard(
    text: &str,
    path: &Path,
    registries: &Registries,
    shard: Option<Shard>,
) -> Result<BatchPlan, BatchError> {
    let file = BatchFile { path, index: DocIndex::new(text), registries };
    let toml: BatchToml = toml::from_str(text).map_err(|e| BatchError::Input(file.index.parse_error(path, &e)))?;
    let name = match &toml.name {
        Some(n) => n.clone(),
        None => path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "batch".into()),
    };
    if !is_folder_name(&name) {
        return Err(file.err(&KeyPath::key("name"), "name", format!("{name:?} cannot name an output folder")));
    }
    let base_table = file.base_table(&toml)?;
    let seeds = file.seeds(toml.seeds.as_deref())?;
    let sweep = file.sweep(&toml)?;
    let cases = file.cases(&toml)?;
    // The CSV columns: swept keys, then keys set only by cases (first appearance).
    let mut columns: Vec<KeyPath> = sweep.iter().map(|s| s.key.clone()).collect();
    let mut seen: HashSet<KeyPath> = columns.iter().cloned().collect();
    for (key, _) in cases.iter().flatten() {
        if seen.insert(key.clone()) {
            columns.push(key.clone());
        }
    }

    let combos: usize = sweep.iter().map(|s| s.values.len()).product();
    let variant_count = combos.checked_add(cases.len());
    let total = variant_count.and_then(|v| v.checked_mul(seeds.len())).filter(|&t| t <= MAX_BATCH_RUNS);
    let Some(total) = total else {
        let message = format!(
            "the sweep has {} combinations (the product of its list lengths) times {} seeds, more than the {} runs a \
             batch may have; split it into several batch files",
            herd_core::error::Short(sweep.iter().map(|s| s.values.len() as f64).product::<f64>()),
            seeds.len(),
            MAX_BATCH_RUNS
        );
        return Err(file.err(&KeyPath::key("sweep"), "sweep", message));
    };
    // Build and validate the runs of the shard (all without one) in parallel; the first
    // error in batch order is the one reported, so the message does not depend on timing.
    let build = |i: usize| -> Result<BatchRun, BatchError> {
        let variant = variant_at(&sweep, &cases, combos, i / seeds.len());
        let (seed, seed_index) = (seeds[i % seeds.len()], i % seeds.len());
        let spec = RunSpec { variant: &variant, seed, seed_index };
        let (scenario, id) = file.build_run(&base_table, &spec)?;
        let resolved = toml::Table::try_from(&scenario.config).expect("a scenario serialises to a table");
        Ok(BatchRun {
            index: i,
            id,
            seed: scenario.config.sim.seed,
            case: variant.case,
            levels: variant.levels.clone(),
            values: columns.iter().map(|k| k.get(&resolved).cloned()).collect(),
            scenario,
        })
    };
    let selected: Vec<usize> = (0..total).filter(|&i| shard.is_none_or(|s| s.contains(i))).collect();
    let built: Vec<Result<BatchRun, BatchError>> = selected.par_iter().map(|&i| build(i)).collect();
    let mut runs: Vec<BatchRun> = Vec::with_capacity(built.len());
    let mut ids: HashMap<String, usize> = HashMap::with_capacity(built.len());
    for run in built {
        let run = run?;
        match ids.entry(run.id.clone()) {
            Entry::Occupied(other) => {
                let variant = variant_at(&sweep, &cases, combos, run.index / seeds.len());
                let spec = RunSpec { variant: &variant, seed: seeds[run.index % seeds.len()], seed_index: 0 };
                let (doc_key, key) = spec.first_override();
                let message = format!(
                    "run with {} is the same scenario as run {} (id {}); drop one",
                    spec.describe(),
                    runs[*other.get()].index + 1,
                    run.id
                );
                return Err(file.err(&doc_key, key, message));
            }
            Entry::Vacant(slot) => {
                slot.insert(runs.len());
            }
        }
        runs.push(run);
    }
    Ok(BatchPlan { path: path.to_owned(), name, base: toml.base, sweep, columns, runs, total, shard })
}

/// The batch file being expanded: where errors point.
struct BatchFile<'a> {
    path: &'a Path,
    index: DocIndex,
    registries: &'a Registries,
}

/// One override of one run, with where it is written in the batch file.
struct Override<'a> {
    key: &'a KeyPath,
    value: &'a Value,
    /// The value's place in the batch file (`sweep.leaders.stiffness[2]`,
    /// `cases[0].followers.count`).
    doc_key: KeyPath,
    /// How a message introduces it.
    what: String,
}

/// One variant of the base scenario before seeds.
struct Variant<'a> {
    /// Which `[[cases]]` entry, or `None` for a sweep combination.
    case: Option<usize>,
    /// For sweep combinations: the index of each swept key's value.
    levels: Option<Vec<usize>>,
    overrides: Vec<Override<'a>>,
}

/// One run to build: a variant and a seed.
struct RunSpec<'a> {
    variant: &'a Variant<'a>,
    /// `None`: the scenario's own `sim.seed`.
    seed: Option<u64>,
    /// Position of the seed in `seeds`.
    seed_index: usize,
}

impl RunSpec<'_> {
    /// `leaders.stiffness = 150.0, seed 2`, for messages.
    fn describe(&self) -> String {
        let mut parts: Vec<String> =
            self.variant.overrides.iter().map(|o| format!("{} = {}", o.key, o.value)).collect();
        if let Some(s) = self.seed {
            parts.push(format!("seed {s}"));
        }
        if parts.is_empty() { "the base scenario".to_owned() } else { parts.join(", ") }
    }

    /// Where a message about the whole run points: its first override, else `base`.
    fn first_override(&self) -> (KeyPath, String) {
        match self.variant.overrides.first() {
            Some(o) => (o.doc_key.clone(), o.key.to_string()),
            None => (KeyPath::key("base"), "base".to_owned()),
        }
    }
}

/// Variant `n` in batch order: the sweep product (last key fastest; `combos` = its size),
/// then the cases.
fn variant_at<'a>(
    sweep: &'a [SweepKey],
    cases: &'a [Vec<(KeyPath, &'a Value)>],
    combos: usize,
    n: usize,
) -> Variant<'a> {
    if n < combos {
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
                doc_key: KeyPath::key("sweep").join(&s.key).index(l),
                what: format!("[sweep] value {}", s.values[l]),
            })
            .collect();
        return Variant { case: None, levels: Some(levels), overrides };
    }
    let c = n - combos;
    let overrides = cases[c]
        .iter()
        .map(|(k, v)| Override {
            key: k,
            value: v,
            doc_key: case_key(c).join(k),
            what: format!("[[cases]] entry {} value {v}", c + 1),
        })
        .collect();
    Variant { case: Some(c), levels: None, overrides }
}

/// `cases[c]`, the place of case `c` in the batch file.
fn case_key(c: usize) -> KeyPath {
    KeyPath::key("cases").index(c)
}

impl BatchFile<'_> {
    /// An error about the batch file's `doc_key` (located at it or its nearest ancestor),
    /// reported for scenario key `key`.
    fn err(&self, doc_key: &KeyPath, key: impl fmt::Display, message: String) -> BatchError {
        BatchError::Input(ScenarioError::Invalid {
            location: self.index.locate(self.path, doc_key),
            key: key.to_string(),
            message,
        })
    }

    /// The byte where `doc_key` is written (for file order), `usize::MAX` if it is not.
    fn position(&self, doc_key: &KeyPath) -> usize {
        self.index.span_of(doc_key).map_or(usize::MAX, |s| s.start)
    }

    /// The base scenario, resolved (every default filled in, so integer overrides of float
    /// keys are coerced and every run starts from the same complete table), with the batch's
    /// `figures` and `replay`.
    fn base_table(&self, toml: &BatchToml) -> Result<toml::Table, BatchError> {
        let base = KeyPath::key("base");
        let base_path = self.path.parent().unwrap_or(Path::new("")).join(&toml.base);
        let base_text = read_input(&base_path)
            .map_err(|e| self.err(&base, "base", format!("cannot read base scenario {}: {e}", base_path.display())))?;
        let scenario = parse_scenario_with(&base_text, &base_path, self.registries)
            .map_err(|e| self.err(&base, "base", format!("base scenario is invalid: {e}")))?;
        let mut table: toml::Table =
            toml::from_str(&scenario.resolved_toml()).expect("a resolved scenario parses as TOML");
        table.insert("name".into(), Value::String("batch-run".into()));
        for (key, on) in [("output.figures", toml.figures), ("output.replay", toml.replay)] {
            let key: KeyPath = key.parse().expect("a valid key path");
            key.set(&mut table, &Value::Boolean(on)).expect("output is a table");
        }
        Ok(table)
    }

    /// `seeds`: `[None]` without it.
    fn seeds(&self, seeds: Option<&[u64]>) -> Result<Vec<Option<u64>>, BatchError> {
        let doc_key = KeyPath::key("seeds");
        let Some(seeds) = seeds else { return Ok(vec![None]) };
        if seeds.is_empty() {
            return Err(self.err(&doc_key, "seeds", "must list at least one seed".into()));
        }
        let mut seen = HashSet::with_capacity(seeds.len());
        for (i, x) in seeds.iter().enumerate() {
            if !seen.insert(x) {
                return Err(self.err(&doc_key.index(i), "seeds", format!("seed {x} is listed twice")));
            }
        }
        Ok(seeds.iter().map(|&x| Some(x)).collect())
    }

    /// Checks a swept or case key written at `doc_key`.
    fn check_key(&self, toml: &BatchToml, doc_key: &KeyPath, key: &KeyPath) -> Result<(), BatchError> {
        if key.check().is_err() {
            let message = format!("`{key}` is not a dotted scenario key like `leaders.stiffness`");
            return Err(self.err(doc_key, key, message));
        }
        let text = key.to_string();
        if text == "name" {
            return Err(self.err(doc_key, key, "the run name is set by the batch (to the run id)".into()));
        }
        if toml.seeds.is_some() && (text == "sim" || text == "sim.seed") {
            return Err(self.err(doc_key, key, "sim.seed is set by `seeds`; sweep it there or drop `seeds`".into()));
        }
        Ok(())
    }

    /// `[sweep]`, flattened, in file order.
    fn sweep(&self, toml: &BatchToml) -> Result<Vec<SweepKey>, BatchError> {
        let section = KeyPath::key("sweep");
        let mut flat = KeyPath::flatten(&toml.sweep);
        flat.sort_by_cached_key(|(k, _)| self.position(&section.join(k)));
        let mut sweep = vec![];
        for (key, value) in flat {
            let doc_key = section.join(&key);
            self.check_key(toml, &doc_key, &key)?;
            let Value::Array(values) = value else {
                let message = format!("a swept key needs a list of values, got {}", value.type_str());
                return Err(self.err(&doc_key, &key, message));
            };
            if values.is_empty() {
                return Err(self.err(&doc_key, &key, "the list of values is empty".into()));
            }
            if let Some(i) = first_repeat(values) {
                return Err(self.err(&doc_key.index(i), &key, format!("value {} is listed twice", values[i])));
            }
            sweep.push(SweepKey { key, values: values.clone() });
        }
        Ok(sweep)
    }

    /// `[[cases]]`, each flattened, in file order.
    fn cases<'t>(&self, toml: &'t BatchToml) -> Result<Vec<Vec<(KeyPath, &'t Value)>>, BatchError> {
        let mut cases = vec![];
        for (c, table) in toml.cases.iter().enumerate() {
            let mut flat = KeyPath::flatten(table);
            flat.sort_by_cached_key(|(k, _)| self.position(&case_key(c).join(k)));
            for (key, _) in &flat {
                self.check_key(toml, &case_key(c).join(key), key)?;
            }
            cases.push(flat);
        }
        Ok(cases)
    }

    /// Builds and validates one run; returns it with its id (and `name` set to the id).
    fn build_run(&self, base: &toml::Table, spec: &RunSpec<'_>) -> Result<(LoadedScenario, String), BatchError> {
        let mut table = base.clone();
        for o in &spec.variant.overrides {
            o.key.set(&mut table, o.value).map_err(|e| self.err(&o.doc_key, o.key, in_base(&e)))?;
        }
        if let Some(s) = spec.seed {
            let doc_key = KeyPath::key("seeds").index(spec.seed_index);
            let seed =
                i64::try_from(s).map_err(|_| self.err(&doc_key, "seeds", format!("seed {s} is above {}", i64::MAX)))?;
            let key: KeyPath = "sim.seed".parse().expect("a valid key path");
            key.set(&mut table, &Value::Integer(seed)).expect("sim is a table");
        }
        // Blame the override the scenario error is about, else the whole combination.
        let blame = |key: &str, message: &str| -> BatchError {
            let about = KeyPath::parse(key).ok();
            match spec.variant.overrides.iter().find(|o| about.as_ref().is_some_and(|k| concerns(k, o.key))) {
                Some(o) => self.err(&o.doc_key, key, format!("{}: {message}", o.what)),
                None => {
                    let (doc_key, _) = spec.first_override();
                    self.err(&doc_key, key, format!("run with {}: {message}", spec.describe()))
                }
            }
        };
        let mut scenario = scenario_from_table(&table, self.path, self.registries).map_err(|e| match &e {
            ScenarioError::Parse { key, message, .. } => blame(key.as_deref().unwrap_or(""), message),
            ScenarioError::Invalid { key, message, .. } => blame(key, message),
            ScenarioError::Read { .. } => BatchError::Input(e),
        })?;
        check_leaders(&scenario).map_err(|(key, message)| blame(&key, &message))?;
        scenario.config.name.clear();
        let id = short_hash(&toml::to_string(&scenario.config).expect("a validated scenario serialises"));
        scenario.config.name = id.clone();
        Ok((scenario, id))
    }
}

/// A [`KeyPath::set`] error on the base scenario's table, as the batch file's message.
fn in_base(e: &crate::keypath::KeyPathError) -> String {
    use crate::keypath::KeyPathError as E;
    match e {
        E::NotATable { at, .. } => format!("`{at}` is not a table in the base scenario"),
        E::NotAnArray { at, index, .. } => {
            format!("`{at}` is not an array in the base scenario, cannot take [{index}]")
        }
        E::IndexOutOfRange { at, index, len, .. } => {
            format!("`{at}` has {len} entries in the base scenario, no [{index}]")
        }
        other => other.to_string(),
    }
}

/// Whether the scenario error about `err` is about the override of `key`: the same key, or
/// one inside the other.
fn concerns(err: &KeyPath, key: &KeyPath) -> bool {
    err.starts_with(key) || key.starts_with(err)
}

/// The first 12 hex digits of the SHA-256 of `text`.
fn short_hash(text: &str) -> String {
    let digest = Sha256::digest(text.as_bytes());
    digest.iter().take(6).map(|b| format!("{b:02x}")).collect()
}

/// The index of the first value equal to an earlier one.
fn first_repeat(values: &[Value]) -> Option<usize> {
    let mut seen: HashMap<u64, Vec<usize>> = HashMap::with_capacity(values.len());
    for (i, v) in values.iter().enumerate() {
        let mut h = DefaultHasher::new();
        hash_value(v, &mut h);
        let same = seen.entry(h.finish()).or_default();
        if same.iter().any(|&j| values[j] == *v) {
            return Some(i);
        }
        same.push(i);
    }
    None
}

/// Hashes a TOML value consistently with its `==` (equal values hash alike: `0.0` and `-0.0`,
/// tables in any key order).
fn hash_value(v: &Value, h: &mut impl Hasher) {
    std::mem::discriminant(v).hash(h);
    match v {
        Value::String(s) => s.hash(h),
        Value::Integer(i) => i.hash(h),
        Value::Float(x) => (if *x == 0.0 { 0 } else { x.to_bits() }).hash(h),
        Value::Boolean(b) => b.hash(h),
        Value::Datetime(d) => d.to_string().hash(h),
        Value::Array(a) => {
            a.len().hash(h);
            a.iter().for_each(|x| hash_value(x, h));
        }
        Value::Table(t) => {
            let mut keys: Vec<&String> = t.keys().collect();
            keys.sort_unstable();
            for k in keys {
                k.hash(h);
                hash_value(&t[k], h);
            }
        }
    }
}

/// The checks of a run's start that need no planning: the leader network can be built and
/// the time step is within its integrator's stability limit. Returns (scenario key, message).
fn check_leaders(s: &LoadedScenario) -> Result<(), (String, String)> {
    let cfg = &s.config;
    let built = LeaderNetwork::new(&cfg.leaders, s.start, &mut seeded_stream(cfg.sim.seed, Stream::LeaderInit))
        .and_then(|n| n.check_time_step(cfg.sim.dt_s));
    match built.as_ref().err().and_then(leader_start_key) {
        Some(k) => Err((k.key, k.message)),
        // Anything else is a property of the run, recorded when it runs.
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(s: &str) -> KeyPath {
        s.parse().unwrap()
    }

    #[test]
    fn error_keys_concern_their_override() {
        assert!(concerns(&key("leaders.stiffness"), &key("leaders.stiffness")));
        assert!(concerns(&key("world.obstacles[0].radius"), &key("world.obstacles")));
        assert!(concerns(&key("leaders"), &key("leaders.stifness")));
        assert!(!concerns(&key("leaders.stiffness_x"), &key("leaders.stiffness")));
        assert!(!concerns(&key("sim.dt_s"), &key("leaders.stiffness")));
    }

    #[test]
    fn repeated_values_are_found_as_by_equality() {
        let v = |s: &str| match toml::from_str::<toml::Table>(&format!("v = {s}")).unwrap().remove("v") {
            Some(Value::Array(a)) => a,
            other => panic!("{other:?}"),
        };
        assert_eq!(first_repeat(&v("[1, 2.0, 3]")), None);
        assert_eq!(first_repeat(&v("[1, 1.0, 1]")), Some(2), "an integer is not its float");
        assert_eq!(first_repeat(&v("[0.0, -0.0]")), Some(1));
        assert_eq!(first_repeat(&v("[nan, nan]")), None);
        assert_eq!(first_repeat(&v("[{ a = 1, b = [2] }, { b = [2], a = 1 }]")), Some(1));
        assert_eq!(first_repeat(&v("[\"a\", \"b\", \"a\"]")), Some(2));
    }
}
