//! `Simulation`: a `herd_sim::Simulation` (no output files) stepped and read from Python.

use crate::arrays::{point, points, points_from};
use crate::errors::{SimulationError, command_error, sim_error};
use crate::scenario::PyScenario;
use crate::stepping::{Stopped, Target, detached, drive};
use herd_sim::{LoadedScenario, Simulation};
use numpy::PyArray2;
use numpy::ndarray::Array2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Mutex;

/// The whole scheme — planner, leaders, followers — as `herd run` runs it, stepped from
/// Python. Building it plans the reference and evaluates t = 0; it writes no files (use the
/// module's `run()` for a run folder).
///
/// Every array property returns a new float64 array (a copy): writing to it never changes
/// the run. Change the run only through `set_follower_velocities` and `set_leader_forces`.
#[pyclass(module = "swarm_herding", name = "Simulation")]
#[derive(Debug)]
pub struct PySimulation {
    /// None after a panic of the core left its state unknown. (A Mutex only to make the class
    /// `Sync`; pyo3's borrow flag already gives one caller at a time.)
    sim: Mutex<Option<Simulation>>,
    scenario: LoadedScenario,
}

impl PySimulation {
    fn sim(&mut self) -> PyResult<&mut Simulation> {
        self.sim.get_mut().unwrap_or_else(|p| p.into_inner()).as_mut().ok_or_else(|| {
            SimulationError::new_err("this Simulation stopped at an internal error and cannot be used any more")
        })
    }

    fn drive(&mut self, py: Python<'_>, target: Target) -> PyResult<()> {
        let scenario = &self.scenario;
        let slot = self.sim.get_mut().unwrap_or_else(|p| p.into_inner());
        let Some(sim) = slot.as_mut() else {
            return Err(SimulationError::new_err(
                "this Simulation stopped at an internal error and cannot be used any more",
            ));
        };
        match drive(py, sim, target) {
            Ok(()) => Ok(()),
            Err(Stopped::Sim(e)) => Err(sim_error(scenario, e)),
            Err(Stopped::Py { err, poisoned }) => {
                if poisoned {
                    *slot = None;
                }
                Err(err)
            }
        }
    }
}

#[pymethods]
impl PySimulation {
    /// Plans the reference, builds the leaders and the followers, evaluates t = 0 (with the
    /// GIL released). Raises ScenarioError for a value a layer rejects at start (e.g. a time
    /// step above the stability limit), SimulationError when no path is found.
    #[new]
    fn new(py: Python<'_>, scenario: &PyScenario) -> PyResult<Self> {
        let loaded = scenario.loaded.clone();
        let built = detached(py, || Simulation::new(loaded.clone())).map_err(|s| match s {
            Stopped::Py { err, .. } => err,
            Stopped::Sim(e) => sim_error(&loaded, e),
        })?;
        let sim = built.map_err(|e| sim_error(&scenario.loaded, e))?;
        Ok(Self { sim: Mutex::new(Some(sim)), scenario: scenario.loaded.clone() })
    }

    /// Advances `n` integration steps of `sim.dt_s` (fewer if the run ends first). Returns
    /// True when the run has ended. Raises RunEndedError if it had already ended.
    /// More than one step releases the GIL; Ctrl-C stops it (KeyboardInterrupt) between
    /// steps, leaving the simulation usable at the step reached.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<bool> {
        self.drive(py, Target::Steps(n))?;
        Ok(self.sim()?.is_finished())
    }

    /// Steps until simulated time `until_s` (seconds) is reached or the run ends (None: to
    /// the end). Returns the status (None if still running). Releases the GIL; Ctrl-C stops
    /// it within about 0.05 s (KeyboardInterrupt), leaving the simulation usable.
    #[pyo3(signature = (until_s = None))]
    fn run(&mut self, py: Python<'_>, until_s: Option<f64>) -> PyResult<Option<&'static str>> {
        let target = match until_s {
            None => Target::Until(f64::INFINITY),
            Some(t) if t.is_finite() => Target::Until(t),
            Some(t) => return Err(PyValueError::new_err(format!("until_s must be finite or None, got {t}"))),
        };
        self.drive(py, target)?;
        self.status()
    }

    /// Replaces the coverage law's velocity commands (an (N, 2) array, world frame, m/s) for
    /// the next step: your own controller inside the scheme. The speed limit and the
    /// obstacle safety filter still apply. Raises ValueError for a wrong shape or a
    /// non-finite value, RunEndedError after the end.
    fn set_follower_velocities(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.sim()?.follower_positions().len();
        let velocities = points_from(v, n, "follower velocities")?;
        let scenario = self.scenario.clone();
        self.sim()?.set_follower_velocities(&velocities).map_err(|e| command_error(&scenario, e))
    }

    /// Adds external forces (an (M, 2) array, world frame, N) to the leaders' forces for the
    /// next step only; the leaders' safety filter still applies. Raises ValueError for a
    /// wrong shape or a non-finite value, RunEndedError after the end.
    fn set_leader_forces(&mut self, f: &Bound<'_, PyAny>) -> PyResult<()> {
        let m = self.sim()?.leader_positions().len();
        let forces = points_from(f, m, "leader forces")?;
        let scenario = self.scenario.clone();
        self.sim()?.set_leader_forces(&forces).map_err(|e| command_error(&scenario, e))
    }

    /// The scenario as run (resolved).
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario { loaded: self.scenario.clone() }
    }

    /// Simulated time t = steps · dt, seconds.
    #[getter]
    fn t(&mut self) -> PyResult<f64> {
        Ok(self.sim()?.time_s())
    }

    /// Integration steps taken.
    #[getter]
    fn steps(&mut self) -> PyResult<u64> {
        Ok(self.sim()?.steps())
    }

    /// The integration step `sim.dt_s`, seconds.
    #[getter]
    fn dt_s(&mut self) -> PyResult<f64> {
        Ok(self.sim()?.dt_s())
    }

    /// The time limit of the run, seconds (`sim.t_max_s`, or what "auto" gave).
    #[getter]
    fn t_max_s(&mut self) -> PyResult<f64> {
        Ok(self.sim()?.t_max_s())
    }

    /// None while the run goes on; then how it ended, as in summary.json: "goal_reached",
    /// "time_limit", "diverged", "stalled" or "collided".
    #[getter]
    fn status(&mut self) -> PyResult<Option<&'static str>> {
        Ok(self.sim()?.outcome().map(|o| o.status().as_str()))
    }

    /// None while the run goes on; then why it ended (summary.json's `reason`).
    #[getter]
    fn reason(&mut self) -> PyResult<Option<String>> {
        Ok(self.sim()?.outcome().map(ToString::to_string))
    }

    /// Leader positions, an (M, 2) float64 array, world frame, metres (row k−1 is leader k).
    #[getter]
    fn leaders<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(points(py, self.sim()?.leader_positions()))
    }

    /// Leader velocities, an (M, 2) float64 array, world frame, m/s.
    #[getter]
    fn leader_velocities<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(points(py, self.sim()?.leader_velocities()))
    }

    /// Follower positions, an (N, 2) float64 array, world frame, metres.
    #[getter]
    fn followers<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(points(py, self.sim()?.follower_positions()))
    }

    /// The velocity each follower moved with over the last step, an (N, 2) float64 array,
    /// world frame, m/s: the command after the speed limit and the obstacle safety filter
    /// (followers.csv's `vx,vy`; 0 at t = 0).
    #[getter]
    fn follower_velocities<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let applied = self.sim()?.followers().map_or(&[][..], |c| c.applied_velocities_world());
        Ok(points(py, applied))
    }

    /// The followers' velocity commands held for the next step, an (N, 2) float64 array,
    /// world frame, m/s (the coverage law's, or yours after set_follower_velocities).
    #[getter]
    fn follower_commands<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(points(py, self.sim()?.follower_velocities()))
    }

    /// Each follower's mesh now, an (N,) int64 array: 1..M/2−1, 0 outside the domain (the
    /// `mesh` column of followers.csv).
    #[getter]
    fn follower_mesh<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray1<i64>>> {
        let scenario = self.scenario.clone();
        let located = self.sim()?.locate_followers().map_err(|e| sim_error(&scenario, e))?;
        let mesh: Vec<i64> = located.iter().map(|l| l.mesh as i64).collect();
        Ok(numpy::PyArray1::from_vec(py, mesh))
    }

    /// Each follower's virtual coordinates (u, v) now, an (N, 2) float64 array (the `u,v`
    /// columns of followers.csv).
    #[getter]
    fn follower_virtual<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let scenario = self.scenario.clone();
        let located = self.sim()?.locate_followers().map_err(|e| sim_error(&scenario, e))?;
        let uv: Vec<_> = located.iter().map(|l| l.p_virtual).collect();
        Ok(points(py, &uv))
    }

    /// The reference now, a dict: `t`, `sigma` (its arc length, m), `position` Γ(t) and
    /// `velocity` Γ̇(t) (length-2 float64 arrays, world frame), as reference.csv.
    #[getter]
    fn reference<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = self.sim()?.reference();
        let d = PyDict::new(py);
        d.set_item("t", r.t_s)?;
        d.set_item("sigma", r.s_m)?;
        d.set_item("position", point(py, r.position))?;
        d.set_item("velocity", point(py, r.velocity))?;
        Ok(d)
    }

    /// The metrics at the latest recorded time, a dict with metrics.csv's column names:
    /// `t`, `tracking_error`, `coverage_error` (None when not computed), `max_strain`,
    /// `min_clearance`, `followers_outside`, `reference_lag`, `min_follower_clearance`,
    /// `max_penetration`.
    #[getter]
    fn metrics<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = *self.sim()?.latest_metrics();
        let d = PyDict::new(py);
        d.set_item("t", m.t_s)?;
        d.set_item("tracking_error", m.tracking_error_m)?;
        d.set_item("coverage_error", m.coverage_error)?;
        d.set_item("max_strain", m.max_strain)?;
        d.set_item("min_clearance", m.min_clearance_m)?;
        d.set_item("followers_outside", m.followers_outside)?;
        d.set_item("reference_lag", m.reference_lag_m)?;
        d.set_item("min_follower_clearance", m.min_follower_clearance_m)?;
        d.set_item("max_penetration", m.max_penetration_m)?;
        Ok(d)
    }

    /// The ladder's quadrilateral meshes, an (M/2−1, 4) int64 array of 0-based leader row
    /// indices, head first, corners counter-clockwise (mesh h is row h−1).
    #[getter]
    fn meshes<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let meshes = self.sim()?.meshes();
        let flat: Vec<i64> = meshes.iter().flat_map(|m| m.corners.map(|c| c as i64)).collect();
        let array = Array2::from_shape_vec((meshes.len(), 4), flat).expect("4 corners per mesh");
        Ok(PyArray2::from_owned_array(py, array))
    }

    fn __repr__(&mut self) -> PyResult<String> {
        let name = self.scenario.config.name.clone();
        let sim = self.sim()?;
        let status = sim.outcome().map_or("running", |o| o.status().as_str());
        Ok(format!("Simulation(scenario={name:?}, t={}, status={status})", sim.time_s()))
    }
}
