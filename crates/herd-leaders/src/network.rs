//! The leader network: state, integrators, monitors and the [`LeaderDomain`] seam.

use crate::barrier::BarrierFilter;
use crate::config::{IntegratorKind, LeadersConfig, ObstacleResponse};
use crate::error::LeaderError;
use crate::forces::{HeadReference, LocalView, NeighbourState, leader_force, sense_obstacles};
use crate::monitor::NetworkMonitor;
use crate::stability::StabilityLimits;
use crate::topology::Ladder;
use herd_core::domain::ladder_rest_positions;
use herd_core::geom::{min_corner_cross, signed_area};
use herd_core::{LeaderDomain, Mesh, Pose2, ReferenceSample, Vec2, World};

/// Reused buffers: nothing is allocated per step.
#[derive(Clone, Debug)]
struct Workspace {
    force: Vec<Vec2>,
    /// A caller's extra force on every leader for the next step ([`LeaderNetwork::set_external_forces`]).
    external: Vec<Vec2>,
    /// Whether `external` holds anything for the next step.
    has_external: bool,
    /// Per leader, the nearest sensed obstacle distance at the start of the step (+∞ for
    /// none), from the force evaluation's sensing; the safety filter's first test.
    nearest_m: Vec<f64>,
    neighbours: Vec<NeighbourState>,
    x0: Vec<Vec2>,
    v0: Vec<Vec2>,
    xs: Vec<Vec2>,
    vs: Vec<Vec2>,
    sum_x: Vec<Vec2>,
    sum_v: Vec<Vec2>,
}

impl Workspace {
    /// Adds the caller's external forces, if any, to `force`.
    fn add_external(&mut self) {
        if self.has_external {
            self.force.iter_mut().zip(&self.external).for_each(|(f, e)| *f += e);
        }
    }

    fn new(m: usize, max_degree: usize, integrator: IntegratorKind) -> Self {
        let rk = if integrator == IntegratorKind::Rk4 { m } else { 0 };
        let z = |n: usize| vec![Vec2::zeros(); n];
        Self {
            force: z(m),
            external: z(m),
            has_external: false,
            nearest_m: vec![f64::INFINITY; m],
            neighbours: Vec::with_capacity(max_degree),
            x0: z(rk),
            v0: z(rk),
            xs: z(rk),
            vs: z(rk),
            sum_x: z(rk),
            sum_v: z(rk),
        }
    }
}

/// M leaders joined as a mass-spring-damper ladder (the paper's Section 2).
#[derive(Clone, Debug)]
pub struct LeaderNetwork {
    config: LeadersConfig,
    ladder: Ladder,
    limits: StabilityLimits,
    x: Vec<Vec2>,
    v: Vec<Vec2>,
    work: Workspace,
    monitor: NetworkMonitor,
}

impl LeaderNetwork {
    /// The ladder at rest around `start` (head centre at `start.position`, travel direction
    /// `start.heading_rad`, MATH.md §1), each leader offset by a random vector uniform in the
    /// disk of radius `cfg.init_perturbation_m` drawn from `rng`, at zero velocity.
    ///
    /// Fails on an invalid config, a non-finite pose, or an initial mesh that is not strictly
    /// convex counter-clockwise (possible with a large perturbation).
    pub fn new(cfg: &LeadersConfig, start: Pose2, rng: &mut impl rand::Rng) -> Result<Self, LeaderError> {
        cfg.validate()?;
        let (c, h) = (start.position, start.heading_rad);
        if !(c.x.is_finite() && c.y.is_finite() && h.is_finite()) {
            return Err(LeaderError::NonFiniteStart { x: c.x, y: c.y, heading_rad: h });
        }
        let mut x = ladder_rest_positions(cfg.count, c, h, cfg.spacing_m);
        if cfg.init_perturbation_m > 0.0 {
            for xk in &mut x {
                let r = cfg.init_perturbation_m * rng.random::<f64>().sqrt();
                let theta = std::f64::consts::TAU * rng.random::<f64>();
                *xk += r * Vec2::new(theta.cos(), theta.sin());
            }
        }
        let v = vec![Vec2::zeros(); cfg.count];
        Self::from_state(cfg, &x, &v)
    }

    /// A network in a given state (positions and velocities, 0-based leader order).
    /// Fails unless every mesh is strictly convex counter-clockwise and the state is finite.
    pub fn from_state(cfg: &LeadersConfig, positions: &[Vec2], velocities: &[Vec2]) -> Result<Self, LeaderError> {
        cfg.validate()?;
        for (what, s) in [("positions", positions), ("velocities", velocities)] {
            if s.len() != cfg.count {
                return Err(LeaderError::WrongLength { what, expected: cfg.count, got: s.len() });
            }
        }
        let ladder = Ladder::new(cfg.count, cfg.spacing_m)?;
        let mut monitor = NetworkMonitor::new(&ladder);
        monitor.update(&ladder, positions, velocities, None, cfg);
        if let Some((leader, what)) = monitor.non_finite() {
            return Err(LeaderError::NonFiniteState { leader, what, steps: 0 });
        }
        for m in ladder.meshes() {
            let quad = m.corners.map(|k| positions[k]);
            let (cross, area) = (min_corner_cross(&quad), signed_area(&quad));
            if !(cross > 0.0 && area > 0.0) {
                return Err(LeaderError::NonConvexMesh {
                    mesh: m.number,
                    corners: m.corners.map(|k| k + 1),
                    min_corner_cross: cross,
                    signed_area: area,
                });
            }
        }
        let limits = StabilityLimits::compute(&ladder, cfg);
        let work = Workspace::new(cfg.count, ladder.max_degree(), cfg.integrator);
        Ok(Self { config: *cfg, ladder, limits, x: positions.to_vec(), v: velocities.to_vec(), work, monitor })
    }

    /// The configuration this network was built from.
    pub fn config(&self) -> &LeadersConfig {
        &self.config
    }

    /// The topology.
    pub fn ladder(&self) -> &Ladder {
        &self.ladder
    }

    /// Number of leaders M.
    pub fn leader_count(&self) -> usize {
        self.x.len()
    }

    /// Positions x_k, world frame (0-based).
    pub fn positions(&self) -> &[Vec2] {
        &self.x
    }

    /// Velocities ẋ_k, world frame.
    pub fn velocities(&self) -> &[Vec2] {
        &self.v
    }

    /// Head centre `c_x = (x1 + x2)/2`.
    pub fn head_center(&self) -> Vec2 {
        0.5 * (self.x[0] + self.x[1])
    }

    /// The monitors, as of the last step (or construction).
    pub fn monitor(&self) -> &NetworkMonitor {
        &self.monitor
    }

    /// λ_max of the linearised operators and the limits of both integrators.
    pub fn stability_limits(&self) -> &StabilityLimits {
        &self.limits
    }

    /// The largest stable `dt_s` of the configured integrator, seconds (see
    /// [`crate::stability`] for the derivation; 0.0391 s for the defaults).
    pub fn stability_limit_s(&self) -> f64 {
        self.limits.limit_s(self.config.integrator)
    }

    /// Fails unless `0 < dt_s ≤` [`Self::stability_limit_s`] and, with
    /// `obstacle_response = "barrier"`, `barrier_rate · dt_s ≤ 1` (the safety filter's
    /// discrete condition, MATH.md §2.6a): that one is a [`LeaderError::Config`] naming
    /// `barrier_rate`, whose message names `sim.dt_s` too.
    pub fn check_time_step(&self, dt_s: f64) -> Result<(), LeaderError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(LeaderError::InvalidTimeStep { dt_s });
        }
        let limit_s = self.stability_limit_s();
        if !(limit_s.is_finite() && limit_s > 0.0) {
            return Err(LeaderError::StabilityUndefined { limit_s });
        }
        if dt_s > limit_s {
            return Err(LeaderError::TimeStepTooLarge { dt_s, limit_s });
        }
        self.config.check_barrier_time_step(dt_s)?;
        Ok(())
    }

    /// Overwrites one leader's state (for tests and drivers); monitors refresh at the next
    /// step.
    pub fn set_leader_state(&mut self, index: usize, position: Vec2, velocity: Vec2) -> Result<(), LeaderError> {
        let count = self.x.len();
        if index >= count {
            return Err(LeaderError::LeaderIndex { index, count });
        }
        self.x[index] = position;
        self.v[index] = velocity;
        Ok(())
    }

    /// Spring potential `Σ_edges (κ/2)(‖x_k − x_l‖ − l_kl)²`, joules.
    pub fn spring_energy_j(&self) -> f64 {
        let k = self.config.stiffness;
        self.ladder
            .edges()
            .iter()
            .map(|e| {
                let s = (self.x[e.a] - self.x[e.b]).norm() - e.spring.rest_length_m;
                0.5 * k * s * s
            })
            .sum()
    }

    /// Kinetic energy `Σ (m/2)‖ẋ_k‖²`, joules.
    pub fn kinetic_energy_j(&self) -> f64 {
        0.5 * self.config.mass_kg * self.v.iter().map(|v| v.norm_squared()).sum::<f64>()
    }

    /// Total mechanical energy (spring + kinetic), joules, in physical units. The paper's
    /// Lyapunov function `V = ½ 1ᵀℰ + ½‖ẋ‖²` with `ℰ_k = Σ_{l∈N_k} κ/(2m)(…)²` equals this
    /// divided by m (each edge appears in two ℰ_k); see [`Self::paper_lyapunov_v`].
    pub fn energy_j(&self) -> f64 {
        self.spring_energy_j() + self.kinetic_energy_j()
    }

    /// The paper's V (Proposition 1), `energy_j() / m`, in m²/s².
    pub fn paper_lyapunov_v(&self) -> f64 {
        self.energy_j() / self.config.mass_kg
    }

    /// The force on every leader at the current state (what [`Self::step`] uses first),
    /// each from its own [`LocalView`].
    pub fn compute_forces(&mut self, reference: &ReferenceSample, world: &World) -> &[Vec2] {
        let head = head_reference(reference, 0.0);
        let env = ForceEnvironment { ladder: &self.ladder, params: &self.config, head: &head, world };
        let w = &mut self.work;
        evaluate_forces(&env, &self.x, &self.v, &mut w.neighbours, &mut w.force, Some(&mut w.nearest_m));
        w.add_external();
        &self.work.force
    }

    /// Adds `forces_n` (one finite force per leader, world frame, newtons) to the forces of
    /// the next [`Self::step`] only: a caller's own control input (e.g. a learned policy) on
    /// top of the paper's forces. The safety filter still applies to the resulting velocity.
    /// On an error nothing changes.
    pub fn set_external_forces(&mut self, forces_n: &[Vec2]) -> Result<(), LeaderError> {
        if forces_n.len() != self.x.len() {
            return Err(LeaderError::WrongLength { what: "forces", expected: self.x.len(), got: forces_n.len() });
        }
        if let Some(leader) = forces_n.iter().position(|f| !(f.x.is_finite() && f.y.is_finite())) {
            return Err(LeaderError::NonFiniteInput { leader, what: "external force" });
        }
        self.work.external.copy_from_slice(forces_n);
        self.work.has_external = true;
        Ok(())
    }

    /// Advances the network by `dt_s` with the configured integrator (and, with
    /// `obstacle_response = "barrier"`, the safety filter of [`crate::barrier`] on every
    /// leader's velocity before its position update), then refreshes the monitors.
    /// Allocates nothing.
    ///
    /// Errors (state untouched): a `dt_s` that is not positive or above the stability limit,
    /// a non-finite reference, or a state that was already non-finite. If this step makes the
    /// state non-finite, the state is advanced, the monitor flags it and the step returns
    /// [`LeaderError::NonFiniteState`].
    pub fn step(&mut self, reference: &ReferenceSample, world: &World, dt_s: f64) -> Result<(), LeaderError> {
        self.check_time_step(dt_s)?;
        check_reference(reference)?;
        if let Some((leader, what)) = self.monitor.non_finite() {
            return Err(LeaderError::NonFiniteState { leader, what, steps: self.monitor.steps() });
        }
        let filtered = match self.config.integrator {
            IntegratorKind::SemiImplicitEuler => self.semi_implicit_euler(reference, world, dt_s),
            IntegratorKind::Rk4 => self.rk4(reference, world, dt_s),
        };
        self.work.has_external = false;
        self.monitor.count_step();
        self.monitor.record_barrier(filtered);
        self.monitor.update(&self.ladder, &self.x, &self.v, Some(world), &self.config);
        if let Some((leader, what)) = self.monitor.non_finite() {
            return Err(LeaderError::NonFiniteState { leader, what, steps: self.monitor.steps() });
        }
        Ok(())
    }

    /// `v ← v + h F/m`, the safety filter on v (with `"barrier"`), `x ← x + h v`. Returns the
    /// number of leaders whose velocity the filter changed.
    fn semi_implicit_euler(&mut self, reference: &ReferenceSample, world: &World, h: f64) -> usize {
        self.compute_forces(reference, world);
        let inv_m = 1.0 / self.config.mass_kg;
        let barrier = (self.config.obstacle_response == ObstacleResponse::Barrier)
            .then(|| BarrierFilter::new(world, &self.config, h));
        let mut filtered = 0;
        let w = &self.work;
        for k in 0..self.x.len() {
            self.v[k] += h * inv_m * w.force[k];
            if let Some(filter) = &barrier
                && let Some(safe) = filter.apply(self.x[k], self.v[k], w.nearest_m[k])
            {
                self.v[k] = safe;
                filtered += 1;
            }
            self.x[k] += h * self.v[k];
        }
        filtered
    }

    /// Classical RK4; within the step the reference is extrapolated to second order from the
    /// sample (`Γ + cΓ̇ + c²Γ̈/2`, `Γ̇ + cΓ̈`, Γ̈ and τ held).
    ///
    /// With `"barrier"`, the safety filter runs at the start position x0 on the final
    /// velocity v, and checks the step's mean velocity `(x − x0)/h`; for a leader where either
    /// fails, `v ← filter(v)` and `x ← x0 + h v` (a first-order step, which the filter's proof
    /// covers). Every other leader keeps RK4's x and v, so away from obstacles RK4's accuracy
    /// is unchanged. Returns the number of leaders so filtered.
    fn rk4(&mut self, reference: &ReferenceSample, world: &World, h: f64) -> usize {
        let inv_m = 1.0 / self.config.mass_kg;
        let w = &mut self.work;
        w.x0.copy_from_slice(&self.x);
        w.v0.copy_from_slice(&self.v);
        w.xs.copy_from_slice(&self.x);
        w.vs.copy_from_slice(&self.v);
        w.sum_x.iter_mut().for_each(|s| *s = Vec2::zeros());
        w.sum_v.iter_mut().for_each(|s| *s = Vec2::zeros());
        const STAGES: [(f64, f64, f64); 4] = [(0.0, 1.0, 0.5), (0.5, 2.0, 0.5), (0.5, 2.0, 1.0), (1.0, 1.0, 0.0)];
        for (offset, weight, next) in STAGES {
            let head = head_reference(reference, offset * h);
            let env = ForceEnvironment { ladder: &self.ladder, params: &self.config, head: &head, world };
            // The first stage is at x0: its sensing is the filter's first test.
            let nearest = (offset == 0.0).then_some(&mut w.nearest_m[..]);
            evaluate_forces(&env, &w.xs, &w.vs, &mut w.neighbours, &mut w.force, nearest);
            w.add_external();
            for k in 0..w.xs.len() {
                let a = inv_m * w.force[k];
                w.sum_x[k] += weight * w.vs[k];
                w.sum_v[k] += weight * a;
                // Next stage state from this stage's derivative (kx = vs, kv = a).
                w.xs[k] = w.x0[k] + next * h * w.vs[k];
                w.vs[k] = w.v0[k] + next * h * a;
            }
        }
        let barrier = (self.config.obstacle_response == ObstacleResponse::Barrier)
            .then(|| BarrierFilter::new(world, &self.config, h));
        let mut filtered = 0;
        for k in 0..self.x.len() {
            self.x[k] = w.x0[k] + h / 6.0 * w.sum_x[k];
            self.v[k] = w.v0[k] + h / 6.0 * w.sum_v[k];
            if let Some(filter) = &barrier {
                let (x0, nearest) = (w.x0[k], w.nearest_m[k]);
                let safe_v = filter.apply(x0, self.v[k], nearest);
                let mean_v = w.sum_x[k] / 6.0;
                if safe_v.is_some() || filter.apply(x0, mean_v, nearest).is_some() {
                    self.v[k] = safe_v.unwrap_or(self.v[k]);
                    self.x[k] = x0 + h * self.v[k];
                    filtered += 1;
                }
            }
        }
        filtered
    }
}

fn check_reference(r: &ReferenceSample) -> Result<(), LeaderError> {
    let fields =
        [("position", r.position), ("velocity", r.velocity), ("acceleration", r.acceleration), ("tangent", r.tangent)];
    for (what, v) in fields {
        if !(v.x.is_finite() && v.y.is_finite()) {
            return Err(LeaderError::NonFiniteReference { t_s: r.t_s, what });
        }
    }
    Ok(())
}

/// The reference as the head sees it `offset_s` after the sample (second-order Taylor).
fn head_reference(r: &ReferenceSample, offset_s: f64) -> HeadReference {
    HeadReference {
        partner: 1,
        position: r.position + offset_s * r.velocity + 0.5 * offset_s * offset_s * r.acceleration,
        velocity: r.velocity + offset_s * r.acceleration,
        acceleration: r.acceleration,
        tangent: r.tangent,
    }
}

/// What the forces of one evaluation read besides the state: the ladder, the parameters, the
/// head's reference and the world.
#[derive(Clone, Copy)]
struct ForceEnvironment<'a> {
    ladder: &'a Ladder,
    params: &'a LeadersConfig,
    head: &'a HeadReference,
    world: &'a World,
}

/// Every leader's force from its own local view: its neighbours' states are gathered from
/// the graph's neighbour list, its sensing from its own position, the reference only for
/// leaders 1 and 2.
/// With `nearest_m`, also stores each leader's nearest sensed obstacle distance.
fn evaluate_forces(
    env: &ForceEnvironment<'_>,
    x: &[Vec2],
    v: &[Vec2],
    neighbours: &mut Vec<NeighbourState>,
    out: &mut [Vec2],
    mut nearest_m: Option<&mut [f64]>,
) {
    let ForceEnvironment { ladder, params, head, world } = *env;
    for k in 0..x.len() {
        neighbours.clear();
        for a in ladder.neighbours(k) {
            neighbours.push(NeighbourState {
                index: a.leader,
                position: x[a.leader],
                velocity: v[a.leader],
                rest_length_m: a.rest_length_m,
            });
        }
        let head = (k < 2).then(|| HeadReference { partner: 1 - k, ..*head });
        let sensed = sense_obstacles(x[k], world, params);
        if let Some(nearest) = nearest_m.as_deref_mut() {
            nearest[k] = sensed.min_distance_m;
        }
        let view = LocalView {
            index: k,
            position: x[k],
            velocity: v[k],
            neighbours,
            sensing_force: sensed.force,
            head,
            params,
        };
        out[k] = leader_force(&view);
    }
}

impl LeaderDomain for LeaderNetwork {
    fn positions_world(&self) -> &[Vec2] {
        &self.x
    }
    fn velocities_world(&self) -> &[Vec2] {
        &self.v
    }
    fn meshes(&self) -> &[Mesh] {
        self.ladder.meshes()
    }
    fn spacing_m(&self) -> f64 {
        self.ladder.spacing_m()
    }
}
