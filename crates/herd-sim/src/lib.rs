//! # herd-sim: the integration layer of swarm-herding
//!
//! The one crate that knows all three control layers. It owns:
//!
//! - scenario files ([`scenario`]): the schema of every section, parsed once, resolved once,
//!   validated once, with errors that name the file, the key and the line;
//! - the [`Simulation`]: the whole scheme as a value that is built from a scenario (with a
//!   caller's planner, world model and sinks if given), stepped, observed and finished;
//!   `herd run`, `herd leaders`, `herd bench` and `herd batch` all drive it;
//! - typed run outcomes ([`Outcome`], [`Divergence`]) and `summary.json` ([`summary`]);
//! - output sinks ([`sink`]): the CSV files, the figures and replay, and the caller's own;
//! - the seam for a world that changes between steps ([`world`]);
//! - batches of runs ([`batch`]) and output files written atomically ([`output`]).
//!
//! ```
//! use herd_sim::{Simulation, parse_scenario};
//! let text = r#"
//!     [world]
//!     bounds = [[-2.0, -3.0], [14.0, 3.0]]
//!     [start]
//!     position = [0.0, 0.0]
//!     [goal]
//!     position = [10.0, 0.0]
//!     [followers]
//!     count = 6
//! "#;
//! let scenario = parse_scenario(text, "doc.toml".as_ref()).unwrap();
//! let mut sim = Simulation::new(scenario).unwrap();
//! sim.run_until(1.0).unwrap();
//! assert_eq!(sim.steps(), 1000);
//! assert_eq!(sim.follower_positions().len(), 6);
//! assert!(sim.latest_metrics().coverage_error.is_some());
//! ```
//!
//! ## Boundaries
//! The layers meet only through `herd-core`'s seams: `PathPlanner` → `ReferenceTrajectory`,
//! the leader network → `LeaderDomain` → the follower controller. Data flows one way each
//! step; no layer reaches into another. Rendering is delegated to `herd-render`, which reads
//! recorded data only. Nothing below this crate depends on it.
#![warn(missing_docs)]

pub mod batch;
mod docindex;
pub mod format;
pub mod keypath;
pub mod memory;
pub mod metrics;
pub mod online;
pub mod outcome;
pub mod output;
pub mod plan;
pub mod registry;
pub mod render;
pub mod run;
pub mod scenario;
pub mod simulation;
pub mod sink;
pub mod summary;
pub mod world;

pub use batch::{
    BatchError, BatchOptions, BatchPlan, BatchReport, Shard, load_batch, load_batch_shard, load_batch_with,
    merge_batch, run_batch,
};
pub use metrics::MetricsRow;
pub use outcome::{Divergence, Outcome};
pub use output::OutputError;
pub use registry::Registries;
pub use run::{RunMode, RunObserver, RunReport, run_scenario};
pub use scenario::{
    LoadedScenario, Location, OutputConfig, Scenario, ScenarioError, SimConfig, load_scenario, load_scenario_with,
    parse_scenario, parse_scenario_with,
};
pub use simulation::{Simulation, SimulationBuilder};
pub use sink::{Sink, SinkError};
pub use summary::{RunStatus, RunSummary, SummaryMetrics};
pub use world::{MovingWorld, StaticWorld, WorldModel};

/// Why a command failed after its scenario loaded.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// Layer 1 found no usable path.
    #[error("planning failed: {0}")]
    Plan(#[from] herd_core::PlanError),
    /// An output file could not be written.
    #[error("writing output: {0}")]
    Output(#[from] OutputError),
    /// A sink failed.
    #[error("writing output ({sink}): {source}")]
    Sink {
        /// The sink's name.
        sink: String,
        /// What it failed with.
        source: SinkError,
    },
    /// A figure could not be drawn.
    #[error("rendering: {0}")]
    Render(#[from] herd_render::RenderError),
    /// `herd render`: the run folder is not complete or its files do not fit together.
    #[error("run folder {0}")]
    RunFolder(String),
    /// The leader layer failed outside of a divergence (which ends a run, not an error).
    #[error("leaders: {0}")]
    Leaders(#[from] herd_leaders::LeaderError),
    /// The follower layer failed outside of a divergence.
    #[error("followers: {0}")]
    Followers(#[from] herd_followers::FollowerError),
    /// A layer rejected the scenario's values (key path absolute).
    #[error("key `{}`: {}", .0.key, .0.message)]
    Invalid(herd_core::InvalidKey),
    /// `HERD_MEMORY_BUDGET` is set to something that is not a size.
    #[error(transparent)]
    Budget(#[from] memory::BudgetError),
    /// [`Simulation::step`] after the run ended.
    #[error("the run has already ended ({}) at t = {t_s} s", status.as_str())]
    Ended {
        /// How it ended.
        status: RunStatus,
        /// When.
        t_s: f64,
    },
    /// [`Simulation::finish`] before the run ended.
    #[error("the run has not ended yet (t = {t_s} s); step it to the end first")]
    NotEnded {
        /// Simulated time reached.
        t_s: f64,
    },
}
