//! Layer 1 as the integration crate uses it: plan the reference with the scenario's planner
//! (or a caller's), write `path.csv`, and `herd plan` (`path.csv` and `path.svg` alone).

use crate::format::shortest;
use crate::online::KnownWorld;
use crate::output::{FolderLock, ensure_dir, write_atomic, write_atomic_with};
use crate::sink::names;
use crate::{LoadedScenario, SimError};
use herd_core::{GridError, InvalidKey, PathPlanner, PlanError, ReferencePath};
use herd_planner::{Knowledge, PlannerRegistry};
use herd_planner::{PlannedReference, plan_reference_in, plan_reference_with};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Spacing of the points in `path.csv`, metres (at most 0.05 m).
pub const PATH_CSV_SPACING_M: f64 = 0.05;

/// Plans the scenario's reference path: with `planner` when given, else with the planner
/// `planners` has under `planner.kind`; then the shared shortcut, smoothing and time law.
/// With `planner.knowledge = "sensed"` it plans on what the leaders sense at the start
/// ([`initial_knowledge`]).
pub fn plan(
    scenario: &LoadedScenario,
    planner: Option<&dyn PathPlanner>,
    planners: &PlannerRegistry,
) -> Result<PlannedReference, SimError> {
    match initial_knowledge(scenario, &scenario.world) {
        Some(known) => plan_in(scenario, known.world(), scenario.start.position, planner, planners),
        None => plan_in(scenario, &scenario.world, scenario.start.position, planner, planners),
    }
}

/// With `planner.knowledge = "sensed"`: the obstacles of `world` that the leaders, at rest at
/// the start, sense (within `leaders.sensing_range_m`); `None` with full knowledge.
pub fn initial_knowledge(scenario: &LoadedScenario, world: &herd_core::World) -> Option<KnownWorld> {
    let cfg = &scenario.config;
    if cfg.planner.knowledge != Knowledge::Sensed {
        return None;
    }
    let start = scenario.start;
    let leaders =
        herd_core::ladder_rest_positions(cfg.leaders.count, start.position, start.heading_rad, cfg.leaders.spacing_m);
    Some(KnownWorld::sensed_from(world, cfg.leaders.sensing_range_m, &leaders))
}

/// [`plan`] in `world` (the scenario's, or the part of it known so far) from `start` to the
/// scenario's goal. The sampling planners are seeded from `sim.seed`.
pub fn plan_in(
    scenario: &LoadedScenario,
    world: &herd_core::World,
    start: herd_core::Vec2,
    planner: Option<&dyn PathPlanner>,
    planners: &PlannerRegistry,
) -> Result<PlannedReference, SimError> {
    let mut cfg = scenario.config.planner.clone();
    cfg.seed = scenario.config.sim.seed;
    let (cfg, goal) = (&cfg, scenario.goal);
    let planned = match planner {
        Some(p) => plan_reference_with(p, cfg, world, start, goal),
        None => plan_reference_in(planners, cfg, world, start, goal),
    };
    planned.map_err(|e| match &e {
        // A grid that cannot be allocated is the scenario's `planner.resolution_m` (or its
        // world's size): an input error with the key, like the memory check's.
        PlanError::Grid(GridError::TooLarge { .. } | GridError::BadResolution { .. }) => {
            SimError::Invalid(InvalidKey::new("planner.resolution_m", e.to_string()))
        }
        // An end that is not free (outside, inside an obstacle, too close, or the goal on the
        // start) is the scenario's point, whichever planner noticed it.
        PlanError::StartBlocked { reason, .. } => {
            SimError::Invalid(InvalidKey::new("start.position", reason.to_string()))
        }
        PlanError::GoalBlocked { reason, .. } => {
            SimError::Invalid(InvalidKey::new("goal.position", reason.to_string()))
        }
        _ => SimError::Plan(e),
    })
}

/// Writes `path.csv` (`s,x,y`: arc length and points of the smoothed path) into `w`.
pub fn write_path_csv(path: &ReferencePath, w: &mut dyn Write) -> io::Result<()> {
    writeln!(w, "s,x,y")?;
    for (s, p) in path.sample(PATH_CSV_SPACING_M) {
        writeln!(w, "{},{},{}", shortest(s), shortest(p.x), shortest(p.y))?;
    }
    Ok(())
}

/// The scene (world, clearance, path, start, goal) as the renderer draws it.
pub fn scene(scenario: &LoadedScenario, path: &ReferencePath) -> herd_render::Scene {
    let samples: Vec<_> = path.sample(PATH_CSV_SPACING_M).into_iter().map(|(_, p)| p).collect();
    herd_render::Scene::from_world(
        // The walls of `world.bounds_are_walls` lie outside the map: not drawn.
        &scenario.world.without_walls(),
        scenario.config.planner.clearance_m,
        samples,
        scenario.start.position,
        scenario.goal,
        scenario.config.goal.radius,
    )
}

/// What `herd plan` produced.
#[derive(Debug)]
pub struct PlanReport {
    /// The plan.
    pub planned: PlannedReference,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// `herd plan`: plans and writes `path.csv` and `path.svg` into `out_dir`.
pub fn run_plan(scenario: &LoadedScenario, out_dir: &Path) -> Result<PlanReport, SimError> {
    let planned = plan(scenario, None, &PlannerRegistry::default())?;
    ensure_dir(out_dir)?;
    let _lock = FolderLock::acquire(out_dir)?;
    let csv = out_dir.join(names::PATH_CSV);
    write_atomic_with(&csv, |w| write_path_csv(planned.trajectory.path(), w))?;
    let svg = out_dir.join(names::PATH_SVG);
    let drawing = herd_render::render_path_svg(&scene(scenario, planned.trajectory.path()), &planned.grid_path)?;
    write_atomic(&svg, drawing.as_bytes())?;
    Ok(PlanReport { planned, files: vec![csv, svg] })
}
