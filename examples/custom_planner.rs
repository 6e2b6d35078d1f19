//! Runs a scenario with a planner defined right here — the straight segment from start to
//! goal — and writes the standard outputs into OUTDIR, exactly as `herd run` would.
//!
//! The planner refuses (a clear error, exit status 1) when the segment passes closer than
//! `planner.clearance_m` to an obstacle. Its path then goes through the same shortcut,
//! smoothing and time law as every built-in planner's.
//!
//! ```sh
//! cargo run --release --example custom_planner -- scenarios/open-field.toml out/straight
//! ```

use herd_core::{PathPlanner, PlanError, PlanningProblem, Vec2};
use herd_sim::{Simulation, load_scenario};
use std::process::ExitCode;
use std::sync::Arc;

/// Why the straight segment cannot be used.
#[derive(Debug)]
struct TooClose {
    distance_m: f64,
    clearance_m: f64,
}

impl std::fmt::Display for TooClose {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the straight segment from start to goal passes {:.3} m from an obstacle, closer than planner.clearance_m = \
             {} m",
            self.distance_m, self.clearance_m
        )
    }
}

impl std::error::Error for TooClose {}

/// The straight segment from start to goal.
#[derive(Debug)]
struct StraightLine;

impl PathPlanner for StraightLine {
    fn kind(&self) -> &str {
        "straight-line"
    }

    fn plan(&self, problem: &PlanningProblem<'_>) -> Result<Vec<Vec2>, PlanError> {
        let distance_m = problem.world.segment_distance(problem.start, problem.goal);
        if distance_m < problem.clearance_m {
            let source = TooClose { distance_m, clearance_m: problem.clearance_m };
            return Err(PlanError::Planner { kind: self.kind().to_owned(), source: Arc::new(source) });
        }
        Ok(vec![problem.start, problem.goal])
    }
}

fn main() -> ExitCode {
    let args: Vec<_> = std::env::args_os().skip(1).collect();
    let [scenario, out_dir] = args.as_slice() else {
        eprintln!("usage: custom_planner SCENARIO OUTDIR");
        return ExitCode::from(2);
    };
    let result = (|| -> Result<_, Box<dyn std::error::Error>> {
        let scenario = load_scenario(scenario.as_ref())?;
        let mut sim = Simulation::builder(scenario).planner(Box::new(StraightLine)).output_dir(out_dir).build()?;
        sim.run_to_end()?;
        Ok(sim.finish()?)
    })();
    match result {
        Ok(report) => {
            println!("run `{}`: {} ({})", report.summary.name, report.summary.status.as_str(), report.summary.reason);
            for f in &report.files {
                println!("wrote {}", f.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
