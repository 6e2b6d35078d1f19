//! [`Simulation`]: the whole scheme as a value that can be stepped, observed and extended.
//!
//! Built from a loaded scenario by a [`SimulationBuilder`] (optionally with a caller's
//! planner, world model and output sinks), it plans the reference, builds the leader network
//! and the followers, evaluates t = 0, and then advances one integration step per
//! [`Simulation::step`]. Each step, data flows one way (STYLE pattern 6):
//!
//! world model → Γ(t) → leader step → divergence checks → follower advance (and, every
//! `followers.update_period_s`, a coverage update at the new leader state) → at recorded
//! times, metrics and every sink → stop conditions.
//!
//! The leaders use semi-implicit Euler (or RK4); the followers integrate their held world
//! velocity with explicit Euler and recompute it from the newest leader state every coverage
//! period (zero-order hold, docs/MATH.md §7). `herd run`, `herd leaders`, `herd bench` and
//! `herd batch` all drive this type; nothing else loops over steps.
//!
//! ```no_run
//! use herd_sim::{Simulation, load_scenario};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let scenario = load_scenario("scenarios/paper.toml".as_ref())?;
//! let mut sim = Simulation::builder(scenario).build()?;
//! while !sim.is_finished() {
//!     sim.step()?;
//! }
//! println!("{} at t = {} s", sim.outcome().unwrap(), sim.time_s());
//! # Ok(()) }
//! ```

use crate::memory::{MemoryEstimate, memory_budget};
use crate::metrics::{MetricsRow, MetricsTally};
use crate::online::{KnownWorld, PlanReason, PlanVersion, blocking, path_clearance_m, splice};
use crate::outcome::{Collider, Collision, Stall, StallCause};
use crate::outcome::{Divergence, Outcome};
use crate::output::{FolderLock, clear_run_outputs, ensure_dir, write_atomic};
use crate::plan::{initial_knowledge, plan_in};
use crate::registry::Registries;
use crate::run::{RunMode, RunObserver, RunReport};
use crate::scenario::{OnCollision, TimeLimit};
use crate::sink::{FollowerFrame, Frame, RunEnd, RunStart, Sink, names, standard_sinks};
use crate::summary::RunSummary;
use crate::world::{MovingWorld, StaticWorld, WorldModel};
use crate::{LoadedScenario, SimError};
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{GovernedClock, ReferenceMode};
use herd_core::{InvalidKey, LeaderDomain, Mesh, PathPlanner, ReferenceSample, ReferenceTrajectory, Vec2, World};
use herd_followers::{Coverage, CoverageLaw, FollowerError, FollowerLocation, FollowerModel, SingleIntegrator};
use herd_leaders::{LeaderError, LeaderNetwork};
use herd_planner::{PlannedReference, PlannerRegistry};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Number of steps between two progress callbacks of [`Simulation::run_until_observed`].
pub const PROGRESS_EVERY_STEPS: u64 = 250;

/// Builds a [`Simulation`]; every part not given takes the scenario's.
#[must_use]
pub struct SimulationBuilder {
    scenario: LoadedScenario,
    mode: RunMode,
    planner: Option<Box<dyn PathPlanner>>,
    world: Option<Box<dyn WorldModel>>,
    law: Option<Box<dyn CoverageLaw>>,
    model: Option<Box<dyn FollowerModel>>,
    registries: Registries,
    out_dir: Option<PathBuf>,
    sinks: Vec<Box<dyn Sink>>,
    /// Count the output recording in the memory check even without `out_dir`.
    estimate_outputs: bool,
}

impl std::fmt::Debug for SimulationBuilder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimulationBuilder")
            .field("scenario", &self.scenario.config.name)
            .field("mode", &self.mode)
            .field("planner", &self.planner)
            .field("law", &self.law)
            .field("model", &self.model)
            .field("registries", &self.registries)
            .field("out_dir", &self.out_dir)
            .field("sinks", &self.sinks.iter().map(|s| s.name().to_owned()).collect::<Vec<_>>())
            .finish_non_exhaustive()
    }
}

impl SimulationBuilder {
    /// Which layers run (default: all three).
    pub fn mode(mut self, mode: RunMode) -> Self {
        self.mode = mode;
        self
    }

    /// Plans with this planner instead of the one `planner.kind` names. The resolved
    /// scenario (`scenario.toml`) then records `planner.kind = planner.kind()`.
    pub fn planner(mut self, planner: Box<dyn PathPlanner>) -> Self {
        self.planner = Some(planner);
        self
    }

    /// Resolves `planner.kind` and `followers.law` in `registries` (default: the built-ins).
    pub fn registries(mut self, registries: Registries) -> Self {
        self.registries = registries;
        self
    }

    /// Runs the followers with this coverage law instead of the one `followers.law` names.
    /// The resolved scenario then records `followers.law = law.name()`.
    pub fn law(mut self, law: Box<dyn CoverageLaw>) -> Self {
        self.law = Some(law);
        self
    }

    /// Moves the followers with this motion model instead of the single integrator with
    /// `followers.max_speed_mps`.
    pub fn follower_model(mut self, model: Box<dyn FollowerModel>) -> Self {
        self.model = Some(model);
        self
    }

    /// Runs in this world model instead of the scenario's static `[world]`.
    pub fn world_model(mut self, world: Box<dyn WorldModel>) -> Self {
        self.world = Some(world);
        self
    }

    /// Writes the standard outputs ([`standard_sinks`]) and `summary.json` into `dir`.
    pub fn output_dir(mut self, dir: impl Into<PathBuf>) -> Self {
        self.out_dir = Some(dir.into());
        self
    }

    /// Adds a sink; sinks are called in the order added, after the standard ones.
    pub fn sink(mut self, sink: Box<dyn Sink>) -> Self {
        self.sinks.push(sink);
        self
    }

    /// Counts the recording that `herd run` keeps for the figures and the replay in the
    /// memory check even though this simulation writes no files (what `herd check` does: it
    /// refuses what `herd run` could not fit). Without an output folder the recording is
    /// otherwise not counted, because it is not kept.
    pub fn estimate_outputs(mut self, on: bool) -> Self {
        self.estimate_outputs = on;
        self
    }

    /// Plans, builds both layers, evaluates and records t = 0.
    ///
    /// Fails on invalid input ([`SimError::Invalid`]: a run that would not fit in memory
    /// ([`crate::memory`], checked before anything is allocated), a time step above the
    /// stability limit, a rejected initial state), planning failures and outputs that cannot
    /// be opened. A
    /// coverage update that fails at t = 0 is not an error: the run ends at once, diverged.
    pub fn build(self) -> Result<Simulation, SimError> {
        let SimulationBuilder {
            mut scenario,
            mode,
            planner,
            world,
            law,
            model,
            registries,
            out_dir,
            sinks: extra,
            estimate_outputs,
        } = self;
        let outputs = out_dir.is_some() || estimate_outputs;
        let budget = memory_budget()?;
        let fixed_t_max = scenario.config.sim.t_max_s.fixed();
        MemoryEstimate::for_run(&scenario, mode, outputs, fixed_t_max).check(budget).map_err(SimError::Invalid)?;
        let world: Box<dyn WorldModel> = match world {
            Some(w) => w,
            None => match MovingWorld::from_config(&scenario.config.world, scenario.config.sim.dt_s)
                .map_err(SimError::Invalid)?
            {
                Some(moving) => Box::new(moving),
                None => Box::new(StaticWorld(scenario.world.clone())),
            },
        };
        let mut world = world;
        world.advance_to(0.0);
        let known = initial_knowledge(&scenario, world.world());
        let plan_world = known.as_ref().map_or(&scenario.world, KnownWorld::world);
        let planned =
            plan_in(&scenario, plan_world, scenario.start.position, planner.as_deref(), &registries.planners)?;
        // `sim.t_max_s = "auto"` is known now: check it as a fixed one would have been.
        let t_max_s = scenario.config.sim.t_max_s.seconds_for(planned.trajectory.duration_s());
        if fixed_t_max.is_none() {
            // Planning online, replans may extend an "auto" limit up to twice this one.
            let most_s = if known.is_some() { 2.0 * t_max_s } else { t_max_s };
            scenario.config.sim.check_steps(most_s).map_err(|e| SimError::Invalid(e.within("sim")))?;
            MemoryEstimate::for_run(&scenario, mode, outputs, Some(most_s)).check(budget).map_err(SimError::Invalid)?;
        }
        if let Some(p) = &planner {
            scenario.config.planner.kind = p.kind().to_owned();
        }
        if let Some(l) = &law {
            scenario.config.followers.law = l.name().to_owned();
        }
        let cfg = &scenario.config;
        let (seed, dt_s) = (cfg.sim.seed, cfg.sim.dt_s);
        let network = LeaderNetwork::new(&cfg.leaders, scenario.start, &mut seeded_stream(seed, Stream::LeaderInit))
            .map_err(leader_error)?;
        network.check_time_step(dt_s).map_err(leader_error)?;
        let coverage = match mode {
            RunMode::Full => {
                let law = match law {
                    Some(l) => l,
                    None => registries.laws.build(&cfg.followers).map_err(follower_error)?,
                };
                let model = model.unwrap_or_else(|| Box::new(SingleIntegrator::from_config(&cfg.followers)));
                let rng = &mut seeded_stream(seed, Stream::FollowerInit);
                Some(Coverage::with_parts(&cfg.followers, &network, rng, law, model).map_err(follower_error)?)
            }
            RunMode::LeadersOnly => None,
        };
        let mut sinks = Vec::new();
        let mut lock = None;
        if let Some(dir) = &out_dir {
            ensure_dir(dir)?;
            // One writer per folder; then the previous run's outputs go, summary.json first.
            lock = Some(FolderLock::acquire(dir)?);
            clear_run_outputs(dir, names::SUMMARY_JSON, names::RUN_FILES)?;
            sinks = standard_sinks(&scenario, mode, dir);
        }
        sinks.extend(extra);
        let max_steps = (t_max_s / dt_s - 1e-9).ceil().max(1.0) as u64;
        let clock = GovernedClock::new(cfg.leaders.reference, cfg.leaders.reference_lag_m);
        let record_every = to_steps(cfg.output.every_s, dt_s);
        let update_every = to_steps(cfg.followers.update_period_s, dt_s);
        let tally = MetricsTally::new(network.monitor());
        let plans = vec![PlanVersion {
            version: 0,
            t_s: 0.0,
            head: scenario.start.position,
            reason: PlanReason::Initial,
            trajectory: planned.trajectory.clone(),
            followed_m: planned.trajectory.path().length(),
            min_clearance_m: planned.min_clearance_m,
        }];
        let online = known.map(|known| Online {
            known_at_plan: known.count(),
            known,
            planner,
            planners: registries.planners,
            found: Vec::new(),
            // A replan may extend an "auto" limit, up to twice the first one (the memory
            // estimate allowed for that much recording).
            t_max_cap_s: 2.0 * t_max_s,
        });
        let mut sim = Simulation {
            scenario,
            planned,
            plans,
            online,
            mode,
            world,
            network,
            coverage,
            sinks,
            out_dir,
            _lock: lock,
            t_text: String::with_capacity(24),
            dt_s,
            max_steps,
            record_every,
            update_every,
            step: 0,
            tally,
            outcome: None,
            busy: Duration::ZERO,
            clock,
            t_max_s,
            progress: Progress { best_sigma_m: 0.0, since_s: 0.0 },
            collisions: None,
            head_sigma_m: 0.0,
        };
        let start = RunStart {
            scenario: &sim.scenario,
            trajectory: &sim.planned.trajectory,
            mode,
            leader_count: sim.network.leader_count(),
            follower_count: sim.coverage.as_ref().map_or(0, Coverage::len),
            meshes: sim.network.meshes(),
            spacing_m: sim.network.spacing_m(),
            max_steps,
            record_every_steps: record_every,
        };
        for sink in &mut sim.sinks {
            sink.begin(&start).map_err(|source| SimError::Sink { sink: sink.name().to_owned(), source })?;
        }
        // The wall time reported is that of the run loop: from the update at t = 0 on.
        let started = Instant::now();
        if let Some(c) = sim.coverage.as_mut()
            && let Err(error) = c.update(&sim.network)
        {
            sim.outcome = Some(Outcome::Diverged(Divergence::InitialCoverage { error }));
        }
        sim.record(0)?;
        sim.busy += started.elapsed();
        Ok(sim)
    }
}

/// A run of the whole scheme (or of layers 1–2), stepped by the caller.
///
/// The state is read through the accessors; it changes only through [`Simulation::step`]
/// and the `run_*` methods. Once [`Simulation::is_finished`], [`Simulation::finish`] closes
/// the sinks and writes `summary.json`.
pub struct Simulation {
    scenario: LoadedScenario,
    /// The version of the reference being followed (the last of `plans`).
    planned: PlannedReference,
    /// Every version of the reference so far (one without replanning).
    plans: Vec<PlanVersion>,
    /// Planning online (`planner.knowledge = "sensed"`).
    online: Option<Online>,
    mode: RunMode,
    world: Box<dyn WorldModel>,
    network: LeaderNetwork,
    coverage: Option<Coverage>,
    sinks: Vec<Box<dyn Sink>>,
    out_dir: Option<PathBuf>,
    /// Held while the run writes into `out_dir`.
    _lock: Option<FolderLock>,
    /// The record time as CSV text (a buffer reused at every record).
    t_text: String,
    dt_s: f64,
    max_steps: u64,
    record_every: u64,
    update_every: u64,
    step: u64,
    tally: MetricsTally,
    outcome: Option<Outcome>,
    /// Wall-clock time spent in the run loop: the evaluation of t = 0 and every step since
    /// (what `summary.json` reports as `wall_time_s`; planning and set-up are not in it).
    busy: Duration,
    /// The reference's clock (governed or timed, `leaders.reference`).
    clock: GovernedClock,
    /// The time limit, seconds (`sim.t_max_s`, or its `"auto"` value).
    t_max_s: f64,
    /// Progress along the path, for `stalled`.
    progress: Progress,
    /// Collisions so far (with `sim.on_collision = "record"`): first, deepest, times.
    collisions: Option<(Collision, f64, u64)>,
    /// The head's arc length along the path at the last recorded time (of its nearest point).
    head_sigma_m: f64,
}

/// What a run planning online keeps (`planner.knowledge = "sensed"`, MATH.md §10.6).
struct Online {
    known: KnownWorld,
    /// How many obstacles were known when the current version was planned.
    known_at_plan: usize,
    /// The caller's planner, if one was given, else `planners` by `planner.kind`.
    planner: Option<Box<dyn PathPlanner>>,
    planners: PlannerRegistry,
    /// Obstacles found at this step (scratch).
    found: Vec<usize>,
    /// The most an `"auto"` time limit may grow to, seconds.
    t_max_cap_s: f64,
}

/// The best progress of the head along the path and since when it has not improved.
#[derive(Clone, Copy, Debug)]
struct Progress {
    best_sigma_m: f64,
    since_s: f64,
}

/// What holds a stalled body (MATH.md §6a): a rung whose two leaders both sense obstacles
/// spans a passage of width |x_a − x_b| + d_a + d_b; if the narrowest is below what the ladder
/// can squeeze to within the strain bound, l0·(1 − e*) + 2·`min_clearance_m`, the passage is
/// too narrow; else, leaders that sense an obstacle are held at it; else the body simply does
/// not follow.
fn stall_cause(network: &LeaderNetwork, world: &World, cfg: &herd_leaders::LeadersConfig) -> StallCause {
    let x = network.positions();
    let near: Vec<Option<(usize, f64)>> = x
        .iter()
        .map(|p| world.nearest(*p).map(|c| (c.obstacle, c.distance)).filter(|(_, d)| *d < cfg.sensing_range_m))
        .collect();
    let bound = herd_leaders::LEMMA_STRAIN_BOUND;
    let needed_m = cfg.spacing_m * (1.0 - bound) + 2.0 * cfg.min_clearance_m;
    // The passage a rung faces: the gap between the two obstacles its leaders sense.
    let narrowest = (0..x.len() / 2)
        .filter_map(|r| {
            let (a, b) = (2 * r, 2 * r + 1);
            let ((oa, _), (ob, _)) = (near[a]?, near[b]?);
            (oa != ob).then(|| (world.gap_between(oa, ob, 0.5 * (x[a] + x[b])), oa, ob))
        })
        .min_by(|p, q| p.0.total_cmp(&q.0));
    if let Some((width_m, oa, ob)) = narrowest.filter(|w| w.0 < needed_m) {
        let mut obstacles = vec![oa.min(ob), oa.max(ob)];
        obstacles.dedup();
        let obstacles = obstacles.into_iter().map(|o| world.obstacle_ref(o)).collect();
        return StallCause::TooNarrow {
            width_m,
            needed_m,
            strain: network.monitor().max_abs_strain(),
            bound,
            obstacles,
        };
    }
    match near.iter().flatten().min_by(|p, q| p.1.total_cmp(&q.1)) {
        Some(&(obstacle, clearance_m)) => StallCause::HeldAt { obstacle: world.obstacle_ref(obstacle), clearance_m },
        None => StallCause::NotFollowing,
    }
}

/// Progress along the path smaller than this does not count (metres).
const PROGRESS_M: f64 = 0.05;

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("scenario", &self.scenario.config.name)
            .field("mode", &self.mode)
            .field("step", &self.step)
            .field("outcome", &self.outcome)
            .finish_non_exhaustive()
    }
}

impl Simulation {
    /// A builder for `scenario`.
    pub fn builder(scenario: LoadedScenario) -> SimulationBuilder {
        SimulationBuilder {
            scenario,
            mode: RunMode::Full,
            planner: None,
            world: None,
            law: None,
            model: None,
            registries: Registries::default(),
            out_dir: None,
            sinks: Vec::new(),
            estimate_outputs: false,
        }
    }

    /// The scenario's run with no outputs: plan, build, evaluate t = 0.
    pub fn new(scenario: LoadedScenario) -> Result<Self, SimError> {
        Self::builder(scenario).build()
    }

    /// Advances one integration step of `sim.dt_s`. Returns true when the run has ended
    /// with this step (see [`Simulation::outcome`]).
    ///
    /// Errors: [`SimError::Ended`] when the run has already ended; sink and follower-location
    /// failures while recording.
    pub fn step(&mut self) -> Result<bool, SimError> {
        let started = Instant::now();
        let ended = self.advance();
        self.busy += started.elapsed();
        ended
    }

    /// Steps until simulated time `t_s` is reached or the run ends; returns the outcome if
    /// it has ended.
    pub fn run_until(&mut self, t_s: f64) -> Result<Option<&Outcome>, SimError> {
        self.run_until_observed(t_s, &mut ())
    }

    /// Steps to the end of the run.
    pub fn run_to_end(&mut self) -> Result<&Outcome, SimError> {
        self.run_until_observed(f64::INFINITY, &mut ())?;
        Ok(self.outcome.as_ref().expect("run_until(∞) ends the run"))
    }

    /// [`Simulation::run_until`] calling `observer` every [`PROGRESS_EVERY_STEPS`] steps.
    pub fn run_until_observed(
        &mut self,
        t_s: f64,
        observer: &mut dyn RunObserver,
    ) -> Result<Option<&Outcome>, SimError> {
        let started = Instant::now();
        let result = (|| -> Result<(), SimError> {
            // Step k ends at k·dt; stop at the first step whose end reaches t_s.
            while self.outcome.is_none() && (self.step as f64) * self.dt_s < t_s - 1e-9 * self.dt_s {
                self.advance()?;
                if self.step.is_multiple_of(PROGRESS_EVERY_STEPS) {
                    observer.progress(self.time_s(), self.t_max_s, self.step);
                }
            }
            Ok(())
        })();
        self.busy += started.elapsed();
        result?;
        Ok(self.outcome.as_ref())
    }

    /// One step of the loop (STYLE pattern 6); true when the run ended with it.
    fn advance(&mut self) -> Result<bool, SimError> {
        if let Some(outcome) = &self.outcome {
            return Err(SimError::Ended { status: outcome.status(), t_s: self.time_s() });
        }
        let k = self.step + 1;
        let dt = self.dt_s;
        let t_start = (k - 1) as f64 * dt;
        let reference = self.clock.sample(&self.planned.trajectory, t_start);
        let stepped = self.network.step(&reference, self.world.world(), dt);
        self.step = k;
        if self.scenario.config.leaders.reference == ReferenceMode::Governed {
            // The lag against this step's reference point (within Γ̇·dt of the one at its end).
            let lag = (reference.position - self.network.head_center()).norm();
            self.clock.advance(dt, lag);
        }
        let monitor = self.network.monitor();
        self.tally.step(monitor);
        let t_s = k as f64 * dt;
        let limit = self.scenario.config.sim.abort_strain;
        let mut diverged = if let Err(error) = stepped {
            Some(Divergence::LeaderStep { step: k, t_s, error })
        } else if monitor.max_abs_strain() > limit {
            Some(Divergence::Strain { step: k, t_s, strain: monitor.max_abs_strain(), limit })
        } else {
            monitor
                .mesh_signed_areas()
                .iter()
                .enumerate()
                .find(|(_, a)| a.is_nan() || **a <= 0.0)
                .map(|(h, a)| Divergence::MeshInverted { step: k, t_s, mesh: h + 1, signed_area_m2: *a })
        };
        if diverged.is_none()
            && let Some(c) = self.coverage.as_mut()
        {
            let update = k.is_multiple_of(self.update_every);
            let world = self.world.world();
            let moved =
                c.advance(dt, world).and_then(|_| if update { c.update(&self.network).map(|_| ()) } else { Ok(()) });
            if let Err(error) = moved {
                diverged = Some(Divergence::FollowerStep { step: k, t_s, error });
            }
        }
        if let Some(d) = diverged {
            self.outcome = Some(Outcome::Diverged(d));
            return Ok(true);
        }
        // The world at t_k: moving obstacles where the step took them (what the collision
        // checks, the sensing and the record see; the next step starts from it).
        self.world.advance_to(t_s);
        if self.online.is_some()
            && let Some(end) = self.sense(t_s)
        {
            self.outcome = Some(end);
            return Ok(true);
        }
        // A leader inside an obstacle is seen by its own sensor at every step (distance 0).
        let leader_inside = self.network.monitor().min_obstacle_distance_m() <= 0.0;
        let recorded = k.is_multiple_of(self.record_every);
        if recorded {
            self.record(k / self.record_every)?;
        }
        let collision = if recorded || leader_inside { self.collision(t_s) } else { None };
        if let Some(c) = collision {
            let depth = c.depth_m;
            let entry = self.collisions.get_or_insert((c, 0.0, 0));
            entry.1 = entry.1.max(depth);
            entry.2 += 1;
            self.tally.max_penetration_m = self.tally.max_penetration_m.max(depth);
            if self.scenario.config.sim.on_collision == OnCollision::Stop {
                self.outcome = Some(self.collided(None));
                return Ok(true);
            }
        }
        let sim = &self.scenario.config.sim;
        let head = self.network.head_center();
        let distance_m = (head - self.scenario.goal).norm();
        let slow = self.network.velocities().iter().all(|v| v.norm() < sim.goal_speed_mps);
        let ended = if slow && distance_m <= self.scenario.config.goal.radius {
            Some(Outcome::GoalReached { t_s, head, distance_m, speed_limit_mps: sim.goal_speed_mps })
        } else if recorded && let Some(stall) = self.stalled(t_s, distance_m) {
            // Planning online, a stall after something new was sensed is a reason to replan.
            match &self.online {
                Some(o) if o.known.count() > o.known_at_plan => self.replan(t_s, PlanReason::Stalled),
                _ => Some(Outcome::Stalled(stall)),
            }
        } else if k >= self.max_steps {
            Some(Outcome::TimeLimit { t_max_s: self.t_max_s })
        } else {
            None
        };
        if let Some(end) = ended {
            // A run never ends `goal_reached` (or any other way) after a collision.
            self.outcome = Some(if self.collisions.is_some() { self.collided(Some(end)) } else { end });
        }
        Ok(self.outcome.is_some())
    }

    /// `collided`, from the collisions so far.
    fn collided(&self, then: Option<Outcome>) -> Outcome {
        let (first, max_penetration_m, times) = self.collisions.expect("a collision was recorded");
        Outcome::Collided { first, max_penetration_m, times, then: then.map(Box::new) }
    }

    /// Planning online, after a step ending at `t_s`: what the leaders sense now becomes known;
    /// a newly known obstacle closer to the rest of the reference than the planner's clearance
    /// (or than the current version keeps) makes the run replan. `Some` ends the run.
    fn sense(&mut self, t_s: f64) -> Option<Outcome> {
        let online = self.online.as_mut().expect("called when planning online");
        let mut found = std::mem::take(&mut online.found);
        found.clear();
        let new = online.known.sense(self.world.world(), self.network.positions(), &mut found, t_s);
        let mut end = None;
        if new > 0 {
            let from_m = self.clock.sample(&self.planned.trajectory, t_s).s_m;
            let current = self.plans.last().expect("the initial plan").min_clearance_m;
            let threshold_m = self.scenario.config.planner.clearance_m.min(current) - 1e-9;
            let path = self.planned.trajectory.path();
            if let Some((obstacle, distance_m)) = blocking(path, from_m, self.world.world(), &found, threshold_m) {
                end = self.replan(t_s, PlanReason::Blocked { obstacle, distance_m });
            }
        }
        if let Some(online) = self.online.as_mut() {
            online.found = found;
        }
        end
    }

    /// Plans again at `t_s` from the head on what is known and splices the new path onto the
    /// reference (MATH.md §10.6). `Some(stalled)` when no path is found.
    fn replan(&mut self, t_s: f64, reason: PlanReason) -> Option<Outcome> {
        // Moving obstacles are planned round where they are now.
        if let Some(online) = self.online.as_mut() {
            online.known.refresh(self.world.world());
        }
        let online = self.online.as_ref().expect("called when planning online");
        let head = self.network.head_center();
        let now = self.clock.sample(&self.planned.trajectory, t_s);
        let start_mps = self.planned.trajectory.law().sample(self.clock.theta_s(t_s)).speed_mps;
        let known = online.known.world();
        let attempt = |from: Vec2| plan_in(&self.scenario, known, from, online.planner.as_deref(), &online.planners);
        // The head may be within the clearance of what it just sensed: then from Γ(t).
        let cfg = &self.scenario.config.planner;
        let planned = attempt(head).or_else(|_| attempt(now.position)).and_then(|p| {
            let spliced = splice(&now, start_mps, p.trajectory.path(), cfg.speed_mps, cfg.ramp_time_s)
                .map_err(|e| SimError::Plan(herd_core::PlanError::Smoothing(herd_core::SmoothingError::Spline(e))))?;
            Ok((p, spliced))
        });
        let (planned, spliced) = match planned {
            Ok(p) => p,
            Err(error) => {
                let path_length_m = self.planned.trajectory.path().length();
                let cause = StallCause::NoPath { known: online.known.count(), message: error.to_string() };
                let stall_s = t_s - self.progress.since_s;
                let sigma_m = self.head_sigma_m;
                let reference_lag_m = (now.position - head).norm();
                return Some(Outcome::Stalled(Stall {
                    t_s,
                    stall_s,
                    head,
                    sigma_m,
                    path_length_m,
                    reference_lag_m,
                    cause,
                }));
            }
        };
        let min_clearance_m = path_clearance_m(spliced.path(), known);
        let known_count = online.known.count();
        let cap_s = online.t_max_cap_s;
        if let Some(last) = self.plans.last_mut() {
            last.followed_m = now.s_m;
        }
        self.plans.push(PlanVersion {
            version: self.plans.len(),
            t_s,
            head,
            reason,
            trajectory: spliced.clone(),
            followed_m: spliced.path().length(),
            min_clearance_m,
        });
        if let TimeLimit::Auto = self.scenario.config.sim.t_max_s {
            let wanted_s = t_s + TimeLimit::Auto.seconds_for(spliced.duration_s());
            self.t_max_s = self.t_max_s.max(wanted_s.min(cap_s));
            self.max_steps = (self.t_max_s / self.dt_s - 1e-9).ceil().max(1.0) as u64;
        }
        self.planned = PlannedReference {
            grid_path: planned.grid_path,
            waypoints: planned.waypoints,
            trajectory: spliced,
            min_clearance_m,
        };
        self.clock.restart_at(t_s);
        self.progress = Progress { best_sigma_m: 0.0, since_s: t_s };
        self.head_sigma_m = 0.0;
        if let Some(online) = self.online.as_mut() {
            online.known_at_plan = known_count;
        }
        None
    }

    /// The deepest leader, follower or spring inside an obstacle now, if any.
    fn collision(&self, t_s: f64) -> Option<Collision> {
        let world = self.world.world();
        if world.obstacles().is_empty() {
            return None;
        }
        let mut deepest: Option<Collision> = None;
        let mut consider = |what: Collider, depth_m: f64, obstacle: usize| {
            if depth_m > 0.0 && deepest.is_none_or(|d| depth_m > d.depth_m) {
                deepest = Some(Collision { t_s, what, obstacle: world.obstacle_ref(obstacle), depth_m });
            }
        };
        for (i, p) in self.network.positions().iter().enumerate() {
            if let Some(c) = world.nearest(*p).filter(|c| c.inside) {
                consider(Collider::Leader(i + 1), -c.signed_distance(*p), c.obstacle);
            }
        }
        let x = self.network.positions();
        for e in self.network.ladder().edges() {
            let (depth, obstacle) = world.segment_penetration(x[e.a], x[e.b]);
            if let Some(o) = obstacle {
                consider(Collider::Spring(e.a + 1, e.b + 1), depth, o);
            }
        }
        if let Some(c) = &self.coverage {
            for (i, p) in c.positions_world().iter().enumerate() {
                if world.in_obstacle(*p)
                    && let Some(n) = world.nearest(*p)
                {
                    consider(Collider::Follower(i + 1), -n.signed_distance(*p), n.obstacle);
                }
            }
        }
        deepest
    }

    /// `stalled` when the head has not moved `PROGRESS_M` further along the path for
    /// `sim.stall_s` while away from the goal.
    fn stalled(&mut self, t_s: f64, goal_distance_m: f64) -> Option<Stall> {
        let path = self.planned.trajectory.path();
        let head = self.network.head_center();
        // From this recorded time's E_Γ (`record` runs first).
        let sigma_m = self.head_sigma_m;
        if sigma_m > self.progress.best_sigma_m + PROGRESS_M {
            self.progress = Progress { best_sigma_m: sigma_m, since_s: t_s };
            return None;
        }
        let stall_s = self.scenario.config.sim.stall_s;
        if t_s - self.progress.since_s < stall_s || goal_distance_m <= self.scenario.config.goal.radius {
            return None;
        }
        let cause = stall_cause(&self.network, self.world.world(), &self.scenario.config.leaders);
        let reference_lag_m = (self.clock.sample(&self.planned.trajectory, t_s).position - head).norm();
        Some(Stall { t_s, stall_s, head, sigma_m, path_length_m: path.length(), reference_lag_m, cause })
    }

    /// Evaluates the metrics at record time `j · every_s` and hands the frame to every sink.
    fn record(&mut self, j: u64) -> Result<(), SimError> {
        let t_s = j as f64 * self.scenario.config.output.every_s;
        let mut t_text = std::mem::take(&mut self.t_text);
        t_text.clear();
        crate::format::push_fixed(&mut t_text, t_s, crate::format::TIME_DECIMALS);
        let world = self.world.world();
        let positions = self.network.positions();
        let (head_sigma_m, tracking_error_m) = self.planned.trajectory.path().nearest(self.network.head_center());
        self.head_sigma_m = head_sigma_m;
        // The leaders' monitor sees obstacles only within their sensing range; the metric is
        // the true distance from every leader to every obstacle surface (+∞ without obstacles).
        let min_clearance_m = positions.iter().map(|p| world.distance(*p)).fold(f64::INFINITY, f64::min);
        let reference = self.clock.sample(&self.planned.trajectory, t_s);
        let min_follower_clearance_m = match &self.coverage {
            Some(c) if !world.obstacles().is_empty() => {
                // The safety filter's bounds give the exact distance cheaply when no follower is
                // inside; the signed distance (negative inside) only when one is.
                // (+∞ before the first advance, when the filter has not seen this world yet.)
                let outside_m = c.min_obstacle_distance_m();
                if outside_m > 0.0 && outside_m.is_finite() {
                    outside_m
                } else {
                    c.positions_world().iter().map(|p| world.signed_distance(*p)).fold(f64::INFINITY, f64::min)
                }
            }
            _ => f64::INFINITY,
        };
        let x = self.network.positions();
        let leader_depth = x.iter().map(|p| -world.signed_distance(*p)).fold(0.0, f64::max);
        let spring_depth = self
            .network
            .ladder()
            .edges()
            .iter()
            .map(|e| world.segment_penetration(x[e.a], x[e.b]).0)
            .fold(0.0, f64::max);
        let mut row = MetricsRow {
            t_s,
            tracking_error_m,
            coverage_error: None,
            max_strain: self.network.monitor().max_abs_strain(),
            min_clearance_m,
            followers_outside: 0,
            reference_lag_m: (reference.position - self.network.head_center()).norm(),
            min_follower_clearance_m,
            max_penetration_m: leader_depth.max(spring_depth).max(-min_follower_clearance_m).max(0.0),
        };
        if let Some(c) = self.coverage.as_mut() {
            // Metrics and locations from the state at t itself (not the last coverage update).
            match c.evaluate(&self.network) {
                Ok(m) => {
                    row.coverage_error = Some(m.e_c);
                    row.followers_outside = m.outside;
                }
                Err(_) => {
                    c.locate_all(&self.network).map_err(SimError::Followers)?;
                }
            }
        }
        self.tally.row(row);
        let frame = Frame {
            index: j,
            t_s,
            t_text: &t_text,
            leader_positions: positions,
            leader_velocities: self.network.velocities(),
            followers: self.coverage.as_ref().map(|c| FollowerFrame {
                positions: c.positions_world(),
                velocities: c.applied_velocities_world(),
                locations: c.locations(),
            }),
            reference: &reference,
            metrics: &row,
            world,
        };
        let recorded = self.sinks.iter_mut().try_for_each(|sink| {
            sink.record(&frame).map_err(|source| SimError::Sink { sink: sink.name().to_owned(), source })
        });
        self.t_text = t_text;
        recorded
    }

    /// Ends the run's outputs: evaluates the followers at the final state, finishes every
    /// sink (in order), then writes `summary.json` (last: its presence marks a complete
    /// run folder). Fails with [`SimError::NotEnded`] while the run is still going.
    pub fn finish(mut self) -> Result<RunReport, SimError> {
        let Some(outcome) = self.outcome.take() else {
            return Err(SimError::NotEnded { t_s: self.time_s() });
        };
        let summary = self.summary(&outcome);
        let final_followers = match self.coverage.as_mut() {
            Some(c) => c.evaluate(&self.network).is_ok().then_some(&*c),
            None => None,
        };
        let discovered_s = self.online.as_ref().map(|o| o.known.discovered_s());
        let end = RunEnd { summary: &summary, outcome: &outcome, final_followers, plans: &self.plans, discovered_s };
        let mut files = Vec::new();
        for sink in &mut self.sinks {
            let written =
                sink.finish(&end).map_err(|source| SimError::Sink { sink: sink.name().to_owned(), source })?;
            files.extend(written);
        }
        if let Some(dir) = &self.out_dir {
            let path = dir.join(names::SUMMARY_JSON);
            let mut text = serde_json::to_string_pretty(&summary).expect("summary serialises");
            text.push('\n');
            write_atomic(&path, text.as_bytes())?;
            files.push(path);
        }
        Ok(RunReport { summary, outcome, files })
    }

    /// `summary.json` for `outcome` at the current state.
    fn summary(&self, outcome: &Outcome) -> RunSummary {
        let cfg = &self.scenario.config;
        RunSummary {
            name: cfg.name.clone(),
            status: outcome.status(),
            reason: outcome.to_string(),
            sim_time_s: self.time_s(),
            steps: self.step,
            wall_time_s: self.busy.as_secs_f64(),
            seed: cfg.sim.seed,
            replans: self.plans.len() as u64 - 1,
            obstacles_discovered: self.online.as_ref().map(|o| o.known.count() as u64),
            obstacles_discovered_s: self.online.as_ref().map(|o| o.known.discovered_s().to_vec()),
            metrics: self.tally.summary(self.coverage.is_some()),
        }
    }

    /// The scenario as run (resolved; `planner.kind` names a caller's planner if one was given).
    pub fn scenario(&self) -> &LoadedScenario {
        &self.scenario
    }

    /// Which layers run.
    pub fn mode(&self) -> RunMode {
        self.mode
    }

    /// Simulated time t = steps · dt, seconds.
    pub fn time_s(&self) -> f64 {
        self.step as f64 * self.dt_s
    }

    /// Integration steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// The fixed step `sim.dt_s`, seconds.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The most steps the run takes (`sim.t_max_s / sim.dt_s`, rounded up).
    pub fn max_steps(&self) -> u64 {
        self.max_steps
    }

    /// Replaces the coverage law's world velocity commands (one finite velocity per follower,
    /// m/s) for the next step: a caller's own (e.g. learned) follower controller inside the
    /// scheme. Call it before every [`Simulation::step`] to keep control; a coverage update
    /// at the end of a step computes the law's commands again. The speed limit and the
    /// obstacle safety filter still apply. Errors: a leaders-only run, a wrong length, a
    /// non-finite velocity ([`SimError::Followers`]), an ended run; nothing changes then.
    pub fn set_follower_velocities(&mut self, velocities_world: &[Vec2]) -> Result<(), SimError> {
        self.refuse_if_ended()?;
        let c = self.coverage.as_mut().ok_or(SimError::Invalid(InvalidKey::new(
            "followers",
            "this run has no followers (a leaders-only run): there are no follower velocities to set",
        )))?;
        c.set_commands(velocities_world).map_err(SimError::Followers)
    }

    /// Adds external forces (one finite force per leader, world frame, N) to the leaders'
    /// forces for the next step only; the leaders' safety filter still applies. Errors: a
    /// wrong length or a non-finite force ([`SimError::Leaders`]), an ended run.
    pub fn set_leader_forces(&mut self, forces_n: &[Vec2]) -> Result<(), SimError> {
        self.refuse_if_ended()?;
        self.network.set_external_forces(forces_n).map_err(SimError::Leaders)
    }

    fn refuse_if_ended(&self) -> Result<(), SimError> {
        match &self.outcome {
            Some(outcome) => Err(SimError::Ended { status: outcome.status(), t_s: self.time_s() }),
            None => Ok(()),
        }
    }

    /// Every version of the reference so far, the initial plan first (one unless the run
    /// replans online, `planner.knowledge = "sensed"`).
    pub fn plans(&self) -> &[PlanVersion] {
        &self.plans
    }

    /// Planning online (`planner.knowledge = "sensed"`): the obstacles known so far.
    pub fn known_world(&self) -> Option<&KnownWorld> {
        self.online.as_ref().map(|o| &o.known)
    }

    /// The plan being followed: the planner's polyline, the spline knots and Γ(t) (see
    /// [`Simulation::plans`] for every version).
    pub fn planned(&self) -> &PlannedReference {
        &self.planned
    }

    /// Γ(t): the reference trajectory.
    pub fn trajectory(&self) -> &ReferenceTrajectory {
        &self.planned.trajectory
    }

    /// Γ(t), Γ̇(t), Γ̈(t), τ(t) now.
    pub fn reference(&self) -> ReferenceSample {
        self.clock.sample(&self.planned.trajectory, self.time_s())
    }

    /// The time limit of this run, seconds (`sim.t_max_s`, or what `"auto"` gave).
    pub fn t_max_s(&self) -> f64 {
        self.t_max_s
    }

    /// The world now.
    pub fn world(&self) -> &World {
        self.world.world()
    }

    /// The leader network (positions, velocities, monitor, stability limits).
    pub fn leaders(&self) -> &LeaderNetwork {
        &self.network
    }

    /// Leader positions x_k, world frame, metres (index k − 1 is leader k).
    pub fn leader_positions(&self) -> &[Vec2] {
        self.network.positions()
    }

    /// Leader velocities ẋ_k, world frame, m/s.
    pub fn leader_velocities(&self) -> &[Vec2] {
        self.network.velocities()
    }

    /// The ladder's meshes, head first, corners counter-clockwise (0-based leader indices).
    pub fn meshes(&self) -> &[Mesh] {
        self.network.meshes()
    }

    /// The follower controller (None in a leaders-only run).
    pub fn followers(&self) -> Option<&Coverage> {
        self.coverage.as_ref()
    }

    /// Follower positions p_i, world frame, metres (empty in a leaders-only run).
    pub fn follower_positions(&self) -> &[Vec2] {
        self.coverage.as_ref().map_or(&[], Coverage::positions_world)
    }

    /// The followers' held velocity commands, world frame, m/s (empty in a leaders-only run).
    pub fn follower_velocities(&self) -> &[Vec2] {
        self.coverage.as_ref().map_or(&[], Coverage::velocities_world)
    }

    /// Each follower's mesh (0 outside) and virtual coordinates (u, v), located in the
    /// current leader domain. Changes neither the commands nor the point-location memory.
    pub fn locate_followers(&mut self) -> Result<&[FollowerLocation], SimError> {
        match self.coverage.as_mut() {
            Some(c) => c.locate_all(&self.network).map_err(SimError::Followers),
            None => Ok(&[]),
        }
    }

    /// The metrics at the latest recorded time (t = 0 right after building).
    pub fn latest_metrics(&self) -> &MetricsRow {
        self.tally.last.as_ref().expect("t = 0 is recorded when the simulation is built")
    }

    /// How the run ended; None while it runs.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// True once the run has ended.
    pub fn is_finished(&self) -> bool {
        self.outcome.is_some()
    }

    /// Where the standard outputs go, if anywhere.
    pub fn output_dir(&self) -> Option<&Path> {
        self.out_dir.as_deref()
    }
}

fn to_steps(period_s: f64, dt_s: f64) -> u64 {
    ((period_s / dt_s).round() as u64).max(1)
}

/// The scenario key a leader error at start-up blames, when it is a property of the scenario
/// (a time step above the stability limit, a bad `[leaders]` value, a rejected initial state).
pub(crate) fn leader_start_key(e: &LeaderError) -> Option<InvalidKey> {
    match e {
        LeaderError::TimeStepTooLarge { .. } => Some(InvalidKey::new("sim.dt_s", e.to_string())),
        LeaderError::StabilityUndefined { .. } => Some(InvalidKey::new("leaders.mass_kg", e.to_string())),
        LeaderError::Config(k) => Some(k.clone().within("leaders")),
        // The rest ladder is convex: a folded initial mesh comes from the perturbation.
        LeaderError::NonConvexMesh { .. } => {
            Some(InvalidKey::new("leaders.init_perturbation_m", format!("initial state rejected: {e}")))
        }
        _ => None,
    }
}

fn leader_error(e: LeaderError) -> SimError {
    match leader_start_key(&e) {
        Some(key) => SimError::Invalid(key),
        None => SimError::Leaders(e),
    }
}

fn follower_error(e: FollowerError) -> SimError {
    match e {
        FollowerError::Config(k) => SimError::Invalid(k.within("followers")),
        other => SimError::Followers(other),
    }
}
