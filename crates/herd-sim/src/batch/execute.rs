//! Running a batch: the selected runs on a dedicated rayon pool, each into `OUT/runs/<id>/`.
//!
//! A run is done when its `summary.json` (written last by the run) or a final
//! `failure.json` is present and parses with the run's id; anything else in a run folder is
//! cleared and the run redone, so a batch resumes after an interruption (even SIGKILL). A
//! failing run is recorded in `failure.json` and never stops the batch. Progress goes to a
//! [`BatchObserver`].

use super::shard::Shard;
use super::{BatchError, BatchPlan, BatchReport, BatchRun};
use crate::output::{FolderLock, ensure_dir, write_atomic};
use crate::registry::Registries;
use crate::summary::RunSummary;
use crate::{SimError, Simulation};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fs;
use std::path::{Path, PathBuf};

/// What kind of error ended a run (`kind` in `failure.json`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FailureKind {
    /// Layer 1 found no usable path.
    Plan,
    /// A layer rejected the scenario's values.
    Invalid,
    /// The leader layer failed.
    Leaders,
    /// The follower layer failed.
    Followers,
    /// A figure could not be drawn.
    Render,
    /// An output file could not be written (e.g. a full disk): retried by the next
    /// invocation, unlike every other kind.
    Output,
    /// The simulation was driven out of order (stepped after its end, finished early) or
    /// panicked: a bug, never a property of the scenario.
    Internal,
}

impl FailureKind {
    /// The kind of a run's error.
    pub fn of(e: &SimError) -> Self {
        match e {
            SimError::Plan(_) => Self::Plan,
            SimError::Output(_) | SimError::Sink { .. } => Self::Output,
            SimError::Render(_) => Self::Render,
            SimError::Leaders(_) => Self::Leaders,
            SimError::Followers(_) => Self::Followers,
            SimError::Invalid(_) | SimError::Budget(_) => Self::Invalid,
            SimError::Ended { .. } | SimError::NotEnded { .. } | SimError::RunFolder(_) => Self::Internal,
        }
    }

    /// Whether a failure of this kind is the run's result (not retried).
    pub fn is_final(self) -> bool {
        self != Self::Output
    }
}

/// `failure.json`: a run that ended in an error instead of a summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunFailure {
    /// Run id.
    pub id: String,
    /// What failed.
    pub kind: FailureKind,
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
#[derive(Clone, Debug, Default)]
pub struct BatchOptions {
    /// Worker threads; 0 = all cores.
    pub jobs: usize,
    /// Run only this slice, and do not assemble the batch files (see [`crate::merge_batch`]).
    pub shard: Option<Shard>,
    /// The planners and laws the runs' names resolve to (those the batch was loaded with,
    /// [`crate::batch::load_batch_with`]).
    pub registries: Registries,
}

/// Receives progress from [`run_batch`] (called from worker threads).
pub trait BatchObserver: Sync {
    /// Before any run: `to_run` runs will run, `already_done` were complete on disk.
    fn start(&self, _to_run: usize, _already_done: usize) {}
    /// A run finished (or failed).
    fn finished(&self, _run: &BatchRun, _outcome: &RunOutcome) {}
}

impl BatchObserver for () {}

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
    if let Some(f) = failure.filter(|f| f.id == id && f.kind.is_final()) {
        return RunOutcome::Failed(f);
    }
    RunOutcome::Missing
}

/// Records a failed run in `dir/failure.json`.
fn record_failure(run: &BatchRun, dir: &Path, kind: FailureKind, error: String) -> RunOutcome {
    let f = RunFailure { id: run.id.clone(), kind, error };
    let mut text = serde_json::to_string_pretty(&f).expect("a failure serialises");
    text.push('\n');
    // If even the marker cannot be written, the run stays missing and is retried.
    let _ = ensure_dir(dir).and_then(|()| write_atomic(&dir.join("failure.json"), text.as_bytes()));
    RunOutcome::Failed(f)
}

/// [`execute`], with a panic (a bug) recorded as the run's `internal` failure instead of
/// ending the batch.
fn execute_guarded(run: &BatchRun, dir: &Path, registries: &Registries) -> RunOutcome {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| execute(run, dir, registries))).unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".to_owned());
        record_failure(run, dir, FailureKind::Internal, format!("the run panicked (a bug, please report it): {what}"))
    })
}

/// Runs one run into a cleared folder; a failure is recorded in `failure.json`.
fn execute(run: &BatchRun, dir: &Path, registries: &Registries) -> RunOutcome {
    let failed = |kind: FailureKind, error: String| record_failure(run, dir, kind, error);
    if dir.exists()
        && let Err(e) = fs::remove_dir_all(dir)
    {
        return failed(FailureKind::Output, format!("{}: cannot clear the incomplete run folder: {e}", dir.display()));
    }
    let simulation = Simulation::builder(run.scenario.clone()).registries(registries.clone()).output_dir(dir);
    let report = simulation.build().and_then(|mut sim| {
        sim.run_to_end()?;
        sim.finish()
    });
    match report {
        Ok(report) => RunOutcome::Done(report.summary),
        Err(e) => failed(FailureKind::of(&e), e.to_string()),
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
    if let Some(loaded) = plan.shard
        && options.shard != Some(loaded)
    {
        let asked = options.shard.map_or_else(|| "the whole batch".to_owned(), |s| format!("shard {s}"));
        return Err(BatchError::WrongShard { loaded, asked });
    }
    ensure_dir(&out_dir.join("runs"))?;
    // One writer per batch folder; the shards of one batch may run at once, each shard once.
    let _lock = match options.shard {
        None => FolderLock::acquire(out_dir)?,
        Some(s) => FolderLock::acquire_named(out_dir, &format!(".herd.shard-{}-of-{}.lock", s.index, s.count))?,
    };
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
        .map_err(|source| BatchError::Pool { jobs: options.jobs, source })?;
    pool.install(|| {
        todo.par_iter().with_max_len(1).for_each(|run| {
            let outcome = execute_guarded(run, &run_dir(out_dir, &run.id), &options.registries);
            observer.finished(run, &outcome);
        });
    });
    let mut report = match options.shard {
        None => super::assemble::assemble(plan, out_dir)?,
        Some(_) => {
            let mut r = BatchReport { total: selected.len(), ..Default::default() };
            for run in &selected {
                *r.counts.entry(read_outcome(&run_dir(out_dir, &run.id), &run.id).status().into()).or_default() += 1;
            }
            r
        }
    };
    report.ran = todo.len();
    report.skipped = skipped;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failure_kinds_are_written_as_before() {
        let f = RunFailure { id: "abc".into(), kind: FailureKind::Plan, error: "no path".into() };
        assert_eq!(serde_json::to_string(&f).unwrap(), r#"{"id":"abc","kind":"plan","error":"no path"}"#);
        assert!(!FailureKind::Output.is_final() && FailureKind::Followers.is_final());
    }
}
