//! # herd-py: the Python package `swarm_herding`
//!
//! The extension module `swarm_herding._native`: PyO3 classes over the same `herd_sim`
//! types the `herd` CLI uses, so the bindings cannot lag behind the core. `Scenario` wraps a
//! `LoadedScenario` ([`scenario`]), `Simulation` a `herd_sim::Simulation` ([`simulation`]),
//! and `run()` makes the builder calls of `herd_sim::run_scenario`, stepping in chunks so
//! that the GIL is released and Ctrl-C is seen ([`stepping`]). Errors become Python
//! exceptions with the CLI's text ([`errors`]); a panic of the core becomes
//! `SimulationError`, never a crash of the interpreter.
//!
//! ```python
//! import swarm_herding as sh
//! sim = sh.Simulation(sh.Scenario.from_file("scenarios/paper.toml"))
//! sim.run(until_s=2.0)
//! print(sim.followers.shape, sim.metrics["coverage_error"])
//! ```
//!
//! ## Boundaries
//! This crate only translates: it depends on `herd-sim` (and `herd-core` for its `Vec2`)
//! and nothing depends on it. No state of a run is kept here; nothing of Python reaches the
//! core.
#![warn(missing_docs)]

mod arrays;
mod errors;
mod scenario;
mod simulation;
mod stepping;

use errors::{RunEndedError, ScenarioError, SimulationError, scenario_error, sim_error};
use herd_sim::{RunMode, Simulation, load_scenario};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use scenario::PyScenario;
use simulation::PySimulation;
use std::path::PathBuf;
use stepping::{Stopped, Target, detached, drive};

/// Runs a scenario to the end as `herd run SCENARIO -o OUT_DIR` does and writes the same
/// files (byte for byte, but for summary.json's wall_time_s) into `out_dir`.
///
/// `scenario` is a path to a scenario file or a Scenario; `overrides` dotted keys as in
/// Scenario.with_overrides. Returns summary.json as a dict. Releases the GIL; Ctrl-C stops
/// it within about 0.05 s (KeyboardInterrupt; the folder then has no summary.json, like an
/// interrupted `herd run`).
#[pyfunction]
#[pyo3(signature = (scenario, out_dir, overrides = None))]
fn run<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    out_dir: PathBuf,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut loaded = match scenario.cast::<PyScenario>() {
        Ok(s) => s.get().loaded.clone(),
        Err(_) => {
            let path: PathBuf = scenario.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err("scenario: expected a path (str or os.PathLike) or a Scenario")
            })?;
            load_scenario(&path).map_err(|e| scenario_error(&e))?
        }
    };
    if let Some(o) = overrides {
        loaded = PyScenario { loaded }.with_overrides_dict(o)?.loaded;
    }
    let stopped = |loaded: &herd_sim::LoadedScenario, s: Stopped| match s {
        Stopped::Py { err, .. } => err,
        Stopped::Sim(e) => sim_error(loaded, e),
    };
    let dir = out_dir.clone();
    let built = detached(py, || Simulation::builder(loaded.clone()).mode(RunMode::Full).output_dir(dir).build())
        .map_err(|s| stopped(&loaded, s))?;
    let mut sim = built.map_err(|e| sim_error(&loaded, e))?;
    drive(py, &mut sim, Target::Until(f64::INFINITY)).map_err(|s| stopped(&loaded, s))?;
    let report = detached(py, || sim.finish()).map_err(|s| stopped(&loaded, s))?;
    let report = report.map_err(|e| sim_error(&loaded, e))?;
    let json = serde_json::to_string(&report.summary).expect("summary serialises");
    py.import("json")?.call_method1("loads", (json,))
}

/// The Python module `swarm_herding._native` (re-exported by `swarm_herding`).
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<PyScenario>()?;
    m.add_class::<PySimulation>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("RunEndedError", py.get_type::<RunEndedError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
