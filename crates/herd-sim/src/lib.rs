//! # herd-sim: the integration layer of swarm-herding
//!
//! The one crate that knows all three control layers. It owns:
//!
//! - scenario files ([`scenario`]): the schema of every section, parsed once, resolved once,
//!   validated once, with errors that name the file, the key and the line;
//! - the commands a user runs: plan a reference path ([`plan`]), run layers 1–2 alone, run the
//!   whole scheme (the run loop, stop conditions, metrics, recorder);
//! - output files, written atomically ([`output`]).
//!
//! ## Boundaries
//! The layers meet only through `herd-core`'s seams: `PathPlanner` → `ReferenceTrajectory`,
//! the leader network → `LeaderDomain` → the follower controller. Data flows one way each
//! step; no layer reaches into another. Rendering is delegated to `herd-render`, which reads
//! recorded data only. Nothing below this crate depends on it.
#![warn(missing_docs)]

pub mod batch;
mod docindex;
pub mod keypath;
pub mod output;
pub mod plan;
pub mod run;
pub mod scenario;
pub mod summary;

pub use batch::{BatchError, BatchOptions, BatchPlan, BatchReport, Shard, load_batch, merge_batch, run_batch};
pub use output::OutputError;
pub use run::{RunMode, RunObserver, RunReport, run_scenario};
pub use scenario::{
    LoadedScenario, Location, OutputConfig, Scenario, ScenarioError, SimConfig, load_scenario, parse_scenario,
};
pub use summary::{RunStatus, RunSummary, SummaryMetrics};

/// Why a command failed after its scenario loaded.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// Layer 1 found no usable path.
    #[error("planning failed: {0}")]
    Plan(#[from] herd_core::PlanError),
    /// An output file could not be written.
    #[error("writing output: {0}")]
    Output(#[from] OutputError),
    /// A figure could not be drawn.
    #[error("rendering: {0}")]
    Render(String),
    /// The leader layer failed outside of a divergence (which ends a run, not an error).
    #[error("leaders: {0}")]
    Leaders(#[from] herd_leaders::LeaderError),
    /// The follower layer failed outside of a divergence.
    #[error("followers: {0}")]
    Followers(#[from] herd_followers::FollowerError),
    /// A layer rejected the scenario's values (key path absolute).
    #[error("key `{}`: {}", .0.key, .0.message)]
    Invalid(herd_core::InvalidKey),
}
