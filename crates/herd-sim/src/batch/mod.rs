//! Batch runs: one TOML file expands to an ordered list of scenario runs (a parameter sweep
//! times a list of seeds, plus explicit cases), run in parallel, resumable and shardable.
//! `docs/cluster.md` describes the file format and the on-disk layout.
//!
//! One file per job:
//!
//! - [`expand`]: [`load_batch`] reads the batch file, applies each run's overrides to the
//!   base scenario's resolved TOML table, and parses and validates **every** run before
//!   anything runs; an error names the batch file, the key, its line and column, and the
//!   problem. Each run's id is the first 12 hex digits of the SHA-256 of its resolved
//!   scenario TOML with the name blanked; the run's name is then set to the id, so
//!   `herd run OUT/runs/<id>/scenario.toml` reproduces it.
//! - [`shard`]: `--shard K/N`, deterministic slices of the runs.
//! - [`execute`]: [`run_batch`] runs the runs (or one shard of them) on a dedicated rayon
//!   pool, each into `OUT/runs/<id>/`. A run is done when its `summary.json` (written last by
//!   the run) or its `failure.json` (a run that failed, e.g. no path) is present and parses
//!   with the same id; anything else in a run folder is cleared and the run redone.
//! - [`assemble`]: [`merge_batch`] (and the end of an unsharded [`run_batch`]) assembles
//!   `batch.csv`, `batch.json` and `sweep.svg` from the run folders. Every file is written
//!   atomically.
//!
//! This module holds what they share: the plan ([`BatchPlan`], [`BatchRun`]), the report and
//! the error.

pub mod assemble;
pub mod execute;
pub mod expand;
pub mod shard;

pub use assemble::{merge_batch, value_label};
pub use execute::{BatchObserver, BatchOptions, FailureKind, RunFailure, RunOutcome, read_outcome, run_batch, run_dir};
pub use expand::{
    MAX_BATCH_RUNS, load_batch, load_batch_shard, load_batch_with, parse_batch, parse_batch_shard, parse_batch_with,
};
pub use shard::{Shard, ShardParseError};

use crate::keypath::KeyPath;
use crate::output::OutputError;
use crate::scenario::{LoadedScenario, ScenarioError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Value;

/// Why a batch could not be loaded, run or assembled.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// The batch file (or a run it describes) is invalid; the source names the batch file,
    /// the key, its line and column, and the problem. Nothing has run.
    #[error("invalid batch")]
    Input(#[source] ScenarioError),
    /// The plan holds one shard's runs ([`load_batch_shard`]) and was asked to run another
    /// slice or to assemble the whole batch.
    #[error("the batch was loaded for shard {loaded}, not for {asked}; load it for that (or for all runs)")]
    WrongShard {
        /// The shard loaded.
        loaded: Shard,
        /// What was asked: a shard `K/N` or `the whole batch`.
        asked: String,
    },
    /// A batch output file could not be written.
    #[error("writing batch output: {0}")]
    Output(#[from] OutputError),
    /// `sweep.svg` could not be drawn.
    #[error("rendering sweep.svg: {0}")]
    Render(#[source] herd_render::RenderError),
    /// The worker pool could not be started.
    #[error("starting {jobs} worker threads: {source}")]
    Pool {
        /// Requested threads (0 = all cores).
        jobs: usize,
        /// The cause.
        source: rayon::ThreadPoolBuildError,
    },
}

/// One swept key and its values, in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepKey {
    /// Scenario key (`leaders.stiffness`, `world.obstacles[0].radius`).
    pub key: KeyPath,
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
    pub columns: Vec<KeyPath>,
    /// The runs, in batch order: every run, or those of [`BatchPlan::shard`].
    pub runs: Vec<BatchRun>,
    /// Runs in the whole batch.
    pub total: usize,
    /// The shard whose runs [`BatchPlan::runs`] holds (`None`: every run).
    pub shard: Option<Shard>,
}

impl BatchPlan {
    /// The default output folder, `out/<name>/`.
    pub fn default_out_dir(&self) -> PathBuf {
        Path::new("out").join(&self.name)
    }
}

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
