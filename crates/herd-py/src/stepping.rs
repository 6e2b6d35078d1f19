//! Stepping a [`Simulation`] from Python: in chunks of about [`CHUNK`] of wall time with the
//! GIL released, on a thread of rayon's pool (as `herd run` does, so the follower step's
//! parallel loops never go through rayon's injector), with `KeyboardInterrupt` checked
//! between chunks and a panic of the core caught at the boundary.

use crate::errors::panic_error;
use herd_sim::{SimError, Simulation};
use pyo3::prelude::*;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

/// Wall time stepped between two checks for Ctrl-C (the interrupt is seen within about this
/// long plus one step).
pub(crate) const CHUNK: Duration = Duration::from_millis(50);

/// How far to step.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Target {
    /// This many more steps (fewer if the run ends first).
    Steps(u64),
    /// Until simulated time reaches this, seconds (or the run ends).
    Until(f64),
}

/// Why stepping stopped early, other than the run ending (which is not an error).
#[derive(Debug)]
pub(crate) enum Stopped {
    /// herd-sim's error.
    Sim(SimError),
    /// A Python error: `KeyboardInterrupt` (or whatever a signal handler raised) or a caught
    /// panic (then `poisoned` is true: the simulation's state cannot be trusted any more).
    Py { err: PyErr, poisoned: bool },
}

/// Runs `op` on a thread of rayon's pool (the calling thread waits), as the CLI's `in_pool`.
pub(crate) fn in_pool<R: Send>(op: impl FnOnce() -> R + Send) -> R {
    rayon::scope(|_| op())
}

/// `op` with the GIL released, on rayon's pool, with a panic turned into an error.
pub(crate) fn detached<R: Send>(py: Python<'_>, op: impl FnOnce() -> R + Send) -> Result<R, Stopped> {
    py.detach(|| in_pool(|| catch_unwind(AssertUnwindSafe(op))))
        .map_err(|payload| Stopped::Py { err: panic_error(&*payload), poisoned: true })
}

/// Steps `sim` towards `target`. A single step runs on the calling thread with the GIL held
/// (releasing it would cost more than many a step); longer calls go in chunks.
pub(crate) fn drive(py: Python<'_>, sim: &mut Simulation, target: Target) -> Result<(), Stopped> {
    let dt_s = sim.dt_s();
    let end_step = match target {
        Target::Steps(n) => sim.steps().saturating_add(n),
        // Step k ends at k·dt; stop at the first step whose end reaches t_s (as run_until).
        Target::Until(t_s) if t_s.is_finite() => {
            let reached = |k: u64| (k as f64) * dt_s >= t_s - 1e-9 * dt_s;
            let mut k = ((t_s / dt_s).ceil().max(0.0) as u64).max(sim.steps());
            while k > sim.steps() && reached(k - 1) {
                k -= 1;
            }
            while !reached(k) {
                k += 1;
            }
            k
        }
        Target::Until(_) => u64::MAX,
    };
    // Stepping an ended run is the caller's error even when nothing would be stepped.
    if sim.is_finished() {
        return sim.step().map(drop).map_err(Stopped::Sim);
    }
    if end_step <= sim.steps() {
        return Ok(());
    }
    if end_step == sim.steps() + 1 {
        return catch_unwind(AssertUnwindSafe(|| sim.step()))
            .map_err(|payload| Stopped::Py { err: panic_error(&*payload), poisoned: true })?
            .map(drop)
            .map_err(Stopped::Sim);
    }
    while !sim.is_finished() && sim.steps() < end_step {
        let chunk = detached(py, || {
            let started = Instant::now();
            while !sim.is_finished() && sim.steps() < end_step {
                sim.step()?;
                if started.elapsed() >= CHUNK {
                    break;
                }
            }
            Ok::<(), SimError>(())
        })?;
        chunk.map_err(Stopped::Sim)?;
        py.check_signals().map_err(|err| Stopped::Py { err, poisoned: false })?;
    }
    Ok(())
}
