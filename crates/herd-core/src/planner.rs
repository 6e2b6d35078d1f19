//! The layer-1 seam: a path planner turns a world, a start and a goal into a collision-free
//! polyline. Smoothing and the time law are applied afterwards, the same for every planner.

use crate::error::{Count, Short};
use crate::geom::{Aabb2, Vec2};
use crate::reference::SplineError;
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

/// Which end of the path an error is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathEnd {
    /// The start.
    Start,
    /// The goal.
    Goal,
}

impl fmt::Display for PathEnd {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PathEnd::Start => "start",
            PathEnd::Goal => "goal",
        })
    }
}

/// Why a start or goal is not a free point (the `reason` of [`PlanError::StartBlocked`] and
/// [`PlanError::GoalBlocked`]).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Blocked {
    /// A coordinate is NaN or infinite.
    #[error("not a finite point")]
    NonFinite,
    /// Outside the world's bounds.
    #[error("outside the bounds [{}, {}] × [{}, {}]", Short(.bounds.min.x), Short(.bounds.max.x), Short(.bounds.min.y), Short(.bounds.max.y))]
    OutsideBounds {
        /// The world's bounds.
        bounds: Aabb2,
    },
    /// Inside (or on) an obstacle.
    #[error("inside obstacle {obstacle}")]
    InsideObstacle {
        /// Index of the obstacle in [`World::obstacles`].
        obstacle: usize,
    },
    /// Closer to an obstacle than the clearance.
    #[error("{distance_m:.3} m from obstacle {obstacle}, closer than clearance_m = {}", Short(*clearance_m))]
    TooClose {
        /// Index of the nearest obstacle in [`World::obstacles`].
        obstacle: usize,
        /// Distance to it, metres.
        distance_m: f64,
        /// The clearance asked for, metres.
        clearance_m: f64,
    },
    /// The goal coincides with the start.
    #[error("coincides with the start ({gap_m:.1e} m apart); a reference path needs a positive length")]
    CoincidesWithStart {
        /// Distance between start and goal, metres.
        gap_m: f64,
    },
}

/// Why no collision-free path exists (the `cause` of [`PlanError::Unreachable`]).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Unreachable {
    /// No free grid cell near an end can be reached from it in a straight line.
    #[error(
        "no free grid cell near the {end} ({}, {}) is visible from it (the grid keeps {} m from obstacles at \
         resolution_m = {}); the free space around it is too narrow for the clearance",
        Short(*x), Short(*y), Short(*inflation_m), Short(*resolution_m)
    )]
    NoCellNearEnd {
        /// Which end.
        end: PathEnd,
        /// x of that end, metres.
        x: f64,
        /// y of that end, metres.
        y: f64,
        /// Distance the grid's free cells keep from obstacles, metres.
        inflation_m: f64,
        /// Grid cell size, metres.
        resolution_m: f64,
    },
    /// A path exists without clearance, but every route passes a gap that is too narrow.
    #[error(
        "world too narrow for the clearance: a path exists without clearance, but every route passes a \
         gap narrower than 2·(clearance_m + margin_m) = {} m (plus up to one cell of {} m)",
        Short(*needed_m), Short(*resolution_m)
    )]
    TooNarrow {
        /// 2·(clearance_m + margin_m), metres.
        needed_m: f64,
        /// Grid cell size, metres.
        resolution_m: f64,
    },
    /// No path even without clearance.
    #[error("obstacles wall the goal off from the start (no path even without clearance)")]
    WalledOff,
    /// The planner found no path and says nothing more (e.g. a planner outside this project).
    #[error("the planner found no path")]
    NoPath,
}

/// Why an occupancy grid cannot be built (the payload of [`PlanError::Grid`]).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GridError {
    /// The cell size is not finite and positive.
    #[error("resolution_m must be finite and > 0, got {}", Short(*resolution_m))]
    BadResolution {
        /// The cell size asked for, metres.
        resolution_m: f64,
    },
    /// The clearance or margin is negative or not finite.
    #[error("clearance_m and margin_m must be finite and >= 0, got {} and {}", Short(*clearance_m), Short(*margin_m))]
    BadInflation {
        /// The clearance, metres.
        clearance_m: f64,
        /// The extra margin, metres.
        margin_m: f64,
    },
    /// The grid would have more cells than the planner allocates.
    #[error(
        "a {}×{} grid ({} cells) for a {} m × {} m world at resolution_m = {} exceeds the limit of {max_cells} \
         cells; use a coarser resolution",
        Count(*nx), Count(*ny), Count(*cells), Short(*extent_x_m), Short(*extent_y_m), Short(*resolution_m)
    )]
    TooLarge {
        /// Columns (a float: the count may not fit an integer).
        nx: f64,
        /// Rows.
        ny: f64,
        /// nx·ny.
        cells: f64,
        /// World width, metres.
        extent_x_m: f64,
        /// World height, metres.
        extent_y_m: f64,
        /// Cell size, metres.
        resolution_m: f64,
        /// The limit, cells.
        max_cells: usize,
    },
    /// An explicit mask does not have nx·ny entries, or is too large.
    #[error("a {nx}×{ny} grid needs {needed} mask entries (at most {max_cells}), got {entries}")]
    MaskSize {
        /// Columns.
        nx: usize,
        /// Rows.
        ny: usize,
        /// nx·ny (saturating).
        needed: usize,
        /// Entries given.
        entries: usize,
        /// The limit, cells.
        max_cells: usize,
    },
}

/// What stopped the smoothing's relaxation (see [`SmoothingError::ClearanceNotReached`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SmoothingStop {
    /// `planner.max_smoothing_iterations` relaxations were made.
    MaxIterations,
    /// No knot was left to put back near the offending place.
    NothingToRefine,
}

impl fmt::Display for SmoothingStop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SmoothingStop::MaxIterations => "max_smoothing_iterations reached",
            SmoothingStop::NothingToRefine => "nothing left to refine",
        })
    }
}

/// Why the smoothing failed (the payload of [`PlanError::Smoothing`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SmoothingError {
    /// A point of the planner's polyline is NaN or infinite.
    #[error("grid path point {index} is not finite")]
    NonFinitePoint {
        /// Index of the point in the polyline.
        index: usize,
    },
    /// The planner's polyline has fewer than 2 distinct points.
    #[error("a reference path needs at least 2 distinct points, the planner gave {distinct}")]
    TooFewPoints {
        /// Distinct points given.
        distinct: usize,
    },
    /// The spline fit failed.
    #[error("{0}")]
    Spline(SplineError),
    /// The smoothed curve still comes closer than the clearance when relaxation stopped.
    #[error(
        "{stop}: after {refinements} refinements the curve near ({x:.3}, {y:.3}) comes {distance_m:.4} m from an \
         obstacle or leaves the bounds (clearance_m = {clearance_m})"
    )]
    ClearanceNotReached {
        /// Why relaxation stopped.
        stop: SmoothingStop,
        /// Relaxations made.
        refinements: usize,
        /// x of the worst place, metres.
        x: f64,
        /// y of the worst place, metres.
        y: f64,
        /// Smallest distance of the curve to an obstacle, metres.
        distance_m: f64,
        /// The clearance asked for, metres.
        clearance_m: f64,
    },
}

/// Why no path could be produced. Every variant names the offending place or value.
#[derive(Clone, Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The start is outside the bounds, inside an obstacle or closer than the clearance.
    #[error("start ({}, {}) is not free: {reason}", Short(*x), Short(*y))]
    StartBlocked {
        /// x, metres
        x: f64,
        /// y, metres
        y: f64,
        /// why
        reason: Blocked,
    },
    /// The goal is outside the bounds, inside an obstacle or closer than the clearance.
    #[error("goal ({}, {}) is not free: {reason}", Short(*x), Short(*y))]
    GoalBlocked {
        /// x, metres
        x: f64,
        /// y, metres
        y: f64,
        /// why
        reason: Blocked,
    },
    /// No collision-free path exists at this clearance and resolution.
    #[error("goal unreachable: no path keeps {} m clearance from every obstacle ({cause})", Short(*clearance_m))]
    Unreachable {
        /// clearance asked for
        clearance_m: f64,
        /// what the planner found
        cause: Unreachable,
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
    Grid(GridError),
    /// Smoothing could not produce a curve with the required clearance.
    #[error("smoothing failed: {0}")]
    Smoothing(SmoothingError),
    /// A planner from outside this project failed; its own error is kept as the source.
    #[error("planner `{kind}` failed: {source}")]
    Planner {
        /// The planner's `kind()`.
        kind: String,
        /// Its error.
        source: std::sync::Arc<dyn std::error::Error + Send + Sync>,
    },
}

impl PlanError {
    /// `end` is not a free point: [`PlanError::StartBlocked`] or [`PlanError::GoalBlocked`].
    pub fn blocked(end: PathEnd, at: Vec2, reason: Blocked) -> Self {
        match end {
            PathEnd::Start => PlanError::StartBlocked { x: at.x, y: at.y, reason },
            PathEnd::Goal => PlanError::GoalBlocked { x: at.x, y: at.y, reason },
        }
    }
}

/// A layer-1 planner. Object safe: the integration layer picks one by `planner.kind` at run
/// time and holds it as `Box<dyn PathPlanner>`.
pub trait PathPlanner: Send + Sync + fmt::Debug {
    /// The `planner.kind` name this planner answers to (a planner registered at run time may
    /// carry a name chosen at run time, hence a borrowed `&str`).
    fn kind(&self) -> &str;

    /// A polyline from `problem.start` to `problem.goal` (both included) whose every segment
    /// keeps at least `problem.clearance_m` from every obstacle and stays inside the bounds.
    fn plan(&self, problem: &PlanningProblem<'_>) -> Result<Vec<Vec2>, PlanError>;
}
