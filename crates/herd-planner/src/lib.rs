//! # herd-planner: layer 1, the reference-path planner
//!
//! This crate owns everything between a world and the reference Γ(t) that the leaders track:
//!
//! - the `[planner]` scenario table, [`PlannerConfig`] ([`config`]);
//! - the [`OccupancyGrid`], rasterised from the world's exact obstacle geometry with the
//!   clearance as inflation ([`grid`]);
//! - five [`PathPlanner`]s, chosen by `planner.kind` through a [`PlannerRegistry`]:
//!   - on the grid: `potential-field` (the paper's, [`potential`]), and `dijkstra` and
//!     `a-star`, one [`GridSearchPlanner`] with two [`Heuristic`]s ([`search`]);
//!   - sampling the exact geometry, no grid, seeded by [`PlannerConfig::seed`] (set from
//!     `sim.seed`): `rrt-star` ([`RrtStarPlanner`], [`rrt`]) and `prm`, a probabilistic
//!     roadmap ([`PrmPlanner`], [`prm`]), sharing their collision test, nearest-neighbour
//!     index and path refinement ([`sampling`]);
//! - the post-processing every planner shares: line-of-sight shortcut, C² spline fit, exact
//!   clearance check and relaxation ([`smooth`](mod@smooth));
//! - [`plan_reference`], which runs all of it and attaches the trapezoidal time law
//!   (MATH.md §2.3), giving a [`ReferenceTrajectory`]; [`plan_reference_in`] does the same
//!   with a caller's registry, [`plan_reference_with`] with a caller's planner object.
//!
//! ```
//! use herd_core::{Vec2, WorldConfig};
//! use herd_planner::{PlannerConfig, plan_reference};
//!
//! let world: WorldConfig = toml::from_str(
//!     r#"
//!     bounds = [[0.0, -3.0], [12.0, 3.0]]
//!     [[obstacles]]
//!     shape = "circle"
//!     center = [6.0, 0.2]
//!     radius = 1.0
//!     "#,
//! )?;
//! let world = world.build()?;
//! let cfg = PlannerConfig { kind: "a-star".into(), resolution_m: 0.1, ..PlannerConfig::default() };
//! let planned = plan_reference(&cfg, &world, Vec2::new(1.0, 0.0), Vec2::new(11.0, 0.0))?;
//! let length_m = planned.trajectory.path().length();
//! println!("{length_m:.2} m, {} m from the nearest obstacle", planned.min_clearance_m);
//! assert!(length_m > 10.0 && planned.min_clearance_m >= cfg.clearance_m);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Boundaries
//! `herd-planner` depends on `herd-core` only. It must never depend on `herd-leaders`,
//! `herd-followers`, `herd-render` or `herd-sim`: it knows nothing of leaders, followers or
//! time stepping, and its output is plain data (a polyline, waypoints, a trajectory).
//!
//! ## Adding a planner
//! Write one `impl PathPlanner` with a `from_config(&PlannerConfig)` constructor. A planner of
//! this crate gets one [`PlannerRegistry::register`] line in [`PlannerRegistry::builtin`]
//! (`src/registry.rs`); a planner of another crate is registered by its user on their own
//! registry (see [`registry`] for an example) and planned with [`plan_reference_in`]. Either
//! way it goes through the same smoothing and time law.
#![warn(missing_docs)]

pub mod config;
pub mod grid;
pub mod potential;
pub mod prm;
pub mod registry;
pub mod rrt;
pub mod sampling;
pub mod search;
pub mod smooth;
// Test fixtures: a module of the unit tests here, and included by the bench with
// `#[path = "../src/test_util.rs"]` (it names this crate `herd_planner` to compile in both).
#[cfg(test)]
extern crate self as herd_planner;
#[cfg(test)]
mod test_util;

pub use config::{Knowledge, MAX_NEIGHBOURS, MAX_SAMPLES, PlannerConfig, PotentialFieldConfig};
pub use grid::{Cell, MAX_GRID_CELLS, OccupancyGrid, inflation_radius};
pub use potential::{PotentialFieldPlanner, PotentialFieldRun};
pub use prm::PrmPlanner;
pub use registry::{PlannerConstructor, PlannerRegistry, planner_from_config};
pub use rrt::RrtStarPlanner;
pub use sampling::SampleBudgetExhausted;
pub use search::{GridPath, GridSearchPlanner, Heuristic, astar, dijkstra, shortest_path};
pub use smooth::{CurveCheck, SmoothedPath, check_spacing_m, curve_clearance, smooth};

use herd_core::{InvalidKey, PathPlanner, PlanError, PlanningProblem, ReferenceTrajectory, Vec2, World};

/// An invalid `[planner]` table: [`PlanError::Config`] with the key path relative to
/// `[planner]` (the scenario loader adds the section name, file and line).
pub(crate) fn config_error(e: InvalidKey) -> PlanError {
    PlanError::Config(e)
}

/// What [`plan_reference`] returns.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedReference {
    /// The planner's polyline: start, grid cell centres (or, for a sampling planner, points
    /// along its refined path), goal.
    pub grid_path: Vec<Vec2>,
    /// The spline knots after shortcutting and relaxation (start and goal included).
    pub waypoints: Vec<Vec2>,
    /// Γ(t): the C² arc-length path through the waypoints with the trapezoidal time law.
    pub trajectory: ReferenceTrajectory,
    /// Smallest distance from the smoothed curve to an obstacle, metres (+∞ without obstacles).
    pub min_clearance_m: f64,
}

/// Plans the reference with the built-in planner named by `cfg.kind` (see
/// [`plan_reference_with`] for what follows the planner).
pub fn plan_reference(
    cfg: &PlannerConfig,
    world: &World,
    start: Vec2,
    goal: Vec2,
) -> Result<PlannedReference, PlanError> {
    plan_reference_in(&PlannerRegistry::builtin(), cfg, world, start, goal)
}

/// Plans the reference with the planner that `registry` registers under `cfg.kind`.
pub fn plan_reference_in(
    registry: &PlannerRegistry,
    cfg: &PlannerConfig,
    world: &World,
    start: Vec2,
    goal: Vec2,
) -> Result<PlannedReference, PlanError> {
    let planner = registry.build(cfg)?;
    plan_reference_with(planner.as_ref(), cfg, world, start, goal)
}

/// Plans the reference with `planner` (whatever `cfg.kind` says), then [`smooth()`], then the
/// time law with `speed_mps` and `ramp_time_s`. The path starts exactly at `start` and ends
/// exactly at `goal`, and keeps `cfg.clearance_m` from every obstacle.
pub fn plan_reference_with(
    planner: &dyn PathPlanner,
    cfg: &PlannerConfig,
    world: &World,
    start: Vec2,
    goal: Vec2,
) -> Result<PlannedReference, PlanError> {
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
