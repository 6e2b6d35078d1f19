//! herd-sim's errors as Python exceptions, with the text the `herd` CLI prints after
//! `error: ` (src/main.rs: `error_chain` and `located`).

use herd_sim::{LoadedScenario, SimError};
use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};

create_exception!(
    swarm_herding,
    ScenarioError,
    PyValueError,
    "A scenario that does not parse or validate, or an override that does not apply. The text is the `herd` \
     CLI's: file, line and column, the dotted key, the problem."
);
create_exception!(
    swarm_herding,
    SimulationError,
    PyRuntimeError,
    "A run that failed after its scenario loaded: planning found no path, an output could not be written, a \
     layer failed outside of a divergence, or an internal error."
);
create_exception!(
    swarm_herding,
    RunEndedError,
    SimulationError,
    "Stepping or commanding a Simulation whose run has already ended (see Simulation.status)."
);

/// `err` and its causes, outermost first, joined by ": "; a cause whose text is already in
/// the message is left out. The CLI's `error_chain` (src/main.rs) word for word, on
/// purpose: its text is the contract (python/tests checks the two agree on every bad
/// scenario). One shared function in herd-sim would serve both.
pub(crate) fn error_chain(err: &dyn std::error::Error) -> String {
    let mut out = err.to_string();
    let mut cause = err.source();
    while let Some(c) = cause {
        let msg = c.to_string();
        if !out.contains(&msg) {
            out.push_str(": ");
            out.push_str(&msg);
        }
        cause = c.source();
    }
    out
}

/// A scenario error as `ScenarioError`.
pub(crate) fn scenario_error(e: &herd_sim::ScenarioError) -> PyErr {
    ScenarioError::new_err(error_chain(e))
}

/// A run's error (the CLI's `located`): a value a layer rejected at start-up is located in
/// the scenario file (`ScenarioError`); the end of the run is `RunEndedError`; anything else
/// is `SimulationError` naming the scenario.
pub(crate) fn sim_error(scenario: &LoadedScenario, e: SimError) -> PyErr {
    match e {
        SimError::Invalid(key) => scenario_error(&scenario.invalid(key)),
        e @ SimError::Ended { .. } => RunEndedError::new_err(e.to_string()),
        other => SimulationError::new_err(format!("{}: {}", scenario.origin.display(), error_chain(&other))),
    }
}

/// A caller's command that herd-sim refused (wrong length, not finite): `ValueError`, or
/// `RunEndedError` after the end.
pub(crate) fn command_error(scenario: &LoadedScenario, e: SimError) -> PyErr {
    match e {
        SimError::Followers(_) | SimError::Leaders(_) | SimError::Invalid(_) => PyValueError::new_err(error_chain(&e)),
        other => sim_error(scenario, other),
    }
}

/// A panic inside the core, caught at the boundary: `SimulationError`, never a crash.
pub(crate) fn panic_error(payload: &(dyn std::any::Any + Send)) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_owned());
    SimulationError::new_err(format!(
        "internal error (a bug in swarm-herding, please report it): {what}; this Simulation cannot be used any more"
    ))
}
