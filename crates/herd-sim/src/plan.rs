//! `herd plan`: layer 1 alone — the reference path, written as `path.csv` and `path.svg`.

use crate::output::{ensure_dir, fmt_f64, write_atomic, write_atomic_with};
use crate::{LoadedScenario, SimError};
use herd_core::ReferencePath;
use herd_planner::{PlannedReference, plan_reference};
use std::path::{Path, PathBuf};

/// Spacing of the points in `path.csv`, metres (the issue asks for ≤ 0.05 m).
pub const PATH_CSV_SPACING_M: f64 = 0.05;

/// Plans the scenario's reference path with the planner named by `planner.kind`.
pub fn plan(scenario: &LoadedScenario) -> Result<PlannedReference, SimError> {
    Ok(plan_reference(&scenario.config.planner, &scenario.world, scenario.start.position, scenario.goal)?)
}

/// Writes `path.csv` (`s,x,y`, arc length and points of the smoothed path).
pub fn write_path_csv(path: &ReferencePath, file: &Path) -> Result<(), SimError> {
    write_atomic_with(file, |w| {
        writeln!(w, "s,x,y")?;
        for (s, p) in path.sample(PATH_CSV_SPACING_M) {
            writeln!(w, "{},{},{}", fmt_f64(s), fmt_f64(p.x), fmt_f64(p.y))?;
        }
        Ok(())
    })?;
    Ok(())
}

/// The scene (world, clearance, path, start, goal) as the renderer draws it.
pub fn scene(scenario: &LoadedScenario, path: &ReferencePath) -> herd_render::Scene {
    let samples: Vec<_> = path.sample(PATH_CSV_SPACING_M).into_iter().map(|(_, p)| p).collect();
    herd_render::Scene::from_world(
        &scenario.world,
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
    let planned = plan(scenario)?;
    ensure_dir(out_dir)?;
    let csv = out_dir.join("path.csv");
    write_path_csv(planned.trajectory.path(), &csv)?;
    let svg = out_dir.join(herd_render::PATH_SVG);
    let drawing = herd_render::render_path_svg(&scene(scenario, planned.trajectory.path()), &planned.grid_path)
        .map_err(|e| SimError::Render(e.to_string()))?;
    write_atomic(&svg, drawing.as_bytes())?;
    Ok(PlanReport { planned, files: vec![csv, svg] })
}
