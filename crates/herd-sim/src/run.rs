//! Running a scenario to the end in one call: [`run_scenario`], the [`RunReport`] it gives,
//! and the [`RunObserver`] that watches progress (the CLI draws its progress bar with it).

use crate::outcome::Outcome;
use crate::simulation::Simulation;
use crate::summary::RunSummary;
use crate::{LoadedScenario, SimError};
use std::path::{Path, PathBuf};

/// Which layers a run includes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunMode {
    /// Layers 1 and 2 (`herd leaders`): no followers.
    LeadersOnly,
    /// All three layers (`herd run`).
    Full,
}

/// Receives progress from a running simulation.
pub trait RunObserver {
    /// Called every few hundred steps with the simulated time reached.
    fn progress(&mut self, _t_s: f64, _t_max_s: f64, _steps: u64) {}
}

impl RunObserver for () {}

/// What a finished run produced.
#[derive(Debug)]
pub struct RunReport {
    /// `summary.json` as written.
    pub summary: RunSummary,
    /// How the run ended.
    pub outcome: Outcome,
    /// The files written, in the order they were written.
    pub files: Vec<PathBuf>,
}

/// Runs `scenario` to the end and writes every standard output into `out_dir`.
///
/// A diverged run is not an error: it ends with `status = "diverged"` and writes its outputs
/// up to the last recorded time. Errors are reserved for invalid input (`SimError::Invalid`),
/// planning failures and output that cannot be written; then no output file is left behind
/// half-written (each is written under a temporary name and renamed when complete).
pub fn run_scenario(
    scenario: &LoadedScenario,
    out_dir: &Path,
    mode: RunMode,
    observer: &mut dyn RunObserver,
) -> Result<RunReport, SimError> {
    let mut sim = Simulation::builder(scenario.clone()).mode(mode).output_dir(out_dir).build()?;
    sim.run_until_observed(f64::INFINITY, observer)?;
    observer.progress(sim.time_s(), sim.t_max_s(), sim.steps());
    sim.finish()
}
