//! The layer-1 seam: a path planner turns a world, a start and a goal into a collision-free
//! polyline. Smoothing and the time law are applied afterwards, the same for every planner.

use crate::geom::Vec2;
use crate::world::World;
use std::fmt;

/// What a planner is asked to solve.
#[derive(Clone, Copy, Debug)]
pub struct PlanningProblem<'a> {
    /// The environment.
    pub world: &'a World,
    /// Start position, world frame.
    pub start: Vec2,
    /// Goal position, world frame.
    pub goal: Vec2,
    /// Minimum distance the path must keep from every obstacle, metres.
    pub clearance_m: f64,
}

/// Why no path could be produced. Every variant names the offending place or value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The start is outside the bounds, inside an obstacle or closer than the clearance.
    #[error("start ({x}, {y}) is not free: {reason}")]
    StartBlocked {
        /// x, metres
        x: f64,
        /// y, metres
        y: f64,
        /// why
        reason: String,
    },
    /// The goal is outside the bounds, inside an obstacle or closer than the clearance.
    #[error("goal ({x}, {y}) is not free: {reason}")]
    GoalBlocked {
        /// x, metres
        x: f64,
        /// y, metres
        y: f64,
        /// why
        reason: String,
    },
    /// No collision-free path exists at this clearance and resolution.
    #[error("goal unreachable: no path keeps {clearance_m} m clearance from every obstacle ({detail})")]
    Unreachable {
        /// clearance asked for
        clearance_m: f64,
        /// what the planner found
        detail: String,
    },
    /// The potential field stalled at a local minimum.
    #[error("potential field stuck in a local minimum at ({x:.3}, {y:.3}) after {steps} steps without progress")]
    LocalMinimum {
        /// where, x
        x: f64,
        /// where, y
        y: f64,
        /// steps taken without progress
        steps: usize,
    },
    /// The planner's configuration is invalid (key path relative to `[planner]`).
    #[error("invalid [planner] table: {0}")]
    Config(crate::error::InvalidKey),
    /// The grid would be too large or the resolution is unusable.
    #[error("grid: {0}")]
    Grid(String),
    /// Smoothing could not produce a curve with the required clearance.
    #[error("smoothing failed: {0}")]
    Smoothing(String),
}

/// A layer-1 planner. Object safe: the integration layer picks one by `planner.kind` at run
/// time and holds it as `Box<dyn PathPlanner>`.
pub trait PathPlanner: Send + Sync + fmt::Debug {
    /// The `planner.kind` string this planner is registered under.
    fn kind(&self) -> &'static str;

    /// A polyline from `problem.start` to `problem.goal` (both included) whose every segment
    /// keeps at least `problem.clearance_m` from every obstacle and stays inside the bounds.
    fn plan(&self, problem: &PlanningProblem<'_>) -> Result<Vec<Vec2>, PlanError>;
}
