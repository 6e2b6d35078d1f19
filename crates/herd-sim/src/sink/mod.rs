//! Output sinks: everything a run writes goes through one trait, [`Sink`].
//!
//! A [`crate::Simulation`] calls each of its sinks in the order they were added:
//! [`Sink::begin`] once when the run is built, [`Sink::record`] at every recorded time
//! (t = 0, `output.every_s`, 2·`every_s`, …) with a [`Frame`] of the state at that time, and
//! [`Sink::finish`] once with the [`RunEnd`] (the summary and the final state). The standard
//! outputs are sinks too ([`standard_sinks`]): `leaders.csv`, `followers.csv` and
//! `metrics.csv` ([`csv`]), `path.csv` and `scenario.toml` ([`RunFiles`]), and the figures and
//! replay ([`FigureSink`]). `summary.json` is written by the simulation itself after every
//! sink has finished, so its presence marks a complete run folder.
//!
//! A caller adds its own sink with [`crate::SimulationBuilder::sink`]; see
//! `examples/custom_sink.rs`.

pub mod csv;
pub(crate) mod figures;
mod run_files;
pub mod table;

pub use figures::FigureSink;
pub use run_files::RunFiles;

use crate::metrics::MetricsRow;
use crate::online::PlanVersion;
use crate::outcome::Outcome;
use crate::run::RunMode;
use crate::scenario::LoadedScenario;
use crate::summary::RunSummary;
use herd_core::{Mesh, ReferenceSample, ReferenceTrajectory, Vec2, World};
use herd_followers::{Coverage, FollowerLocation};
use std::path::{Path, PathBuf};

/// The names of the files a run folder holds (tests and docs use these constants).
pub mod names {
    /// Leader states, one row per leader per recorded time.
    pub const LEADERS_CSV: &str = "leaders.csv";
    /// Follower states, one row per follower per recorded time (`output.followers`).
    pub const FOLLOWERS_CSV: &str = "followers.csv";
    /// Metrics, one row per recorded time.
    pub const METRICS_CSV: &str = "metrics.csv";
    /// Γ at every recorded time (`t,sigma,x,y,vx,vy`).
    pub const REFERENCE_CSV: &str = "reference.csv";
    /// The smoothed reference path actually followed (every version up to where the next took
    /// over).
    pub const PATH_CSV: &str = "path.csv";
    /// Every planned version of the reference path (`version,s,x,y`).
    pub const PATHS_CSV: &str = "paths.csv";
    /// One row per replan (`t,version,head_x,head_y,reason`).
    pub const REPLANS_CSV: &str = "replans.csv";
    /// Moving obstacles at every recorded time (`t,id,x,y,rotation_deg`), when any moves.
    pub const OBSTACLES_CSV: &str = "obstacles.csv";
    /// The resolved scenario, every default filled in.
    pub const SCENARIO_TOML: &str = "scenario.toml";
    /// The outcome and aggregate metrics; written last.
    pub const SUMMARY_JSON: &str = "summary.json";
    /// The figures and the replay: `path.svg` (`herd plan`), `snapshots.svg/png`,
    /// `errors.svg/png`, `virtual.svg`, `replay.html` (named where they are drawn).
    pub use herd_render::{ERRORS_PNG, ERRORS_SVG, PATH_SVG, REPLAY_HTML, SNAPSHOTS_PNG, SNAPSHOTS_SVG, VIRTUAL_SVG};
    /// A batch run that failed: its error (written by `herd batch` instead of a summary).
    pub const FAILURE_JSON: &str = "failure.json";

    /// Every file this program writes into a run folder except `summary.json`: what a new run
    /// removes from its folder before it starts (after `summary.json`).
    pub const RUN_FILES: &[&str] = &[
        LEADERS_CSV,
        FOLLOWERS_CSV,
        METRICS_CSV,
        REFERENCE_CSV,
        PATH_CSV,
        PATHS_CSV,
        REPLANS_CSV,
        OBSTACLES_CSV,
        "leaders.parquet",
        "followers.parquet",
        "metrics.parquet",
        "reference.parquet",
        "path.parquet",
        "paths.parquet",
        "replans.parquet",
        "obstacles.parquet",
        PATH_SVG,
        SCENARIO_TOML,
        SNAPSHOTS_SVG,
        SNAPSHOTS_PNG,
        ERRORS_SVG,
        ERRORS_PNG,
        VIRTUAL_SVG,
        REPLAY_HTML,
        FAILURE_JSON,
    ];
}

/// What a sink may fail with (any error; the simulation names the sink in its message).
pub type SinkError = Box<dyn std::error::Error + Send + Sync>;

/// What a sink learns when the run is built, before the first frame.
#[derive(Clone, Copy, Debug)]
pub struct RunStart<'a> {
    /// The scenario, resolved and validated.
    pub scenario: &'a LoadedScenario,
    /// Γ(t), the reference the leaders track.
    pub trajectory: &'a ReferenceTrajectory,
    /// Which layers run.
    pub mode: RunMode,
    /// Number of leaders M.
    pub leader_count: usize,
    /// Number of followers N (0 when the run has none).
    pub follower_count: usize,
    /// The ladder's meshes, head first.
    pub meshes: &'a [Mesh],
    /// Rest spacing l0 of the ladder, metres (the virtual rectangle's ℓ = W).
    pub spacing_m: f64,
    /// Integration steps the run takes at most.
    pub max_steps: u64,
    /// Steps between two recorded frames.
    pub record_every_steps: u64,
}

/// The followers' state at a recorded time.
#[derive(Clone, Copy, Debug)]
pub struct FollowerFrame<'a> {
    /// Positions, world frame, metres.
    pub positions: &'a [Vec2],
    /// Held velocity commands, world frame, m/s.
    pub velocities: &'a [Vec2],
    /// Mesh (0 outside) and virtual coordinates of each follower from the state at `t`.
    pub locations: &'a [FollowerLocation],
}

/// The state at one recorded time.
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    /// Record number j (0 at t = 0).
    pub index: u64,
    /// t = j · `output.every_s`, seconds.
    pub t_s: f64,
    /// `t_s` as the CSV files write it.
    pub t_text: &'a str,
    /// Leader positions, world frame; index k − 1 is leader k.
    pub leader_positions: &'a [Vec2],
    /// Leader velocities, world frame.
    pub leader_velocities: &'a [Vec2],
    /// The followers (None in a leaders-only run).
    pub followers: Option<FollowerFrame<'a>>,
    /// Γ(t), Γ̇(t) at this time.
    pub reference: &'a ReferenceSample,
    /// The metrics at this time (the row of `metrics.csv`).
    pub metrics: &'a MetricsRow,
    /// The world at this time (moving obstacles where they are).
    pub world: &'a World,
}

/// What a sink learns when the run has ended.
#[derive(Clone, Copy, Debug)]
pub struct RunEnd<'a> {
    /// `summary.json` as it will be written.
    pub summary: &'a RunSummary,
    /// How the run ended.
    pub outcome: &'a Outcome,
    /// The followers evaluated at the final state (cells and virtual positions), when the
    /// run has followers and that evaluation succeeded.
    pub final_followers: Option<&'a Coverage>,
    /// Every version of the reference, the initial plan first (one unless the run replanned
    /// online, `planner.knowledge = "sensed"`).
    pub plans: &'a [PlanVersion],
    /// With `planner.knowledge = "sensed"`, when each listed obstacle was first sensed
    /// (seconds; `None`: never); `None` with full knowledge.
    pub discovered_s: Option<&'a [Option<f64>]>,
}

/// Receives every recorded frame of a run and its end.
pub trait Sink: Send {
    /// A short name for messages (`leaders.csv`, `my-sink`).
    fn name(&self) -> &str;

    /// Called once, before the frame at t = 0.
    fn begin(&mut self, _start: &RunStart<'_>) -> Result<(), SinkError> {
        Ok(())
    }

    /// Called at every recorded time, in time order.
    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError>;

    /// Called once when the run has ended; returns the files it wrote (in order).
    fn finish(&mut self, _end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        Ok(Vec::new())
    }
}

/// The indices of the obstacles that move (`velocity_mps` or `track`), in scenario order.
pub(crate) fn moving_obstacles(scenario: &LoadedScenario) -> Vec<usize> {
    let obstacles = scenario.config.world.obstacles.iter().enumerate();
    obstacles.filter(|(_, o)| o.velocity_mps.is_some() || o.track.is_some()).map(|(i, _)| i).collect()
}

/// The standard outputs of a run folder, in the order they are committed: `leaders.csv`,
/// `followers.csv` (full runs with `output.followers`), `metrics.csv`, `path.csv`,
/// `scenario.toml`, then the figures and replay (`output.figures`, `output.replay`).
pub fn standard_sinks(scenario: &LoadedScenario, mode: RunMode, out_dir: &Path) -> Vec<Box<dyn Sink>> {
    let output = &scenario.config.output;
    let format = output.format;
    let mut sinks: Vec<Box<dyn Sink>> = vec![Box::new(csv::LeadersCsv::in_format(out_dir, format))];
    if mode == RunMode::Full && output.followers {
        sinks.push(Box::new(csv::FollowersCsv::in_format(out_dir, format)));
    }
    sinks.push(Box::new(csv::MetricsCsv::in_format(out_dir, format)));
    sinks.push(Box::new(csv::ReferenceCsv::in_format(out_dir, format)));
    let moving = moving_obstacles(scenario);
    if !moving.is_empty() {
        sinks.push(Box::new(csv::ObstaclesCsv::in_format(out_dir, moving, format)));
    }
    sinks.push(Box::new(RunFiles::in_format(out_dir, format)));
    if output.figures || output.replay {
        sinks.push(Box::new(FigureSink::new(out_dir, output.figures, output.replay)));
    }
    sinks
}
