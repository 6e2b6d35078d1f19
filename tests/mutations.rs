//! Random mutations of the bundled scenarios and batch files, fed to loading and to the start
//! of a run: never a panic, a hang or an unexpected exit status, and every rejection names a
//! key or a line.
//!
//! A case takes one input (every `scenarios/*.toml`, `tests/minimal.toml`, every
//! `scenarios/batches/*.toml`) and applies one to three mutations drawn by proptest from a
//! fixed seed. Some are structural, on the parsed `toml::Table`, which is then written again:
//! numbers to edge values, type changes, arrays grown, shrunk, emptied and nested, strings,
//! keys deleted, renamed or set (schema keys absent from the file too, to edge values, valid
//! names or raw literals such as `18446744073709551615`), entries duplicated; for batch files
//! also sweep lists, seeds, `base` (missing, a folder, a mutated copy of a bundled scenario)
//! and cases. Others are on the text: a `key = value` line repeated (a duplicate key), a line
//! deleted, a table header repeated, a number literal replaced, the text cut short, a
//! character inserted, a value quoted.
//!
//! - Scenario cases run `herd check FILE` (plan, stability limit, first state; no step) with a
//!   wall-clock limit: exit 0, or exit 2 with a message naming a key (``key ` ``) or a line
//!   (`:LINE:COL`). Exit 1 (a property of the run, e.g. no path to the goal) needs a message
//!   and is listed, not judged. `herd check` writes no file, and on exit 0 the resolved
//!   scenario it prints is a TOML table that loads again (it is every run's `scenario.toml`
//!   and what a batch expands from).
//! - Batch cases call [`herd_sim::batch::parse_batch`] in this process under `catch_unwind`:
//!   an error (with its sources) names a key or a line; a plan that loads has the start of
//!   one of its runs not seen before checked ([`herd_sim::Simulation::new`]). A mutated file
//!   that would expand to more than [`MAX_RUNS`] runs is not expanded; one probe checks a
//!   4-million-run sweep apart (rejected, or expanded, within [`PROBE_LIMIT`]).
//! - A few fixed cases run first: `leaders.count = 100000` (validation accepts up to a
//!   million) starts within the time limit; a batch whose base holds an integer above
//!   `i64::MAX` is an error, not a panic.
//!
//! Every failure of a run is collected before the test fails, deduplicated by (exit status,
//! first line of the message with numbers blanked), and reported with the input, the
//! mutations and the mutated text, reduced to one mutation when one alone fails the same way.
//! The report also lists the exit-1 messages and the messages longer than 400 bytes.
//!
//! Environment: `HERD_MUTATIONS=N` scenario cases and N batch cases (default
//! [`DEFAULT_CASES`]); `HERD_MUTATIONS_SEED=S` another seed (a number); `HERD_MUTATIONS_OUT=DIR`
//! writes there `report.txt`, `cases.txt` (every case and its verdict) and one file per
//! failure class (`class-NN-<input>`, the mutated text; a batch's mutated base too).

mod common;

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::cell::RefCell;
use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use toml::Value;

/// Scenario cases and batch cases each, unless `HERD_MUTATIONS` says otherwise.
const DEFAULT_CASES: usize = 1500;
/// The default seed of the case generator.
const DEFAULT_SEED: u64 = 0x5eed_f00d;
/// Wall-clock limit of one `herd check` (or one batch case): longer is a hang.
const TIMEOUT: Duration = Duration::from_secs(20);
/// Cases run at a time.
const WORKERS: usize = 2;
/// Batch files that would expand to more runs than this are not expanded (each run is parsed
/// and validated; see the probe for large sweeps).
const MAX_RUNS: u128 = 2_000;
/// How long the large-sweep probe may take to reject (or expand) 4 million runs.
const PROBE_LIMIT: Duration = Duration::from_secs(10);

// ---------------------------------------------------------------------------------------------
// Inputs

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Kind {
    Scenario,
    Batch,
}

#[derive(Debug)]
struct Input {
    /// The bundled file (a batch case is parsed as if it were this file, so `base` resolves).
    path: PathBuf,
    /// Its file name (a scenario case is written under this name: the default run name).
    name: String,
    text: String,
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn toml_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

fn input(path: PathBuf) -> Input {
    let text = std::fs::read_to_string(&path).unwrap();
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    Input { path, name, text }
}

// ---------------------------------------------------------------------------------------------
// Mutations

/// One mutation; the `pick`s choose among the candidates of the text it is applied to
/// (modulo their number), the small numbers index the tables of values below.
#[derive(Clone, Debug)]
enum Mutation {
    // Structural: on the parsed table, written again.
    Number {
        pick: u32,
        edge: u8,
    },
    Retype {
        pick: u32,
        to: u8,
    },
    Array {
        pick: u32,
        op: u8,
        n: u8,
    },
    Str {
        pick: u32,
        to: u8,
    },
    DeleteKey {
        pick: u32,
    },
    RenameKey {
        pick: u32,
        to: u8,
    },
    DuplicateElement {
        pick: u32,
    },
    /// A key of the scenario schema (maybe absent from the file) set to a value of the pool.
    SetKey {
        key: u8,
        value: u8,
    },
    /// A number of the scenario schema (maybe absent) set to an edge value of its kind.
    SetNumber {
        key: u8,
        edge: u8,
    },
    /// A key that takes a name set to one of its valid names.
    SetChoice {
        key: u8,
        variant: u8,
    },
    /// A number of the scenario schema set to a literal of [`LITERALS`], written as is.
    SetLiteral {
        key: u8,
        literal: u8,
    },
    // Text-level.
    DuplicateLine {
        pick: u32,
    },
    DeleteLine {
        pick: u32,
    },
    DuplicateTable {
        pick: u32,
        body: bool,
    },
    NumberText {
        pick: u32,
        literal: u8,
    },
    Truncate {
        at: u32,
    },
    Insert {
        at: u32,
        what: u8,
    },
    QuoteValue {
        pick: u32,
    },
    // Batch files.
    Sweep {
        pick: u32,
        op: u8,
        n: u16,
    },
    SweepKey {
        key: u8,
        value: u8,
        len: u8,
    },
    Seeds {
        op: u8,
        n: u16,
    },
    Base {
        to: u8,
    },
    Case {
        key: u8,
        value: u8,
        op: u8,
    },
    /// `base` names a mutated copy of a bundled scenario (written next to the case).
    MutatedBase {
        scenario: u8,
        mutations: Vec<Mutation>,
    },
}

fn common_mutation() -> BoxedStrategy<Mutation> {
    prop_oneof![
        4 => (any::<u32>(), any::<u8>()).prop_map(|(pick, edge)| Mutation::Number { pick, edge }),
        2 => (any::<u32>(), any::<u8>()).prop_map(|(pick, to)| Mutation::Retype { pick, to }),
        2 => (any::<u32>(), any::<u8>(), any::<u8>()).prop_map(|(pick, op, n)| Mutation::Array { pick, op, n }),
        2 => (any::<u32>(), any::<u8>()).prop_map(|(pick, to)| Mutation::Str { pick, to }),
        2 => any::<u32>().prop_map(|pick| Mutation::DeleteKey { pick }),
        1 => (any::<u32>(), any::<u8>()).prop_map(|(pick, to)| Mutation::RenameKey { pick, to }),
        1 => any::<u32>().prop_map(|pick| Mutation::DuplicateElement { pick }),
        1 => any::<u32>().prop_map(|pick| Mutation::DuplicateLine { pick }),
        1 => any::<u32>().prop_map(|pick| Mutation::DeleteLine { pick }),
        1 => (any::<u32>(), any::<bool>()).prop_map(|(pick, body)| Mutation::DuplicateTable { pick, body }),
        2 => (any::<u32>(), any::<u8>()).prop_map(|(pick, literal)| Mutation::NumberText { pick, literal }),
        1 => any::<u32>().prop_map(|at| Mutation::Truncate { at }),
        1 => (any::<u32>(), any::<u8>()).prop_map(|(at, what)| Mutation::Insert { at, what }),
        1 => any::<u32>().prop_map(|pick| Mutation::QuoteValue { pick }),
    ]
    .boxed()
}

fn scenario_mutation() -> BoxedStrategy<Mutation> {
    prop_oneof![
        11 => common_mutation(),
        3 => (any::<u8>(), any::<u8>()).prop_map(|(key, value)| Mutation::SetKey { key, value }),
        5 => (any::<u8>(), any::<u8>()).prop_map(|(key, edge)| Mutation::SetNumber { key, edge }),
        3 => (any::<u8>(), any::<u8>()).prop_map(|(key, variant)| Mutation::SetChoice { key, variant }),
        3 => (any::<u8>(), any::<u8>()).prop_map(|(key, literal)| Mutation::SetLiteral { key, literal }),
    ]
    .boxed()
}

fn batch_mutation() -> BoxedStrategy<Mutation> {
    prop_oneof![
        10 => common_mutation(),
        4 => (any::<u32>(), any::<u8>(), any::<u16>()).prop_map(|(pick, op, n)| Mutation::Sweep { pick, op, n }),
        2 => (any::<u8>(), any::<u8>(), 1..=3u8).prop_map(|(key, value, len)| Mutation::SweepKey { key, value, len }),
        2 => (any::<u8>(), any::<u16>()).prop_map(|(op, n)| Mutation::Seeds { op, n }),
        2 => any::<u8>().prop_map(|to| Mutation::Base { to }),
        2 => (any::<u8>(), any::<u8>(), any::<u8>()).prop_map(|(key, value, op)| Mutation::Case { key, value, op }),
        3 => (any::<u8>(), prop::collection::vec(scenario_mutation(), 1..=2))
            .prop_map(|(scenario, mutations)| Mutation::MutatedBase { scenario, mutations }),
    ]
    .boxed()
}

/// The keys of the scenario schema (docs/scenarios.md).
const SCENARIO_KEYS: &[&str] = &[
    "name",
    "world.bounds",
    "world.obstacles",
    "world.obstacles[0].shape",
    "world.obstacles[0].center",
    "world.obstacles[0].radius",
    "world.obstacles[0].half_extents",
    "world.obstacles[0].rotation_deg",
    "world.obstacles[0].points",
    "world.obstacles[0].velocity_mps",
    "world.obstacles[0].track",
    "world.bounds_are_walls",
    "start.position",
    "start.heading_deg",
    "goal.position",
    "goal.radius",
    "planner.kind",
    "planner.resolution_m",
    "planner.clearance_m",
    "planner.margin_m",
    "planner.speed_mps",
    "planner.ramp_time_s",
    "planner.max_smoothing_iterations",
    "planner.max_samples",
    "planner.step_m",
    "planner.neighbours",
    "planner.goal_bias",
    "planner.knowledge",
    "planner.potential_field.attractive_gain",
    "planner.potential_field.repulsive_gain",
    "planner.potential_field.influence_m",
    "planner.potential_field.escape_budget_cells",
    "leaders.count",
    "leaders.spacing_m",
    "leaders.mass_kg",
    "leaders.stiffness",
    "leaders.damping",
    "leaders.damper",
    "leaders.friction",
    "leaders.tracking_servo",
    "leaders.tracking_gain",
    "leaders.orienting_gain",
    "leaders.sensing_gain",
    "leaders.safe_distance_m",
    "leaders.sensing_range_m",
    "leaders.max_sensing_force",
    "leaders.integrator",
    "leaders.init_perturbation_m",
    "leaders.reference",
    "leaders.reference_lag_m",
    "leaders.obstacle_response",
    "leaders.min_clearance_m",
    "leaders.barrier_rate",
    "followers.count",
    "followers.init",
    "followers.positions",
    "followers.law",
    "followers.gain",
    "followers.transform",
    "followers.max_speed_mps",
    "followers.update_period_s",
    "followers.sensing_range_m",
    "followers.min_clearance_m",
    "followers.barrier_rate",
    "followers.density.kind",
    "followers.density.components",
    "sim.dt_s",
    "sim.t_max_s",
    "sim.seed",
    "sim.abort_strain",
    "sim.goal_speed_mps",
    "sim.stall_s",
    "sim.on_collision",
    "output.dir",
    "output.every_s",
    "output.figures",
    "output.replay",
    "output.followers",
];

/// The numbers of the scenario schema with their defaults (an integer default: an integer key).
const NUMBER_KEYS: &[(&str, f64, bool)] = &[
    ("world.obstacles[0].radius", 0.5, false),
    ("world.obstacles[0].rotation_deg", 0.0, false),
    ("world.bounds[0][0]", -6.0, false),
    ("world.bounds[1][1]", 5.0, false),
    ("world.obstacles[0].velocity_mps[0]", 0.5, false),
    ("world.obstacles[0].track[0][0]", 0.0, false),
    ("world.obstacles[0].track[1][2]", 1.0, false),
    ("start.heading_deg", 0.0, false),
    ("start.position[0]", 0.0, false),
    ("goal.position[1]", 0.0, false),
    ("goal.radius", 0.5, false),
    ("planner.resolution_m", 0.05, false),
    ("planner.clearance_m", 0.8, false),
    ("planner.margin_m", 0.03, false),
    ("planner.speed_mps", 1.0, false),
    ("planner.ramp_time_s", 2.0, false),
    ("planner.max_smoothing_iterations", 32.0, true),
    ("planner.max_samples", 3000.0, true),
    ("planner.step_m", 1.0, false),
    ("planner.neighbours", 30.0, true),
    ("planner.goal_bias", 0.05, false),
    ("planner.potential_field.attractive_gain", 1.0, false),
    ("planner.potential_field.repulsive_gain", 0.02, false),
    ("planner.potential_field.influence_m", 1.0, false),
    ("planner.potential_field.escape_budget_cells", 1_000_000.0, true),
    ("leaders.count", 10.0, true),
    ("leaders.spacing_m", 1.0, false),
    ("leaders.mass_kg", 1.0, false),
    ("leaders.stiffness", 200.0, false),
    ("leaders.damping", 4.0, false),
    ("leaders.friction", 0.5, false),
    ("leaders.tracking_servo", 5.0, false),
    ("leaders.tracking_gain", 1.0, false),
    ("leaders.orienting_gain", 50.0, false),
    ("leaders.sensing_gain", 0.5, false),
    ("leaders.safe_distance_m", 0.2, false),
    ("leaders.sensing_range_m", 1.0, false),
    ("leaders.max_sensing_force", 20.0, false),
    ("leaders.init_perturbation_m", 0.0, false),
    ("leaders.reference_lag_m", 1.5, false),
    ("leaders.min_clearance_m", 0.05, false),
    ("leaders.barrier_rate", 20.0, false),
    ("followers.count", 20.0, true),
    ("followers.gain", 2.0, false),
    ("followers.max_speed_mps", 3.0, false),
    ("followers.update_period_s", 0.005, false),
    ("followers.sensing_range_m", 1.0, false),
    ("followers.min_clearance_m", 0.05, false),
    ("followers.barrier_rate", 20.0, false),
    ("sim.dt_s", 0.001, false),
    ("sim.t_max_s", 40.0, false),
    ("sim.seed", 1.0, true),
    ("sim.abort_strain", 0.3, false),
    ("sim.goal_speed_mps", 0.05, false),
    ("sim.stall_s", 5.0, false),
    ("output.every_s", 0.05, false),
];

/// The keys that take a name, with every valid name.
const CHOICE_KEYS: &[(&str, &[&str])] = &[
    ("planner.kind", &["potential-field", "dijkstra", "a-star", "rrt-star", "prm"]),
    ("planner.knowledge", &["full", "sensed"]),
    ("leaders.damper", &["isotropic", "axial"]),
    ("leaders.integrator", &["semi-implicit-euler", "rk4"]),
    ("followers.init", &["random-in-domain", "grid", "explicit"]),
    ("followers.law", &["lloyd", "tvd-d1", "tvd-c", "block-jacobi"]),
    ("followers.transform", &["perspective", "bilinear"]),
    ("followers.density.kind", &["uniform", "gaussian-mixture"]),
    ("world.obstacles[0].shape", &["circle", "rectangle", "polygon"]),
];

/// The value at a dotted path (indices included), if any.
fn get_path<'a>(table: &'a toml::Table, dotted: &str) -> Option<&'a Value> {
    let mut cur: Option<&Value> = None;
    for part in dotted.split('.') {
        let (name, idx) = part.split_once('[').map_or((part, ""), |(n, rest)| (n, rest));
        cur = Some(match cur {
            None => table.get(name)?,
            Some(v) => v.as_table()?.get(name)?,
        });
        for i in idx.split('[').filter(|s| !s.is_empty()) {
            let i: usize = i.trim_end_matches(']').parse().ok()?;
            cur = Some(cur?.as_array()?.get(i)?);
        }
    }
    cur
}

/// Keys a batch may sweep or set that are not plain scenario keys (after [`SCENARIO_KEYS`]).
const ODD_BATCH_KEYS: &[&str] = &[
    "leaders.stifness",
    "nope",
    "world.obstacles[9].radius",
    "world.obstacles[0]",
    "world.obstacles[99999999999999999999].radius",
    "world.bounds[0][0]",
    "world.bounds[2]",
    "followers.positions[0]",
    "a..b",
    "x[",
    "[0]",
    "",
    "sim",
    "leaders",
    "sim.seed",
    "name",
    "leaders.count.x",
];

/// A value of the pool used to set keys: plausible values of every key and edge values.
fn pool_value(i: u8) -> Value {
    let f = Value::Float;
    let s = |x: &str| Value::String(x.to_owned());
    let arr = Value::Array;
    let point = |x: f64, y: f64| arr(vec![f(x), f(y)]);
    let table = |pairs: Vec<(&str, Value)>| Value::Table(pairs.into_iter().map(|(k, v)| (k.to_owned(), v)).collect());
    match i % 56 {
        0 => Value::Integer(0),
        1 => Value::Integer(1),
        2 => Value::Integer(4),
        3 => Value::Integer(6),
        4 => Value::Integer(-1),
        5 => Value::Integer(i64::MAX),
        6 => Value::Integer(i64::MIN),
        7 => f(0.0),
        8 => f(-0.0),
        9 => f(0.5),
        10 => f(1e-308),
        11 => f(5e-324),
        12 => f(1e308),
        13 => f(f64::INFINITY),
        14 => f(f64::NEG_INFINITY),
        15 => f(f64::NAN),
        16 => f(1e-3),
        17 => f(100.0),
        18 => f(1e9),
        19 => s(""),
        20 => s("explicit"),
        21 => s("grid"),
        22 => s("gaussian-mixture"),
        23 => s("rk4"),
        24 => s("axial"),
        25 => s("bilinear"),
        26 => s("block-jacobi"),
        27 => s("tvd-c"),
        28 => s("lloyd"),
        29 => s("dijkstra"),
        30 => s("a-star"),
        31 => s(&"x".repeat(300)),
        32 => s("a\u{0}b"),
        33 => s("../x"),
        34 => Value::Boolean(true),
        35 => Value::Boolean(false),
        36 => arr(vec![]),
        37 => point(0.0, 0.0),
        38 => arr(vec![f(1.0), f(2.0), f(3.0)]),
        39 => arr(vec![point(0.0, 0.0), point(1.0, 1.0)]),
        40 => arr(vec![point(0.0, 0.0), point(1.0, 0.0), point(0.0, 1.0)]),
        41 => table(vec![]),
        42 => arr(vec![table(vec![("mean", point(0.5, 0.5)), ("sigma", f(0.3)), ("weight", f(1.0))])]),
        43 => arr(vec![table(vec![("mean", point(0.5, 0.5)), ("sigma", f(0.0)), ("weight", f(-1.0))])]),
        44 => arr(vec![table(vec![("mean", point(f64::NAN, 1e308)), ("sigma", f(1e-308)), ("weight", f(1e308))])]),
        45 => arr((0..20).map(|k| point(0.1 * f64::from(k), 0.05)).collect()),
        46 => arr(vec![table(vec![("shape", s("circle")), ("center", point(1.0, 0.0)), ("radius", f(0.1))])]),
        47 => arr(vec![table(vec![
            ("shape", s("polygon")),
            ("points", arr(vec![point(3.0, 3.0), point(4.0, 3.0), point(3.0, 4.0)])),
        ])]),
        48 => arr(vec![table(vec![
            ("shape", s("rectangle")),
            ("center", point(3.0, 3.0)),
            ("half_extents", point(1e308, 1e308)),
        ])]),
        49 => f(2.0),
        50 => Value::Integer(2000),
        51 => f(1e-9),
        52 => Value::Integer((1 << 53) + 1),
        53 => f(-1e300),
        54 => Value::Datetime("1979-05-27T07:32:00Z".parse().unwrap()),
        _ => arr(vec![point(-1e308, -1e308), point(1e308, 1e308)]),
    }
}

/// A short text of a value for descriptions (long strings and arrays shortened).
fn show_value(v: &Value) -> String {
    let text = match v {
        Value::String(s) => format!("{s:?}"),
        Value::Float(x) => format!("{x:?}"),
        other => other.to_string(),
    };
    if text.chars().count() > 80 {
        let head: String = text.chars().take(60).collect();
        format!("{head}… ({} chars)", text.chars().count())
    } else {
        text
    }
}

/// One step of a path to a value of a table.
#[derive(Clone, Debug, PartialEq)]
enum Seg {
    Key(String),
    Idx(usize),
}

fn show_path(path: &[Seg]) -> String {
    let mut out = String::new();
    for (n, s) in path.iter().enumerate() {
        match s {
            Seg::Key(k) if n == 0 => out.push_str(k),
            Seg::Key(k) => {
                out.push('.');
                out.push_str(k);
            }
            Seg::Idx(i) => {
                let _ = write!(out, "[{i}]");
            }
        }
    }
    out
}

/// Every value of `table` with its path, depth first in table order.
fn all_values(table: &toml::Table) -> Vec<(Vec<Seg>, Value)> {
    fn walk(path: &mut Vec<Seg>, v: &Value, out: &mut Vec<(Vec<Seg>, Value)>) {
        out.push((path.clone(), v.clone()));
        match v {
            Value::Table(t) => {
                for (k, v) in t {
                    path.push(Seg::Key(k.clone()));
                    walk(path, v, out);
                    path.pop();
                }
            }
            Value::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    path.push(Seg::Idx(i));
                    walk(path, v, out);
                    path.pop();
                }
            }
            _ => {}
        }
    }
    let mut out = vec![];
    for (k, v) in table {
        walk(&mut vec![Seg::Key(k.clone())], v, &mut out);
    }
    out
}

fn get_mut<'a>(table: &'a mut toml::Table, path: &[Seg]) -> Option<&'a mut Value> {
    let (first, rest) = path.split_first()?;
    let Seg::Key(k) = first else { return None };
    let mut cur = table.get_mut(k)?;
    for s in rest {
        cur = match (cur, s) {
            (Value::Table(t), Seg::Key(k)) => t.get_mut(k)?,
            (Value::Array(a), Seg::Idx(i)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// Sets `path` (dotted, with `[i]` indices into existing arrays), creating missing tables.
fn set_path(table: &mut toml::Table, dotted: &str, value: Value) -> Option<()> {
    let mut segs = vec![];
    for part in dotted.split('.') {
        let (name, idx) = match part.split_once('[') {
            Some((n, rest)) => (n, Some(rest.trim_end_matches(']').parse::<usize>().ok()?)),
            None => (part, None),
        };
        segs.push(Seg::Key(name.to_owned()));
        segs.extend(idx.map(Seg::Idx));
    }
    let (last, init) = segs.split_last()?;
    let mut cur: &mut toml::Table = table;
    let mut i = 0;
    while i < init.len() {
        let Seg::Key(k) = &init[i] else { return None };
        let entry = cur.entry(k.clone()).or_insert_with(|| Value::Table(toml::Table::new()));
        let entry = match init.get(i + 1) {
            Some(Seg::Idx(n)) => {
                i += 1;
                entry.as_array_mut()?.get_mut(*n)?
            }
            _ => entry,
        };
        cur = entry.as_table_mut()?;
        i += 1;
    }
    match last {
        Seg::Key(k) => {
            cur.insert(k.clone(), value);
        }
        Seg::Idx(n) => {
            let Some(Seg::Key(k)) = init.last() else { return None };
            *cur.get_mut(k)?.as_array_mut()?.get_mut(*n)? = value;
        }
    }
    Some(())
}

/// Removes the value at `path` from its table or array.
fn remove_path(table: &mut toml::Table, path: &[Seg]) -> Option<Value> {
    let (last, parent) = path.split_last()?;
    if parent.is_empty() {
        let Seg::Key(k) = last else { return None };
        return table.remove(k);
    }
    match (get_mut(table, parent)?, last) {
        (Value::Table(t), Seg::Key(k)) => t.remove(k),
        (Value::Array(a), Seg::Idx(i)) if *i < a.len() => Some(a.remove(*i)),
        _ => None,
    }
}

fn choose<T>(items: &[T], pick: u32) -> Option<&T> {
    (!items.is_empty()).then(|| &items[pick as usize % items.len()])
}

/// Applies `f` to the parsed text and writes it again; `None` if the text does not parse, `f`
/// finds nothing to change or the table cannot be written.
fn structural(text: &str, f: impl FnOnce(&mut toml::Table) -> Option<String>) -> Option<(String, String)> {
    let mut table: toml::Table = toml::from_str(text).ok()?;
    let what = f(&mut table)?;
    let out = toml::to_string(&table).ok()?;
    Some((out, what))
}

/// An edge value for a number.
fn number_edge(v: &Value, edge: u8) -> Option<Value> {
    Some(match v {
        Value::Float(x) => {
            let x = *x;
            let options = [
                0.0,
                -0.0,
                -1.0,
                1e-308,
                5e-324,
                1e308,
                f64::MAX,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NAN,
                1e-9,
                1e9,
                1e300,
                1e-300,
                x * 1e9,
                -x,
                x / 1e9,
                9_007_199_254_740_993.0,
                x * (1.0 + f64::EPSILON),
                x * 2.0,
            ];
            match edge as usize % (options.len() + 2) {
                n if n < options.len() => Value::Float(options[n]),
                n if n == options.len() => Value::Integer(x as i64), // a float key given an integer
                _ => Value::Integer(i64::MAX),
            }
        }
        Value::Integer(i) => {
            let i = *i;
            let options = [
                0,
                -1,
                1,
                i64::MAX,
                i64::MIN,
                (1 << 53) + 1,
                1_000_000_000,
                1_000_000_000_000,
                1_000_000_000_000_000_000,
                i.saturating_mul(1_000_000_000),
                i.saturating_neg(),
                i.saturating_add(1),
                i.saturating_sub(1),
                i.saturating_mul(2),
            ];
            match edge as usize % (options.len() + 3) {
                n if n < options.len() => Value::Integer(options[n]),
                n if n == options.len() => Value::Float(i as f64), // an integer key given a float
                n if n == options.len() + 1 => Value::Float(i as f64 + 0.5),
                _ => Value::Float(1e300),
            }
        }
        _ => return None,
    })
}

/// Another type for a value.
fn retyped(v: &Value, to: u8) -> Value {
    let text = match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    match to % 11 {
        0 => Value::String(text),
        1 => Value::Boolean(true),
        2 => Value::Array(vec![v.clone()]),
        3 => Value::Table([("value".to_owned(), v.clone())].into_iter().collect()),
        4 => Value::Integer(1),
        5 => Value::Float(1.0),
        6 => Value::String("x".into()),
        7 => Value::Datetime("2024-01-01T00:00:00Z".parse().unwrap()),
        8 => Value::Array(vec![]),
        9 => Value::Table(toml::Table::new()),
        _ => Value::Array(vec![Value::String("a".into()), Value::Integer(1)]),
    }
}

/// Another string for a string.
fn new_string(cur: &str, to: u8) -> String {
    let options: [&dyn Fn() -> String; 22] = [
        &|| String::new(),
        &|| "x".repeat(300),
        &|| "x".repeat(200),
        &|| "x".repeat(201),
        &|| "a\u{0}b".into(),
        &|| "\u{1b}[31m".into(),
        &|| "../x".into(),
        &|| "/".into(),
        &|| ".".into(),
        &|| "..".into(),
        &|| "a/b".into(),
        &|| "C:\\x".into(),
        &|| "é✓😀ß".into(),
        &|| "\n".into(),
        &|| " ".into(),
        &|| "rrt-star".into(),
        &|| cur.to_uppercase(),
        &|| format!("{cur} "),
        &|| format!(" {cur}"),
        &|| "tvd-d2".into(),
        &|| "triangle".into(),
        &|| format!("{cur}\u{200b}"),
    ];
    options[to as usize % options.len()]()
}

/// Another name for a key.
fn new_key(cur: &str, to: u8) -> String {
    match to % 8 {
        0 => format!("{cur}_x"),
        1 => cur.to_uppercase(),
        2 => "colour".into(),
        3 => String::new(),
        4 => cur.replace('_', "-"),
        5 => "a.b".into(),
        6 => format!("{cur} "),
        _ => format!("{cur}s"),
    }
}

/// Literals that replace a number in the text.
const LITERALS: &[&str] = &[
    "1e999",
    "-1e999",
    "9223372036854775807",
    "9223372036854775808",
    "-9223372036854775809",
    "18446744073709551615",
    "0x7fffffffffffffff",
    "0xFFFF_FFFF",
    "0o777",
    "0b1011",
    "1_000",
    "1__000",
    "_1",
    "1e-400",
    "+inf",
    "-inf",
    "nan",
    "-nan",
    "+nan",
    "0.",
    ".5",
    "1e",
    "1.e5",
    "00",
    "007",
    "-0",
    "+0.0",
    "-0.0",
    "1.7976931348623157e308",
    "4.9e-324",
    "2.2250738585072014e-308",
    "9007199254740993",
    "\"1.0\"",
    "'1'",
    "true",
    "[]",
    "{}",
    "1979-05-27",
    "07:32:00",
    "1979-05-27T07:32:00Z",
    "1e9",
    "-1",
    "0",
    "3.0e+2",
    "1E3",
    "1e308",
    "-1e308",
];

/// Literals that replace an integer.
const INTEGER_LITERALS: &[&str] = &[
    "9223372036854775807",
    "9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775809",
    "0x7fffffffffffffff",
    "0xffffffffffffffff",
    "0o777",
    "0b1011",
    "1_000",
    "1e3",
    "1.0",
    "-0",
    "+1",
    "00",
    "-1",
    "4294967296",
];

/// Text inserted at a random place.
const INSERTS: &[&str] = &[
    "=",
    "[",
    "]",
    "\"",
    "'",
    "\u{0}",
    "\t",
    "#",
    "\n",
    "\u{feff}",
    "\r",
    "\u{1b}",
    "é",
    "\\",
    ",",
    "{",
    "}",
    " = 1",
    "\n[world]\n",
    "\n[[world.obstacles]]\n",
    "\nname = 1\n",
    "\u{2028}",
    "\u{7f}",
    "\n[sweep]\n",
    "\nbase = \"x\"\n",
];

/// What `base` of a batch file is set to.
const BASES: &[&str] = &[
    "missing.toml",
    ".",
    "..",
    "",
    "/",
    "../",
    "../batches",
    "/dev/null",
    "/dev/zero",
    "../../tests/minimal.toml",
    "gain-sweep.toml",
    "bench-60.toml",
    "../crowd.toml",
    "../gate.toml",
    "../../tests/unreachable.toml",
    "../../scenarios/paper.toml",
    "../paper.toml/x",
    "a\u{0}b",
    "../../tests/bad_scenarios/nan_radius.toml",
    "../../tests/bad_scenarios/bad_syntax.toml",
    "../../Cargo.toml",
    "/nonexistent/dir/paper.toml",
];

fn lines(text: &str) -> Vec<&str> {
    text.split_inclusive('\n').collect()
}

fn is_header(line: &str) -> bool {
    line.trim_start().starts_with('[')
}

fn is_key_value(line: &str) -> bool {
    let t = line.trim_start();
    !t.is_empty() && !t.starts_with('#') && !t.starts_with('[') && t.contains('=')
}

/// Byte ranges of number literals in the values of `key = value` lines.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = vec![];
    let mut offset = 0;
    for line in lines(text) {
        if is_key_value(line) {
            let bytes = line.as_bytes();
            let eq = line.find('=').unwrap();
            let mut in_str = false;
            let mut i = eq + 1;
            while i < bytes.len() {
                let c = bytes[i];
                if c == b'"' {
                    in_str = !in_str;
                } else if c == b'#' && !in_str {
                    break;
                } else if !in_str {
                    let signed = (c == b'-' || c == b'+') && bytes.get(i + 1).is_some_and(u8::is_ascii_digit);
                    let prev_ok = i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
                    if prev_ok && (c.is_ascii_digit() || signed) {
                        let start = i;
                        i += 1;
                        while i < bytes.len()
                            && (bytes[i].is_ascii_alphanumeric() || matches!(bytes[i], b'_' | b'.' | b'+' | b'-'))
                        {
                            i += 1;
                        }
                        spans.push((offset + start, offset + i));
                        continue;
                    }
                }
                i += 1;
            }
        }
        offset += line.len();
    }
    spans
}

fn floor_char_boundary(text: &str, mut at: usize) -> usize {
    at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

/// The number of runs a batch text expands to (product of the swept lists, plus the cases,
/// times the seeds), as far as it can be told from the TOML; 0 when it does not parse.
fn expected_runs(text: &str) -> u128 {
    fn lens(t: &toml::Table, out: &mut Vec<u128>) {
        for v in t.values() {
            match v {
                Value::Table(t) if !t.is_empty() => lens(t, out),
                Value::Array(a) => out.push(a.len() as u128),
                _ => out.push(1),
            }
        }
    }
    let Ok(t) = toml::from_str::<toml::Table>(text) else { return 0 };
    let seeds = match t.get("seeds") {
        Some(Value::Array(a)) => a.len().max(1) as u128,
        _ => 1,
    };
    let mut l = vec![];
    if let Some(Value::Table(s)) = t.get("sweep") {
        lens(s, &mut l);
    }
    let product = l.iter().fold(1u128, |p, &n| p.saturating_mul(n));
    let cases = match t.get("cases") {
        Some(Value::Array(a)) => a.len() as u128,
        _ => 0,
    };
    product.saturating_add(cases).saturating_mul(seeds)
}

/// Applies one mutation to `text`: the new text and what was done, or `None` when the
/// mutation finds nothing to act on.
fn apply(m: &Mutation, text: &str) -> Option<(String, String)> {
    match *m {
        Mutation::Number { pick, edge } => structural(text, |t| {
            let nums: Vec<_> =
                all_values(t).into_iter().filter(|(_, v)| matches!(v, Value::Integer(_) | Value::Float(_))).collect();
            let (path, v) = choose(&nums, pick)?;
            let new = number_edge(v, edge)?;
            let what = format!("number `{}` = {} → {}", show_path(path), show_value(v), show_value(&new));
            *get_mut(t, path)? = new;
            Some(what)
        }),
        Mutation::Retype { pick, to } => structural(text, |t| {
            let all = all_values(t);
            let (path, v) = choose(&all, pick)?;
            let new = retyped(v, to);
            let what = format!("type of `{}` = {} → {}", show_path(path), show_value(v), show_value(&new));
            *get_mut(t, path)? = new;
            Some(what)
        }),
        Mutation::Array { pick, op, n } => structural(text, |t| {
            let arrays: Vec<_> = all_values(t).into_iter().filter(|(_, v)| v.is_array()).collect();
            let (path, _) = choose(&arrays, pick)?;
            let Value::Array(a) = get_mut(t, path)? else { return None };
            let extra = [1usize, 1, 2, 3, 100][n as usize % 5];
            let what = match op % 10 {
                0 => {
                    let e = a.last().cloned().unwrap_or(Value::Float(0.0));
                    a.extend(std::iter::repeat_n(e, extra));
                    format!("grown by {extra} copies of its last element")
                }
                1 => {
                    let e = pool_value(n);
                    let shown = show_value(&e);
                    a.push(e);
                    format!("grown by {shown}")
                }
                2 => {
                    a.pop()?;
                    "last element dropped".to_owned()
                }
                3 => {
                    if a.is_empty() {
                        return None;
                    }
                    a.remove(0);
                    "first element dropped".to_owned()
                }
                4 => {
                    a.clear();
                    "emptied".to_owned()
                }
                5 => {
                    for e in a.iter_mut() {
                        *e = Value::Array(vec![e.clone()]);
                    }
                    "each element nested in an array".to_owned()
                }
                6 => {
                    let inner = std::mem::take(a);
                    a.push(Value::Array(inner));
                    "nested in an array".to_owned()
                }
                7 => {
                    let flat: Vec<Value> = a
                        .iter()
                        .flat_map(|e| match e {
                            Value::Array(x) => x.clone(),
                            other => vec![other.clone()],
                        })
                        .collect();
                    *a = flat;
                    "flattened one level".to_owned()
                }
                8 => {
                    a.reverse();
                    "reversed".to_owned()
                }
                _ => {
                    a.truncate(1);
                    "cut to its first element".to_owned()
                }
            };
            Some(format!("array `{}` {what}", show_path(path)))
        }),
        Mutation::Str { pick, to } => structural(text, |t| {
            let strings: Vec<_> = all_values(t).into_iter().filter(|(_, v)| v.is_str()).collect();
            let (path, v) = choose(&strings, pick)?;
            let new = Value::String(new_string(v.as_str()?, to));
            let what = format!("string `{}` = {} → {}", show_path(path), show_value(v), show_value(&new));
            *get_mut(t, path)? = new;
            Some(what)
        }),
        Mutation::DeleteKey { pick } => structural(text, |t| {
            let keys: Vec<_> =
                all_values(t).into_iter().filter(|(p, _)| matches!(p.last(), Some(Seg::Key(_)))).collect();
            let (path, _) = choose(&keys, pick)?;
            remove_path(t, path)?;
            Some(format!("deleted `{}`", show_path(path)))
        }),
        Mutation::RenameKey { pick, to } => structural(text, |t| {
            let keys: Vec<_> =
                all_values(t).into_iter().filter(|(p, _)| matches!(p.last(), Some(Seg::Key(_)))).collect();
            let (path, _) = choose(&keys, pick)?;
            let Some(Seg::Key(old)) = path.last() else { return None };
            let new = new_key(old, to);
            let v = remove_path(t, path)?;
            let parent = &path[..path.len() - 1];
            let table = if parent.is_empty() { t } else { get_mut(t, parent)?.as_table_mut()? };
            table.insert(new.clone(), v);
            Some(format!("renamed `{}` to {new:?}", show_path(path)))
        }),
        Mutation::DuplicateElement { pick } => structural(text, |t| {
            let elems: Vec<_> =
                all_values(t).into_iter().filter(|(p, _)| matches!(p.last(), Some(Seg::Idx(_)))).collect();
            let (path, v) = choose(&elems, pick)?;
            let Some(&Seg::Idx(i)) = path.last() else { return None };
            let Value::Array(a) = get_mut(t, &path[..path.len() - 1])? else { return None };
            a.insert(i + 1, v.clone());
            Some(format!("element `{}` duplicated", show_path(path)))
        }),
        Mutation::SetKey { key, value } => structural(text, |t| {
            let k = SCENARIO_KEYS[key as usize % SCENARIO_KEYS.len()];
            let v = pool_value(value);
            let what = format!("set `{k}` = {}", show_value(&v));
            set_path(t, k, v)?;
            Some(what)
        }),
        Mutation::SetNumber { key, edge } => structural(text, |t| {
            let (k, default, integer) = NUMBER_KEYS[key as usize % NUMBER_KEYS.len()];
            let cur = get_path(t, k).cloned().filter(|v| v.is_integer() || v.is_float()).unwrap_or(if integer {
                Value::Integer(default as i64)
            } else {
                Value::Float(default)
            });
            let new = number_edge(&cur, edge)?;
            let what = format!("set `{k}` = {} → {}", show_value(&cur), show_value(&new));
            set_path(t, k, new)?;
            Some(what)
        }),
        Mutation::SetChoice { key, variant } => structural(text, |t| {
            let (k, names) = CHOICE_KEYS[key as usize % CHOICE_KEYS.len()];
            let name = names[variant as usize % names.len()];
            set_path(t, k, Value::String(name.to_owned()))?;
            Some(format!("set `{k}` = {name:?}"))
        }),
        Mutation::SetLiteral { key, literal } => {
            const MARK: &str = "@LITERAL@";
            let (k, _, integer) = NUMBER_KEYS[key as usize % NUMBER_KEYS.len()];
            let lit = if integer {
                INTEGER_LITERALS[literal as usize % INTEGER_LITERALS.len()]
            } else {
                LITERALS[literal as usize % LITERALS.len()]
            };
            let (t, _) = structural(text, |t| set_path(t, k, Value::String(MARK.into())).map(|()| String::new()))?;
            Some((t.replacen(&format!("\"{MARK}\""), lit, 1), format!("set `{k}` = {lit} (as written)")))
        }
        Mutation::DuplicateLine { pick } => {
            let ls = lines(text);
            let kv: Vec<usize> = (0..ls.len()).filter(|&i| is_key_value(ls[i])).collect();
            let &i = choose(&kv, pick)?;
            let mut out: String = ls[..=i].concat();
            if !out.ends_with('\n') {
                out.push('\n');
            }
            out.push_str(ls[i]);
            if !ls[i].ends_with('\n') {
                out.push('\n');
            }
            out.push_str(&ls[i + 1..].concat());
            Some((out, format!("text: line {} `{}` repeated", i + 1, ls[i].trim_end())))
        }
        Mutation::DeleteLine { pick } => {
            let ls = lines(text);
            let candidates: Vec<usize> = (0..ls.len()).filter(|&i| !ls[i].trim().is_empty()).collect();
            let &i = choose(&candidates, pick)?;
            let out = [&ls[..i], &ls[i + 1..]].concat().concat();
            Some((out, format!("text: line {} `{}` deleted", i + 1, ls[i].trim_end())))
        }
        Mutation::DuplicateTable { pick, body } => {
            let ls = lines(text);
            let headers: Vec<usize> = (0..ls.len()).filter(|&i| is_header(ls[i])).collect();
            let &h = choose(&headers, pick)?;
            let end = (h + 1..ls.len()).find(|&i| is_header(ls[i])).unwrap_or(ls.len());
            let mut section: String = if body { ls[h..end].concat() } else { ls[h].to_owned() };
            if !section.ends_with('\n') {
                section.push('\n');
            }
            let mut out: String = ls[..end].concat();
            if !out.ends_with('\n') {
                out.push('\n');
            }
            out.push_str(&section);
            out.push_str(&ls[end..].concat());
            let what = if body { "with its keys" } else { "alone" };
            Some((out, format!("text: table header `{}` (line {}) repeated {what}", ls[h].trim_end(), h + 1)))
        }
        Mutation::NumberText { pick, literal } => {
            let spans = number_spans(text);
            let &(a, b) = choose(&spans, pick)?;
            let lit = LITERALS[literal as usize % LITERALS.len()];
            let out = format!("{}{lit}{}", &text[..a], &text[b..]);
            let line = text[..a].matches('\n').count() + 1;
            Some((out, format!("text: number `{}` on line {line} → `{lit}`", &text[a..b])))
        }
        Mutation::Truncate { at } => {
            if text.is_empty() {
                return None;
            }
            let at = floor_char_boundary(text, at as usize % text.len());
            Some((text[..at].to_owned(), format!("text: cut after byte {at}")))
        }
        Mutation::Insert { at, what } => {
            let at = floor_char_boundary(text, at as usize % (text.len() + 1));
            let ins = INSERTS[what as usize % INSERTS.len()];
            let line = text[..at].matches('\n').count() + 1;
            Some((
                format!("{}{ins}{}", &text[..at], &text[at..]),
                format!("text: {ins:?} inserted at byte {at} (line {line})"),
            ))
        }
        Mutation::QuoteValue { pick } => {
            let ls = lines(text);
            let kv: Vec<usize> = (0..ls.len()).filter(|&i| is_key_value(ls[i])).collect();
            let &i = choose(&kv, pick)?;
            let (key, value) = ls[i].split_once('=')?;
            let value = value.trim();
            let quoted = if !value.contains('"') {
                format!("\"{value}\"")
            } else if !value.contains('\'') {
                format!("'{value}'")
            } else {
                return None;
            };
            let new_line = format!("{key}= {quoted}\n");
            let out = [ls[..i].concat(), new_line.clone(), ls[i + 1..].concat()].concat();
            Some((out, format!("text: line {} → `{}`", i + 1, new_line.trim_end())))
        }
        Mutation::Sweep { pick, op, n } => structural(text, |t| sweep_mutation(t, pick, op, n)),
        Mutation::SweepKey { key, value, len } => structural(text, |t| {
            let k = batch_key(key);
            let values: Vec<Value> = (0..len).map(|j| pool_value(value.wrapping_add(j.wrapping_mul(7)))).collect();
            let what = format!("sweep `{k}` = {}", show_value(&Value::Array(values.clone())));
            let sweep = t.entry("sweep").or_insert_with(|| Value::Table(toml::Table::new())).as_table_mut()?;
            sweep.insert(k.to_owned(), Value::Array(values));
            Some(what)
        }),
        Mutation::Seeds { op, n } => structural(text, |t| {
            let big = [5usize, 20, 33, 100, 700][usize::from(n) % 5];
            let (new, what): (Option<Value>, String) = match op % 13 {
                0 => (Some(Value::Array(vec![])), "seeds = []".into()),
                1 => {
                    let mut s = t.get("seeds").and_then(Value::as_array).cloned().unwrap_or_default();
                    let first = s.first().cloned().unwrap_or(Value::Integer(1));
                    s.push(first);
                    (Some(Value::Array(s)), "a seed repeated".into())
                }
                2 => (Some(Value::Array(vec![Value::Integer(-1)])), "seeds = [-1]".into()),
                3 => (Some(Value::Array(vec![Value::Integer(i64::MAX)])), "seeds = [i64::MAX]".into()),
                4 => {
                    (Some(Value::Array((1..=big as i64).map(Value::Integer).collect())), format!("seeds = [1..={big}]"))
                }
                5 => (Some(Value::Array(vec![Value::Float(1.5)])), "seeds = [1.5]".into()),
                6 => (Some(Value::Integer(3)), "seeds = 3".into()),
                7 => (None, "seeds deleted".into()),
                8 => (Some(Value::Array(vec![Value::Integer(0)])), "seeds = [0]".into()),
                9 => (Some(Value::Array(vec![Value::String("1".into())])), "seeds = [\"1\"]".into()),
                10 => (Some(Value::Array(vec![Value::Array(vec![Value::Integer(1)])])), "seeds = [[1]]".into()),
                11 => {
                    let sweep = t.entry("sweep").or_insert_with(|| Value::Table(toml::Table::new())).as_table_mut()?;
                    sweep.insert("sim.seed".into(), Value::Array(vec![Value::Integer(1), Value::Integer(2)]));
                    return Some("sweep `sim.seed` = [1, 2] (with seeds)".into());
                }
                _ => (
                    Some(Value::Array(vec![Value::Integer(i64::MAX), Value::Integer(i64::MAX - 1)])),
                    "seeds = [i64::MAX, i64::MAX - 1]".into(),
                ),
            };
            match new {
                Some(v) => t.insert("seeds".into(), v),
                None => t.remove("seeds"),
            };
            Some(what)
        }),
        Mutation::Base { to } => structural(text, |t| {
            let b = BASES[to as usize % BASES.len()];
            t.insert("base".into(), Value::String(b.into()));
            Some(format!("base = {b:?}"))
        }),
        Mutation::MutatedBase { .. } => None, // see `mutate`
        Mutation::Case { key, value, op } => structural(text, |t| {
            let k = batch_key(key);
            let v = pool_value(value);
            let cases = t.entry("cases").or_insert_with(|| Value::Array(vec![]));
            match op % 6 {
                0 => {
                    *cases = Value::Integer(1);
                    Some("cases = 1".into())
                }
                1 => {
                    cases.as_array_mut()?.push(Value::Table(toml::Table::new()));
                    Some("an empty case added".into())
                }
                2 => {
                    *cases = Value::Array(vec![]);
                    Some("cases = []".into())
                }
                _ => {
                    let what = format!("case added: `{k}` = {}", show_value(&v));
                    cases.as_array_mut()?.push(Value::Table([(k.to_owned(), v)].into_iter().collect()));
                    Some(what)
                }
            }
        }),
    }
}

/// A key a batch file may name: a scenario key or an odd one.
fn batch_key(i: u8) -> &'static str {
    let i = i as usize % (SCENARIO_KEYS.len() + ODD_BATCH_KEYS.len());
    if i < SCENARIO_KEYS.len() { SCENARIO_KEYS[i] } else { ODD_BATCH_KEYS[i - SCENARIO_KEYS.len()] }
}

/// A mutation of one list of `[sweep]`.
fn sweep_mutation(t: &mut toml::Table, pick: u32, op: u8, n: u16) -> Option<String> {
    let sweep = t.get_mut("sweep")?.as_table_mut()?;
    let keys: Vec<String> = sweep.keys().cloned().collect();
    let key = choose(&keys, pick)?.clone();
    let list = sweep.get(&key)?.as_array().cloned().unwrap_or_default();
    let huge = [2usize, 10, 30, 100, 166, 1000][usize::from(n) % 6];
    let (new, what) = match op % 9 {
        0 => {
            let mut l = list.clone();
            l.push(list.first()?.clone());
            (Some(Value::Array(l)), "its first value repeated".to_owned())
        }
        1 => (Some(Value::Array(vec![])), "emptied".to_owned()),
        2 => {
            let values: Vec<Value> = (0..huge)
                .map(|i| match list.first() {
                    Some(Value::Float(x)) => Value::Float(x * (1.0 + i as f64 / 1000.0)),
                    Some(Value::String(s)) => Value::String(format!("{s}-{i}")),
                    _ => Value::Integer(i as i64),
                })
                .collect();
            (Some(Value::Array(values)), format!("{huge} values"))
        }
        3 => (Some(list.first().cloned().unwrap_or(Value::Integer(1))), "a single value, not a list".to_owned()),
        4 => {
            let mut l = list.clone();
            let e = pool_value(n as u8);
            let what = format!("value {} added", show_value(&e));
            l.push(e);
            (Some(Value::Array(l)), what)
        }
        5 | 6 => {
            // `"a.b" = [...]` as `[sweep.a] b = [...]`; op 6 keeps the dotted key as well.
            let (head, rest) = key.split_once('.')?;
            let v = sweep.get(&key)?.clone();
            if op % 9 == 5 {
                sweep.remove(&key);
            }
            let nested = sweep.entry(head.to_owned()).or_insert_with(|| Value::Table(toml::Table::new()));
            nested.as_table_mut()?.insert(rest.to_owned(), v);
            let also = if op % 9 == 6 { " (and kept dotted)" } else { "" };
            return Some(format!("sweep `{key}` written as [sweep.{head}] {rest}{also}"));
        }
        7 => (None, "deleted".to_owned()),
        _ => {
            let mut l = list.clone();
            l.push(Value::Array(vec![]));
            (Some(Value::Array(l)), "value [] added".to_owned())
        }
    };
    match new {
        Some(v) => sweep.insert(key.clone(), v),
        None => sweep.remove(&key),
    };
    Some(format!("sweep `{key}` {what}"))
}

// ---------------------------------------------------------------------------------------------
// Cases and their verdicts

#[derive(Debug)]
struct Case {
    kind: Kind,
    input: usize,
    /// The mutations as drawn.
    drawn: Vec<Mutation>,
    /// The mutations that applied, with what they did.
    applied: Vec<(Mutation, String)>,
    text: String,
    /// A batch case's mutated base scenario: file name and text.
    base: Option<(String, String)>,
    /// A fixed case instead of mutations: what it is.
    probe: Option<&'static str>,
}

/// Where a mutated base scenario is, in a batch text until it is written.
const BASE_DIR: &str = "@MUTATED-BASE@";

/// `original` with the mutations applied (those that find something to act on): the text,
/// what each did, and the mutated base scenario a batch text names (if any).
#[allow(clippy::type_complexity)]
fn mutate(
    original: &str,
    drawn: &[Mutation],
    scenarios: &[Input],
) -> (String, Vec<(Mutation, String)>, Option<(String, String)>) {
    let mut text = original.to_owned();
    let mut applied = vec![];
    let mut base = None;
    for m in drawn {
        if let Mutation::MutatedBase { scenario, mutations } = m {
            let inp = &scenarios[*scenario as usize % scenarios.len()];
            let (base_text, done, _) = mutate(&inp.text, mutations, scenarios);
            let set = structural(&text, |t| {
                t.insert("base".into(), Value::String(format!("{BASE_DIR}/{}", inp.name)));
                Some(String::new())
            });
            if let Some((t, _)) = set {
                text = t;
                let what: Vec<String> = done.into_iter().map(|(_, w)| w).collect();
                applied.push((m.clone(), format!("base = a mutated {} ({})", inp.name, what.join("; "))));
                base = Some((inp.name.clone(), base_text));
            }
        } else if let Some((t, what)) = apply(m, &text) {
            text = t;
            applied.push((m.clone(), what));
        }
    }
    (text, applied, base)
}

/// What a case found.
#[derive(Clone, Debug)]
enum Verdict {
    /// What it was (`exit 0`, `exit 2: <message>`, `batch error: <message>`, ...).
    Pass(String),
    /// Exit 1 (or a run that cannot start): the message, to be listed.
    Exit1(String),
    /// Not expanded: too many runs.
    Skipped,
    /// A failure: its class (for deduplication) and the whole message.
    Fail { class: String, message: String },
}

/// Whether a message names a key (``key ` ``) or a line (`:LINE:COL`).
fn names_key_or_line(message: &str) -> bool {
    if message.contains("key `") {
        return true;
    }
    let b = message.as_bytes();
    let digits = |mut i: usize| -> usize {
        let s = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        i - s
    };
    (0..b.len()).any(|i| {
        b[i] == b':' && {
            let l = digits(i + 1);
            l > 0 && b.get(i + 1 + l) == Some(&b':') && digits(i + 2 + l) > 0
        }
    })
}

/// The first line of a message with the file names and the numbers blanked.
fn normalise(message: &str, paths: &[&str]) -> String {
    let mut line = message.lines().next().unwrap_or("").to_owned();
    for p in paths {
        if !p.is_empty() {
            line = line.replace(p, "FILE");
        }
    }
    let mut out = String::with_capacity(line.len());
    let mut in_digits = false;
    for c in line.chars() {
        if c.is_ascii_digit() {
            if !in_digits {
                out.push('#');
            }
            in_digits = true;
        } else {
            in_digits = false;
            out.push(c);
        }
    }
    out
}

/// Runs `herd check` on the text of a scenario case.
fn check_scenario(file_name: &str, text: &str) -> Verdict {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path().join("cwd");
    std::fs::create_dir(&cwd).unwrap();
    let file = cwd.join(file_name);
    std::fs::write(&file, text).unwrap();
    let stdout_path = dir.path().join("stdout");
    let stderr_path = dir.path().join("stderr");
    let mut child = Command::new(env!("CARGO_BIN_EXE_herd"))
        .arg("check")
        .arg(&file)
        .current_dir(&cwd)
        .env_remove("RUST_BACKTRACE")
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&stdout_path).unwrap())
        .stderr(std::fs::File::create(&stderr_path).unwrap())
        .spawn()
        .expect("run herd");
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if started.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(1));
    };
    let stderr = String::from_utf8_lossy(&std::fs::read(&stderr_path).unwrap()).into_owned();
    let stdout_len = std::fs::metadata(&stdout_path).unwrap().len();
    let file_str = file.display().to_string();
    let dir_str = dir.path().display().to_string();
    let norm = |s: &str| normalise(s, &[&file_str, &dir_str]);
    let shown_stderr = stderr.replace(&file_str, "FILE");
    let fail = |what: &str, class_line: String| {
        let message = if shown_stderr.trim().is_empty() {
            format!("{what}: {class_line} (stderr empty)")
        } else {
            format!("{what}: {class_line}\nstderr: {shown_stderr}")
        };
        Verdict::Fail { class: format!("{what}: {}", normalise(&class_line, &[])), message }
    };
    let Some(status) = status else {
        return fail("timeout", format!("no exit after {} s", TIMEOUT.as_secs()));
    };
    let stray: Vec<String> = common::output_names(&cwd).into_iter().filter(|n| n != file_name).collect();
    if !stray.is_empty() {
        return fail("herd check wrote files", stray.join(", "));
    }
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        let at = stderr.lines().find(|l| l.contains("panicked")).unwrap_or("");
        return fail("panic", norm(at));
    }
    if matches!(status.code(), Some(1 | 2)) && shown_stderr.len() > LONG_MESSAGE {
        let key: String = norm(&stderr).chars().take(160).collect();
        let mut long = LONG.lock().unwrap();
        let e = long.entry(key).or_default();
        *e = (e.0.max(shown_stderr.len()), e.1 + 1);
    }
    match status.code() {
        Some(0) if stdout_len > 0 => {
            // The printed resolved scenario (what every run folder gets as scenario.toml, and what
            // a batch expands from) is TOML and loads again.
            let printed = std::fs::read_to_string(&stdout_path).unwrap();
            if let Err(e) = toml::from_str::<toml::Table>(&printed) {
                let what = "exit 0, but the printed resolved scenario is not a TOML table";
                return fail(what, format!("{}: {}", norm(e.message()), printed_near(&printed, e.span())));
            }
            match guarded(|| herd_sim::parse_scenario(&printed, &file).map(|_| ())) {
                Err(panic) => fail("loading the printed resolved scenario: panic", norm(&panic)),
                Ok(Err(e)) => fail("exit 0, but the printed resolved scenario does not load", norm(&e.to_string())),
                Ok(Ok(())) => Verdict::Pass("exit 0".into()),
            }
        }
        Some(0) => fail("exit 0 without the resolved scenario", norm(&stderr)),
        Some(2) if names_key_or_line(&stderr) => Verdict::Pass(format!("exit 2: {}", norm(&stderr))),
        Some(2) => fail("exit 2 without a key or line", norm(&stderr)),
        Some(1) if !stderr.trim().is_empty() => Verdict::Exit1(shown_stderr.clone()),
        Some(code) => fail(&format!("exit {code}"), norm(&stderr)),
        None => {
            use std::os::unix::process::ExitStatusExt as _;
            fail(&format!("signal {:?}", status.signal()), norm(&stderr))
        }
    }
}

/// The line of `text` at a span, for messages.
fn printed_near(text: &str, span: Option<std::ops::Range<usize>>) -> String {
    let at = span.map_or(0, |s| s.start.min(text.len()));
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    format!("`{}`", &text[start..end])
}

/// Messages (exit 1 or 2) longer than [`LONG_MESSAGE`] bytes: first line normalised →
/// (longest, count). Listed, not judged (tests/bad_scenarios.rs keeps hostile values' messages
/// below 400 bytes).
static LONG: Mutex<BTreeMap<String, (usize, usize)>> = Mutex::new(BTreeMap::new());
const LONG_MESSAGE: usize = 400;

thread_local! {
    /// The last panic of this thread (message and place), recorded by the panic hook.
    static PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Runs `f` catching a panic: `Err(message and place)`.
fn guarded<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    PANIC.with(|p| p.borrow_mut().take());
    std::panic::catch_unwind(AssertUnwindSafe(f))
        .map_err(|_| PANIC.with(|p| p.borrow_mut().take()).unwrap_or_else(|| "a panic".to_owned()))
}

/// An error with its sources, joined by ": " (a source an outer message contains is skipped).
fn chain(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let msg = s.to_string();
        if !out.contains(&msg) {
            out.push_str(": ");
            out.push_str(&msg);
        }
        source = s.source();
    }
    out
}

/// Loads a batch case with the library; if it loads, starts its first run that is not a run
/// of an unmutated bundled batch (`known` holds their ids).
fn check_batch(path: &Path, text: &str, base: Option<&(String, String)>, known: &HashSet<String>) -> Verdict {
    if expected_runs(text) > MAX_RUNS {
        return Verdict::Skipped;
    }
    let dir = tempfile::tempdir().unwrap();
    let dir_str = dir.path().display().to_string();
    let text = &match base {
        Some((name, base_text)) => {
            std::fs::write(dir.path().join(name), base_text).unwrap();
            text.replace(BASE_DIR, &dir_str)
        }
        None => text.to_owned(),
    };
    let root = root().display().to_string();
    let norm = |s: &str| normalise(s, &[&dir_str, &root]);
    let begun = Instant::now();
    let loaded = match guarded(|| herd_sim::batch::parse_batch(text, path)) {
        Err(panic) => {
            return Verdict::Fail { class: format!("batch: {}", panic_class(&norm(&panic))), message: short(&panic) };
        }
        Ok(r) => r,
    };
    let verdict = match loaded {
        Err(e) => {
            let message = chain(&e);
            if names_key_or_line(&message) {
                Verdict::Pass(format!("batch error: {}", norm(&message)))
            } else {
                Verdict::Fail { class: format!("batch: error without a key or line: {}", norm(&message)), message }
            }
        }
        Ok(plan) => match plan.runs.iter().find(|r| !known.contains(&r.id)) {
            None => Verdict::Pass(format!("batch of {} runs", plan.runs.len())),
            Some(run) => match guarded(|| herd_sim::Simulation::new(run.scenario.clone()).map(|_| ())) {
                Err(panic) => Verdict::Fail {
                    class: format!("batch run start: {}", panic_class(&norm(&panic))),
                    message: format!("run {} ({}): {}", run.id, run_values(&plan, run), short(&panic)),
                },
                Ok(Ok(())) => Verdict::Pass(format!("batch of {} runs, a run started", plan.runs.len())),
                Ok(Err(e @ herd_sim::SimError::Invalid(_))) => {
                    let message = chain(&e);
                    if names_key_or_line(&message) {
                        Verdict::Pass(format!("batch run start: {}", norm(&message)))
                    } else {
                        Verdict::Fail { class: format!("batch run start: {}", norm(&message)), message }
                    }
                }
                Ok(Err(e)) => Verdict::Exit1(format!(
                    "a batch run cannot start: {}\n(run {}: {})",
                    chain(&e).replace(&dir_str, "BASEDIR"),
                    run.id,
                    run_values(&plan, run)
                )),
            },
        },
    };
    if begun.elapsed() > TIMEOUT {
        let message = format!("{:.1} s to load a batch of at most {MAX_RUNS} runs", begun.elapsed().as_secs_f64());
        return Verdict::Fail { class: "batch: slow".into(), message };
    }
    verdict
}

/// A panic's class: its place and the start of its message, before any structure dumped
/// in it (` { `, `(`).
fn panic_class(panic: &str) -> String {
    let place_end = panic.find(": ").map_or(0, |i| i + 2);
    let end = panic[place_end..].find(['{', '(']).map_or(panic.len(), |i| place_end + i);
    panic[..end].trim_end().chars().take(160).collect()
}

/// A panic message cut to its start (a payload may hold a whole document).
fn short(panic: &str) -> String {
    const MAX: usize = 200;
    if panic.chars().count() <= MAX {
        return panic.to_owned();
    }
    let head: String = panic.chars().take(MAX).collect();
    format!("{head}… ({} chars)", panic.chars().count())
}

/// `leaders.stiffness = 100.0, seed 2`: what a batch run sets.
fn run_values(plan: &herd_sim::batch::BatchPlan, run: &herd_sim::batch::BatchRun) -> String {
    let mut parts: Vec<String> = plan
        .columns
        .iter()
        .zip(&run.values)
        .map(|(k, v)| format!("{k} = {}", v.as_ref().map_or("-".to_owned(), show_value)))
        .collect();
    parts.push(format!("seed {}", run.seed));
    parts.join(", ")
}

/// The probe for large sweeps: 4 million runs must be rejected (naming a key or a line) or
/// expanded within [`PROBE_LIMIT`]. On a timeout the expansion goes on in the background
/// until the test ends.
fn probe_large_sweep(path: &Path) -> Option<(String, String)> {
    let list = |base: f64| (0..1000).map(|i| format!("{}", base + f64::from(i) / 10.0)).collect::<Vec<_>>().join(", ");
    let text = format!(
        "base = \"../paper.toml\"\nseeds = [1, 2, 3, 4]\n[sweep]\n\"leaders.stiffness\" = [{}]\n\
         \"followers.gain\" = [{}]\n",
        list(100.0),
        list(1.0)
    );
    let (tx, rx) = std::sync::mpsc::channel();
    let owned = path.to_owned();
    let probe_text = text.clone();
    std::thread::spawn(move || {
        let r =
            guarded(|| herd_sim::batch::parse_batch(&probe_text, &owned).map(|p| p.runs.len()).map_err(|e| chain(&e)));
        let _ = tx.send(r);
    });
    let shown = "a batch of paper.toml with seeds = [1, 2, 3, 4] and [sweep] \"leaders.stiffness\" = 1000 values, \
                 \"followers.gain\" = 1000 values (4 000 000 runs)";
    match rx.recv_timeout(PROBE_LIMIT) {
        Ok(Ok(Err(e))) if names_key_or_line(&e) => None,
        Ok(Ok(Ok(_))) => None,
        Ok(Ok(Err(e))) => Some((format!("batch: large sweep rejected without a key or line: {e}"), shown.to_owned())),
        Ok(Err(panic)) => Some((format!("batch: large sweep: panic: {panic}"), shown.to_owned())),
        Err(_) => Some((
            format!(
                "batch: no cap on the expanded run count: 4 000 000 runs still being expanded after {} s",
                PROBE_LIMIT.as_secs()
            ),
            shown.to_owned(),
        )),
    }
}

/// One failure class: its first case, reduced, and how often it came.
struct Class {
    count: usize,
    inputs: BTreeMap<String, usize>,
    case: usize,
    message: String,
    /// The reduced reproducer.
    reproducer: Option<Reproducer>,
}

/// A failing case, reduced to one mutation where one alone fails the same way.
#[derive(Clone, Debug, Default)]
struct Reproducer {
    /// What the mutations did.
    what: Vec<String>,
    /// The mutated file.
    text: String,
    /// A batch case's mutated base scenario (file name, text).
    base: Option<(String, String)>,
}

fn env_number(name: &str) -> Option<u64> {
    let v = std::env::var(name).ok()?;
    Some(v.trim().parse().unwrap_or_else(|_| panic!("{name}={v:?} is not a number")))
}

#[test]
fn random_mutations_of_every_bundled_file_are_clean_errors_or_valid() {
    let started = Instant::now();
    let per_kind = env_number("HERD_MUTATIONS").map_or(DEFAULT_CASES, |n| n as usize);
    let seed = env_number("HERD_MUTATIONS_SEED").unwrap_or(DEFAULT_SEED);

    let mut scenario_paths = toml_files(&root().join("scenarios"));
    scenario_paths.push(root().join("tests/minimal.toml"));
    let scenarios: Vec<Input> = scenario_paths.into_iter().map(input).collect();
    let batches: Vec<Input> = toml_files(&root().join("scenarios/batches")).into_iter().map(input).collect();
    assert!(scenarios.len() >= 7 && !batches.is_empty(), "the bundled files are found");
    let inputs = |kind: Kind| if kind == Kind::Scenario { &scenarios } else { &batches };

    // Draw every case first (deterministic: a fixed seed, in order), then run them.
    let mut seed_bytes = [0u8; 32];
    seed_bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let mut runner = TestRunner::new_with_rng(
        Config { cases: per_kind as u32, failure_persistence: None, ..Config::default() },
        TestRng::from_seed(RngAlgorithm::ChaCha, &seed_bytes),
    );
    let mut cases: Vec<Case> = vec![];
    let mut seen_texts: HashSet<(Kind, usize, String)> = HashSet::new();
    let mut repeated = [0usize; 2];
    for (kind, strategy) in [(Kind::Scenario, scenario_mutation()), (Kind::Batch, batch_mutation())] {
        let n_inputs = inputs(kind).len();
        let strategy = (0..n_inputs, prop::collection::vec(strategy, 1..=3));
        for _ in 0..per_kind {
            let (input, drawn) = strategy.new_tree(&mut runner).unwrap().current();
            let (text, applied, base) = mutate(&inputs(kind)[input].text, &drawn, &scenarios);
            if !seen_texts.insert((kind, input, text.clone() + base.as_ref().map_or("", |b| &b.1))) {
                repeated[kind as usize] += 1;
                continue;
            }
            cases.push(Case { kind, input, drawn, applied, text, base, probe: None });
        }
    }
    // Fixed cases: the largest values validation accepts start within the time limit too. (Not
    // followers.count = 10 000 000, accepted as well: about 10 GB.) First, to overlap the rest.
    let minimal = scenarios.iter().position(|s| s.name == "minimal.toml").unwrap();
    let probe = Case {
        kind: Kind::Scenario,
        input: minimal,
        drawn: vec![],
        applied: vec![],
        text: format!("{}\n[leaders]\ncount = 100000\n", scenarios[minimal].text.trim_end()),
        base: None,
        probe: Some("leaders.count = 100000 (validation accepts up to 1 000 000)"),
    };
    cases.insert(0, probe);
    // Fixed mutations: a base scenario with an integer TOML tables cannot hold (sim.seed is a
    // u64; the resolved table a batch expands from holds i64), found by the random cases only
    // now and then.
    let at = |list: &[&str], x: &str| list.iter().position(|y| *y == x).unwrap() as u8;
    let seed_key = NUMBER_KEYS.iter().position(|k| k.0 == "sim.seed").unwrap() as u8;
    let drawn = vec![Mutation::MutatedBase {
        scenario: minimal as u8,
        mutations: vec![Mutation::SetLiteral { key: seed_key, literal: at(INTEGER_LITERALS, "9223372036854775808") }],
    }];
    let (text, applied, base) = mutate(&batches[0].text, &drawn, &scenarios);
    cases.insert(1, Case { kind: Kind::Batch, input: 0, drawn, applied, text, base, probe: None });

    // Run them: WORKERS at a time, scenario cases as `herd check`, batch cases in-process.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|info| {
        let place =
            info.location().map(|l| format!(" at {}:{}:{}", l.file(), l.line(), l.column())).unwrap_or_default();
        let payload = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        PANIC.with(|p| *p.borrow_mut() = Some(format!("panicked{place}: {payload}")));
    }));
    // The runs of the bundled batches as they are (valid, and not started again by each case
    // that leaves them alone): a case starts its first run that is not one of them.
    let known: HashSet<String> = batches
        .iter()
        .flat_map(|b| herd_sim::batch::parse_batch(&b.text, &b.path).unwrap().runs)
        .map(|r| r.id)
        .collect();
    let run_case = |kind: Kind, input: usize, text: &str, base: Option<&(String, String)>| -> Verdict {
        let inp = &inputs(kind)[input];
        match kind {
            Kind::Scenario => check_scenario(&inp.name, text),
            Kind::Batch => check_batch(&inp.path, text, base, &known),
        }
    };
    let next = AtomicUsize::new(0);
    let verdicts: Vec<Mutex<Option<Verdict>>> = cases.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..WORKERS {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(c) = cases.get(i) else { break };
                    *verdicts[i].lock().unwrap() = Some(run_case(c.kind, c.input, &c.text, c.base.as_ref()));
                }
            });
        }
    });
    let verdicts: Vec<Verdict> = verdicts.into_iter().map(|v| v.into_inner().unwrap().unwrap()).collect();
    let run_time = started.elapsed();

    // Collect: failure classes (reduced to one mutation where one alone fails the same way) and
    // the exit-1 messages.
    let mut classes: BTreeMap<String, Class> = BTreeMap::new();
    let mut exit1: BTreeMap<String, (usize, usize, String)> = BTreeMap::new();
    let mut counts = BTreeMap::<String, usize>::new();
    for (i, (c, v)) in cases.iter().zip(&verdicts).enumerate() {
        let inp = &inputs(c.kind)[c.input];
        match v {
            Verdict::Pass(what) => {
                let kind = what.split([':', ' ']).take(2).collect::<Vec<_>>().join(" ");
                *counts.entry(kind).or_default() += 1;
            }
            Verdict::Skipped => *counts.entry("skipped (too many runs)".into()).or_default() += 1,
            Verdict::Exit1(message) => {
                *counts.entry("exit 1".into()).or_default() += 1;
                let paths = [root().display().to_string()];
                let key = normalise(message.trim_start_matches("error: "), &[&paths[0]]);
                exit1.entry(key).or_insert((0, i, message.clone())).0 += 1;
            }
            Verdict::Fail { class, message } => {
                *counts.entry("fail".into()).or_default() += 1;
                let e = classes.entry(class.clone()).or_insert_with(|| Class {
                    count: 0,
                    inputs: BTreeMap::new(),
                    case: i,
                    message: message.clone(),
                    reproducer: None,
                });
                e.count += 1;
                *e.inputs.entry(inp.name.clone()).or_default() += 1;
            }
        }
    }
    for (class, info) in &mut classes {
        let c = &cases[info.case];
        let inp = &inputs(c.kind)[c.input];
        let mut best = Reproducer {
            what: c.applied.iter().map(|(_, w)| w.clone()).chain(c.probe.map(str::to_owned)).collect(),
            text: c.text.clone(),
            base: c.base.clone(),
        };
        if c.applied.len() > 1 {
            for (m, _) in &c.applied {
                let (text, applied, base) = mutate(&inp.text, std::slice::from_ref(m), &scenarios);
                if applied.is_empty() {
                    continue;
                }
                if let Verdict::Fail { class: k, .. } = run_case(c.kind, c.input, &text, base.as_ref())
                    && &k == class
                {
                    best = Reproducer { what: applied.into_iter().map(|(_, w)| w).collect(), text, base };
                    break;
                }
            }
        }
        info.reproducer = Some(best);
    }
    let batch_input = &batches[0].path;
    if let Some((class, shown)) = probe_large_sweep(batch_input) {
        classes.insert(
            class.clone(),
            Class {
                count: 1,
                inputs: [(batches[0].name.clone(), 1)].into_iter().collect(),
                case: usize::MAX,
                message: class,
                reproducer: Some(Reproducer { what: vec![shown], text: String::new(), base: None }),
            },
        );
    }
    std::panic::set_hook(default_hook);

    // Report.
    let n_scen = cases.iter().filter(|c| c.kind == Kind::Scenario).count();
    let mut report = format!(
        "mutations: seed {seed}, {per_kind} scenario cases ({n_scen} distinct texts run, {} repeats skipped), \
         {per_kind} batch cases ({} distinct, {} repeats skipped); {:?}; run in {:.1} s, total {:.1} s\n",
        repeated[0],
        cases.len() - n_scen,
        repeated[1],
        counts,
        run_time.as_secs_f64(),
        started.elapsed().as_secs_f64()
    );
    let _ = writeln!(report, "\nexit-1 messages (not judged; a property of the run?): {} kinds", exit1.len());
    for (key, (count, i, message)) in &exit1 {
        let c = &cases[*i];
        let what: Vec<&str> = c.applied.iter().map(|(_, w)| w.as_str()).chain(c.probe).collect();
        let _ = writeln!(
            report,
            "  [{count}×] {key}\n      e.g. {} with {}\n      {}",
            inputs(c.kind)[c.input].name,
            what.join("; "),
            message.trim_end().replace('\n', "\n      ")
        );
    }
    let long = LONG.lock().unwrap();
    let _ = writeln!(report, "\nmessages longer than {LONG_MESSAGE} bytes (not judged): {} kinds", long.len());
    for (key, (len, count)) in long.iter() {
        let _ = writeln!(report, "  [{count}×, up to {len} bytes] {key}");
    }
    let _ = writeln!(report, "\nfailure classes: {}", classes.len());
    let out_dir = std::env::var_os("HERD_MUTATIONS_OUT").map(PathBuf::from);
    if let Some(d) = &out_dir {
        std::fs::create_dir_all(d).unwrap();
    }
    for (n, (class, info)) in classes.iter().enumerate() {
        let r = info.reproducer.clone().unwrap_or_default();
        let inputs_list: Vec<String> = info.inputs.iter().map(|(k, v)| format!("{k} ×{v}")).collect();
        let _ = writeln!(report, "\n--- {}. {class}\n    {} cases ({})", n + 1, info.count, inputs_list.join(", "));
        let name = cases.get(info.case).map_or("probe.toml", |c| inputs(c.kind)[c.input].name.as_str());
        if let Some(c) = cases.get(info.case) {
            let _ = writeln!(report, "    input: {}", inputs(c.kind)[c.input].path.display());
            if !c.drawn.is_empty() {
                let _ = writeln!(report, "    drawn: {:?}", c.drawn);
            }
        }
        let _ = writeln!(report, "    reproducer: {}", r.what.join("; "));
        let _ = writeln!(report, "    message: {}", info.message.trim_end().replace('\n', "\n      "));
        let files = [(name, &r.text)].into_iter().chain(r.base.as_ref().map(|(n, t)| (n.as_str(), t)));
        for (file, text) in files.filter(|(_, t)| !t.is_empty()) {
            let shown: String = text.chars().take(3000).collect();
            let more = if shown.len() < text.len() { "\n      …" } else { "" };
            let _ =
                writeln!(report, "    {file}, mutated:\n      {}{more}", shown.trim_end().replace('\n', "\n      "));
            if let Some(d) = &out_dir {
                std::fs::write(d.join(format!("class-{:02}-{file}", n + 1)), text).unwrap();
            }
        }
    }
    if let Some(d) = &out_dir {
        std::fs::write(d.join("report.txt"), &report).unwrap();
        let mut log = String::new();
        for (c, v) in cases.iter().zip(&verdicts) {
            let what: Vec<&str> = c.applied.iter().map(|(_, w)| w.as_str()).collect();
            let v = match v {
                Verdict::Pass(w) => w.clone(),
                Verdict::Exit1(m) => format!("exit 1: {}", m.lines().next().unwrap_or("")),
                Verdict::Skipped => "skipped".into(),
                Verdict::Fail { class, .. } => format!("FAIL {class}"),
            };
            let what = c.probe.map_or_else(|| what.join("; "), str::to_owned);
            let _ = writeln!(log, "{} | {what} | {v}", inputs(c.kind)[c.input].name);
        }
        std::fs::write(d.join("cases.txt"), log).unwrap();
    }
    eprintln!("{report}");
    assert!(classes.is_empty(), "{} failure classes:\n{report}", classes.len());
}
