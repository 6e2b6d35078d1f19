//! # herd-planner: layer 1, the reference-path planner
//!
//! This crate owns everything between a world and the reference Γ(t) that the leaders track:
//!
//! - the `[planner]` scenario table, [`PlannerConfig`] ([`config`]);
//! - the [`OccupancyGrid`], rasterised from the world's exact obstacle geometry with the
//!   clearance as inflation ([`grid`]);
//! - three [`PathPlanner`]s, chosen by `planner.kind` through a registry
//!   ([`planner_from_config`]): `potential-field` (the paper's, [`potential`]), `dijkstra`
//!   and `a-star` ([`search`]);
//! - the post-processing every planner shares: line-of-sight shortcut, C² spline fit, exact
//!   clearance check and relaxation ([`smooth`]);
//! - [`plan_reference`], which runs all of it and attaches the trapezoidal time law
//!   (MATH.md §2.3), giving a [`ReferenceTrajectory`].
//!
//! ## Boundaries
//! `herd-planner` depends on `herd-core` only. It must never depend on `herd-leaders`,
//! `herd-followers`, `herd-render` or `herd-sim`: it knows nothing of leaders, followers or
//! time stepping, and its output is plain data (a polyline, waypoints, a trajectory).
//!
//! ## Adding a planner
//! Write one `impl PathPlanner` with a `from_config(&PlannerConfig)` constructor and add ONE
//! line to [`PLANNERS`] in `src/registry.rs`.
#![warn(missing_docs)]

pub mod config;
pub mod grid;
pub mod potential;
pub mod registry;
pub mod search;
pub mod smooth;

pub use config::{PlannerConfig, PotentialFieldConfig};
pub use grid::{Cell, MAX_GRID_CELLS, OccupancyGrid, inflation_radius};
pub use potential::{PotentialFieldPlanner, PotentialFieldRun};
pub use registry::{PLANNERS, PlannerConstructor, planner_from_config, planner_kinds};
pub use search::{AStarPlanner, DijkstraPlanner, GridPath, Heuristic, astar, dijkstra, shortest_path};
pub use smooth::{CurveCheck, SmoothedPath, check_spacing_m, curve_clearance, smooth};

use herd_core::{InvalidKey, PlanError, PlanningProblem, ReferenceTrajectory, Vec2, World};

/// An invalid `[planner]` table: [`PlanError::Config`] with the key path relative to
/// `[planner]` (the scenario loader adds the section name, file and line).
pub(crate) fn config_error(e: InvalidKey) -> PlanError {
    PlanError::Config(e)
}

/// What [`plan_reference`] returns.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedReference {
    /// The planner's polyline: start, grid cell centres, goal.
    pub grid_path: Vec<Vec2>,
    /// The spline knots after shortcutting and relaxation (start and goal included).
    pub waypoints: Vec<Vec2>,
    /// Γ(t): the C² arc-length path through the waypoints with the trapezoidal time law.
    pub trajectory: ReferenceTrajectory,
    /// Smallest distance from the smoothed curve to an obstacle, metres (+∞ without obstacles).
    pub min_clearance_m: f64,
}

/// Plans the reference: the planner named by `cfg.kind`, then [`smooth`], then the time law
/// with `speed_mps` and `ramp_time_s`. The path starts exactly at `start` and ends exactly at
/// `goal`, and keeps `cfg.clearance_m` from every obstacle.
pub fn plan_reference(
    cfg: &PlannerConfig,
    world: &World,
    start: Vec2,
    goal: Vec2,
) -> Result<PlannedReference, PlanError> {
    let planner = planner_from_config(cfg)?;
    let problem = PlanningProblem { world, start, goal, clearance_m: cfg.clearance_m };
    let grid_path = planner.plan(&problem)?;
    let smoothed = smooth(cfg, world, &grid_path)?;
    Ok(PlannedReference {
        grid_path,
        waypoints: smoothed.waypoints,
        trajectory: ReferenceTrajectory::new(smoothed.path, cfg.speed_mps, cfg.ramp_time_s),
        min_clearance_m: smoothed.min_clearance_m,
    })
}

#[cfg(test)]
mod tests;
