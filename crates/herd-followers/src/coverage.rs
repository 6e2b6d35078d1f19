//! The stateful follower controller that the integration crate drives.

use crate::config::{FollowersConfig, InitKind, MAX_FOLLOWERS};
use crate::density::Density;
use crate::error::FollowerError;
use crate::ids::{MaybeMesh, MeshIndex};
use crate::laws::{CoverageLaw, LawOutcome, LawRegistry, built_in, check_law_name};
use crate::location::DomainMaps;
use crate::model::{FollowerModel, built_in_model};
use crate::parallel::min_split;
use crate::safety::{AdvanceReport, Barrier, LeaderBodies, PairClearance, PairParams, SafetyFilter};
use crate::voronoi::VoronoiCells;
use herd_core::error::Short;
use herd_core::{InvalidKey, LeaderDomain, SafetyConfig, Vec2, World};
use rand::Rng;
use rayon::prelude::*;

/// Generators are clipped this fraction of ℓ inside the open rectangle.
pub const CLIP_MARGIN_FRACTION: f64 = 1e-9;
/// Followers per rayon task of the per-follower loops (from [`crate::PARALLEL_MIN_GENERATORS`] on).
const PAR_LEN: usize = 1024;

/// One follower as the recorder sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowerLocation {
    /// Mesh number 1..=M/2−1 holding the follower, or 0 when it is outside the domain.
    pub mesh: usize,
    /// Mesh number (1-based) whose map gave `p_virtual` (the nearest mesh when outside).
    pub map_mesh: usize,
    /// Virtual coordinates (u, v) by that map, not clipped.
    pub p_virtual: Vec2,
}

/// Metrics of one evaluation, all in the virtual rectangle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CoverageMetrics {
    /// E_c = Σ ‖C̃_i − p̃_i‖ (p̃_i unclipped).
    pub e_c: f64,
    /// Σ ‖C̃_i − p̃_i‖².
    pub e_c_squared: f64,
    /// Followers outside the physical domain.
    pub outside: usize,
    /// Largest tangential jump of the piecewise homography across a rung (m in Q̃).
    pub max_rung_jump_m: f64,
    /// Generator moves needed to separate coincident followers.
    pub separated: usize,
}

/// What one [`Coverage::update`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// Metrics at the state the commands were computed for.
    pub metrics: CoverageMetrics,
    /// `tvd-c` diagnostics.
    pub law: LawOutcome,
    /// Followers whose command the motion model limited (the single integrator: saturated
    /// world speed).
    pub saturated: usize,
}

/// Follower coverage of the leaders' domain (MATH.md §4–§6).
///
/// Per coverage period: [`Coverage::update`] at the current leader state computes the desired
/// world velocities with its [`CoverageLaw`] and hands them to its [`FollowerModel`], which
/// holds the commands; [`Coverage::advance`] filters them against the obstacles each follower
/// senses ([`crate::safety`]) and moves the followers with the result (the built-in
/// [`crate::SingleIntegrator`]: explicit Euler) for any number of smaller steps.
/// [`Coverage::locate_all`] and [`Coverage::evaluate`] are for recording and change neither
/// commands nor the mesh-hysteresis state.
#[derive(Debug)]
pub struct Coverage {
    law: Box<dyn CoverageLaw>,
    model: Box<dyn FollowerModel>,
    gain: f64,
    density: Density,
    maps: DomainMaps,
    positions: Vec<Vec2>,
    /// The held commands (the law's, through the model's `command`, or `set_commands`).
    velocities: Vec<Vec2>,
    /// The velocities of the last advance: the held commands after the safety filter and the
    /// model's `advance`.
    applied: Vec<Vec2>,
    safety: SafetyFilter,
    /// The law's world velocities before the model's `command` (reused buffer).
    desired: Vec<Vec2>,
    mesh_state: Vec<MaybeMesh>,
    scratch_state: Vec<MaybeMesh>,
    locations: Vec<FollowerLocation>,
    p_virtual: Vec<Vec2>,
    offsets: Vec<Vec2>,
    generators: Vec<Vec2>,
    v_virtual: Vec<Vec2>,
    cells: VoronoiCells,
    report: StepReport,
    evaluation: CoverageMetrics,
    /// `followers.radius_m`.
    radius_m: f64,
    /// `followers.min_clearance_m` (the body's clearance from obstacles).
    body_clearance_m: f64,
}

impl Coverage {
    /// Validates `cfg` and places `cfg.count` followers in `domain`: uniform random in Q̃ (from
    /// `rng`), a grid in Q̃, or the explicit world positions, mapped to the world; with
    /// `radius_m > 0` no two bodies overlap (random placement redraws a follower that would,
    /// an overlapping grid or list is an error naming `count` or `positions`). The law is the
    /// built-in one `cfg.law` names; the motion model the one `cfg.model` names
    /// ([`built_in_model`], a unicycle starting along heading 0).
    pub fn new<R: Rng + ?Sized>(
        cfg: &FollowersConfig,
        domain: &dyn LeaderDomain,
        rng: &mut R,
    ) -> Result<Self, FollowerError> {
        cfg.validate()?;
        let (law, model) = built_in_parts(cfg)?;
        Self::place(cfg, domain, rng, law, model)
    }

    /// Like [`Coverage::new`] with a caller-supplied law and motion model (`cfg.law` and
    /// `cfg.max_speed_mps` are then not used; every other value is validated).
    pub fn with_parts<R: Rng + ?Sized>(
        cfg: &FollowersConfig,
        domain: &dyn LeaderDomain,
        rng: &mut R,
        law: Box<dyn CoverageLaw>,
        model: Box<dyn FollowerModel>,
    ) -> Result<Self, FollowerError> {
        cfg.validate_parameters()?;
        Self::place(cfg, domain, rng, law, model)
    }

    /// [`Self::with_parts`] after validation.
    fn place<R: Rng + ?Sized>(
        cfg: &FollowersConfig,
        domain: &dyn LeaderDomain,
        rng: &mut R,
        law: Box<dyn CoverageLaw>,
        model: Box<dyn FollowerModel>,
    ) -> Result<Self, FollowerError> {
        let mut maps = DomainMaps::new(cfg.transform);
        maps.rebuild(domain)?;
        let rect = maps.rect();
        let n = cfg.count;
        let mut virt = Vec::with_capacity(n);
        let positions: Vec<Vec2> = match cfg.init {
            InitKind::Explicit => {
                let pts = cfg.positions.as_deref().unwrap_or_default();
                pts.iter().map(|p| Vec2::new(p[0], p[1])).collect()
            }
            InitKind::RandomInDomain if cfg.radius_m > 0.0 => random_apart(cfg, domain, &maps, rng, &mut virt)?,
            InitKind::RandomInDomain => {
                for _ in 0..n {
                    let u = rng.random::<f64>() * rect.width;
                    let v = rng.random::<f64>() * rect.height;
                    virt.push(Vec2::new(u, v));
                }
                virt.iter().map(|&p| maps.to_world(maps.mesh_of_u(p.x), p).unwrap_or(p)).collect()
            }
            InitKind::Grid => {
                virt.extend(grid_points(n, rect.width, rect.height));
                virt.iter().map(|&p| maps.to_world(maps.mesh_of_u(p.x), p).unwrap_or(p)).collect()
            }
        };
        if cfg.radius_m > 0.0 {
            check_apart(cfg, &positions)?;
        }
        let mut me = Self::with_maps(cfg, maps, positions, law, model)?;
        if !virt.is_empty() {
            for (s, p) in me.mesh_state.iter_mut().zip(&virt) {
                *s = MaybeMesh::some(MeshIndex::new(me.maps.mesh_of_u(p.x)));
            }
        }
        Ok(me)
    }

    /// Like [`Coverage::new`] with explicit world positions (`cfg.init` and `cfg.count` are
    /// ignored; `cfg` is otherwise validated).
    pub fn from_world_positions(
        cfg: &FollowersConfig,
        domain: &dyn LeaderDomain,
        positions: Vec<Vec2>,
    ) -> Result<Self, FollowerError> {
        let (law, model) = built_in_parts(cfg)?;
        Self::from_world_positions_with_parts(cfg, domain, positions, law, model)
    }

    /// Like [`Coverage::from_world_positions`] with a caller-supplied law and motion model
    /// (`cfg.law` and `cfg.max_speed_mps` are then not used).
    pub fn from_world_positions_with_parts(
        cfg: &FollowersConfig,
        domain: &dyn LeaderDomain,
        positions: Vec<Vec2>,
        law: Box<dyn CoverageLaw>,
        model: Box<dyn FollowerModel>,
    ) -> Result<Self, FollowerError> {
        let cfg = FollowersConfig {
            count: positions.len().clamp(1, MAX_FOLLOWERS),
            init: InitKind::RandomInDomain,
            positions: None,
            ..cfg.clone()
        };
        cfg.validate_parameters()?;
        if positions.is_empty() || positions.len() > MAX_FOLLOWERS {
            return Err(FollowerError::PositionCount { given: positions.len(), expected: cfg.count });
        }
        let mut maps = DomainMaps::new(cfg.transform);
        maps.rebuild(domain)?;
        Self::with_maps(&cfg, maps, positions, law, model)
    }

    fn with_maps(
        cfg: &FollowersConfig,
        maps: DomainMaps,
        positions: Vec<Vec2>,
        law: Box<dyn CoverageLaw>,
        mut model: Box<dyn FollowerModel>,
    ) -> Result<Self, FollowerError> {
        let n = positions.len();
        check_finite(&positions)?;
        model.init(&positions)?;
        let barrier = Barrier {
            min_clearance_m: body_clearance(cfg.min_clearance_m, cfg.radius_m, model.body_offset_m()),
            ..Barrier::from_config(cfg)
        };
        check_barrier(&barrier, cfg.radius_m)?;
        let mut me = Self {
            law,
            model,
            gain: cfg.gain,
            density: Density::from_config(&cfg.density),
            maps,
            safety: SafetyFilter::new(barrier, n),
            positions,
            velocities: vec![Vec2::zeros(); n],
            applied: vec![Vec2::zeros(); n],
            desired: vec![Vec2::zeros(); n],
            mesh_state: vec![MaybeMesh::NONE; n],
            scratch_state: vec![MaybeMesh::NONE; n],
            locations: Vec::with_capacity(n),
            p_virtual: Vec::with_capacity(n),
            offsets: Vec::with_capacity(n),
            generators: Vec::with_capacity(n),
            v_virtual: vec![Vec2::zeros(); n],
            cells: VoronoiCells::new(),
            report: StepReport::default(),
            evaluation: CoverageMetrics::default(),
            radius_m: cfg.radius_m,
            body_clearance_m: cfg.min_clearance_m,
        };
        let mut state = std::mem::take(&mut me.mesh_state);
        me.locate_into(&mut state);
        me.mesh_state = state;
        Ok(me)
    }

    /// The name of the coverage law in use.
    pub fn law_name(&self) -> &str {
        self.law.name()
    }

    /// The name of the motion model in use.
    pub fn model_name(&self) -> &str {
        self.model.name()
    }

    /// Replaces the held world velocity commands until the next [`Coverage::update`]: the
    /// motion model's `command` applies to them as to the law's (the single integrator's speed
    /// limit). `velocities_world` must hold one finite velocity per follower; on an error the
    /// held commands are unchanged.
    pub fn set_commands(&mut self, velocities_world: &[Vec2]) -> Result<(), FollowerError> {
        if velocities_world.len() != self.positions.len() {
            return Err(FollowerError::CommandCount { given: velocities_world.len(), expected: self.positions.len() });
        }
        if let Some(index) = velocities_world.iter().position(|v| !(v.x.is_finite() && v.y.is_finite())) {
            let v = velocities_world[index];
            return Err(FollowerError::NonFiniteCommand { index, vx: v.x, vy: v.y });
        }
        self.model.command(&self.positions, velocities_world, &mut self.velocities);
        self.safety.commands_changed(&self.velocities);
        Ok(())
    }

    /// Replaces the density (e.g. a custom quadrature order).
    pub fn set_density(&mut self, density: Density) {
        self.density = density;
    }

    /// Number of followers N.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Always false (N ≥ 1).
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Follower positions, world frame.
    pub fn positions_world(&self) -> &[Vec2] {
        &self.positions
    }

    /// The held velocity commands, world frame (zero before the first update): the law's (or
    /// [`Coverage::set_commands`]'), through the motion model's `command`, before the safety
    /// filter. [`Coverage::advance`] does not change them.
    pub fn velocities_world(&self) -> &[Vec2] {
        &self.velocities
    }

    /// The velocities the followers moved with in the last [`Coverage::advance`], world frame
    /// (zero before the first): the held commands after the safety filter (and whatever the
    /// motion model's `advance` made of them). Equal to [`Coverage::velocities_world`] for
    /// every follower the filter left alone.
    pub fn applied_velocities_world(&self) -> &[Vec2] {
        &self.applied
    }

    /// The report of the last [`Coverage::advance`] (filtered, stopped and checked followers).
    pub fn last_advance(&self) -> &AdvanceReport {
        self.safety.report()
    }

    /// The smallest distance from a follower to an obstacle of the world of the last
    /// [`Coverage::advance`], metres (0 inside one; +∞ without obstacles or before the first
    /// advance), exact. Costs one pass over the followers plus exact distances for the few
    /// whose filter bound does not rule them out: meant for recording, not for every step.
    pub fn min_obstacle_distance_m(&self) -> f64 {
        self.safety.min_distance_m(&self.positions)
    }

    /// The obstacle filter's parameters (from `[followers]`; `min_clearance_m` there is the
    /// centre's: `followers.min_clearance_m` plus the radius, the model's body offset and,
    /// with `safety.mode = "barrier"`, at least `safety.margin_m` of gap).
    pub fn barrier(&self) -> &Barrier {
        self.safety.barrier()
    }

    /// Turns the robot–robot filter on or off from `[safety]` (validated; the key is relative
    /// to `[safety]`). On: every [`Self::advance_among`] filters every follower against
    /// obstacles, followers and leaders (radius `followers.radius_m` plus the model's body
    /// offset, gap `margin_m`, barrier γ), and the obstacle clearance of the body becomes
    /// `max(followers.min_clearance_m, margin_m)`. Off (`mode = "none"`): the obstacle
    /// filter of [`Self::advance`] as before. Resets the filter's state.
    pub fn set_safety(&mut self, safety: &SafetyConfig) -> Result<(), FollowerError> {
        safety.validate().map_err(FollowerError::Safety)?;
        let offset = self.model.body_offset_m();
        let n = self.positions.len();
        let mut barrier = *self.safety.barrier();
        if safety.is_barrier() {
            let gap = self.body_clearance_m.max(safety.margin_m);
            barrier.min_clearance_m = body_clearance(gap, self.radius_m, offset);
            check_barrier(&barrier, self.radius_m)?;
            let params =
                PairParams { radius_m: self.radius_m + offset, margin_m: safety.margin_m, gamma: safety.gamma };
            self.safety = SafetyFilter::with_pairs(barrier, n, params);
        } else {
            barrier.min_clearance_m = body_clearance(self.body_clearance_m, self.radius_m, offset);
            self.safety = SafetyFilter::new(barrier, n);
        }
        Ok(())
    }

    /// The exact smallest clearances now, m: over follower pairs (centre distance − 2r) and
    /// between followers and the leaders at `leader_positions_world` of radius
    /// `leader_radius_m` (− r − r_L); +∞ without such pairs. r is the pair filter's radius
    /// (`radius_m` plus the model's body offset) when it is on, else `radius_m`. O(N) with a
    /// bucket grid (see [`crate::safety::pairs`]); for recording.
    pub fn pair_clearance(&mut self, leader_positions_world: &[Vec2], leader_radius_m: f64) -> PairClearance {
        let r = self.radius_m + self.model.body_offset_m();
        self.safety.pair_clearance(&self.positions, leader_positions_world, leader_radius_m, r)
    }

    /// `followers.radius_m`, m.
    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    /// Each follower's heading θ, rad in (−π, π], for a model with headings (the
    /// [`crate::Unicycle`]); `None` for the single integrator.
    pub fn headings_rad(&self) -> Option<&[f64]> {
        self.model.headings_rad()
    }

    /// Each follower's angular velocity ω over the last advance, rad/s (unicycle), or `None`.
    pub fn angular_velocities_radps(&self) -> Option<&[f64]> {
        self.model.angular_velocities_radps()
    }

    /// Each follower's body centre, world frame, m, when the controlled point
    /// ([`Self::positions_world`]) is not the centre (unicycle: `p − l e(θ)`), or `None`.
    pub fn body_centres_world(&self) -> Option<&[Vec2]> {
        self.model.body_centres_world()
    }

    /// The maps of the last update / evaluation.
    pub fn maps(&self) -> &DomainMaps {
        &self.maps
    }

    /// The Voronoi data of the last update or evaluation (cells in Q̃, centroids, ∂C/∂p).
    pub fn cells(&self) -> &VoronoiCells {
        &self.cells
    }

    /// The clipped Voronoi cell of follower `i` in Q̃ from the last update or evaluation.
    pub fn cell_virtual(&self, i: usize) -> &[Vec2] {
        self.cells.cell(i)
    }

    /// The report of the last [`Coverage::update`].
    pub fn last_report(&self) -> &StepReport {
        &self.report
    }

    /// The locations of the last update, [`Coverage::locate_all`] or [`Coverage::evaluate`].
    pub fn locations(&self) -> &[FollowerLocation] {
        &self.locations
    }

    /// One coverage step at the current state: locate, map, cells, centroids, ∂C/∂p, law, map
    /// back. The world velocity commands are held until the next update.
    pub fn update(&mut self, domain: &dyn LeaderDomain) -> Result<&StepReport, FollowerError> {
        self.maps.rebuild(domain)?;
        check_finite(&self.positions)?;
        let mut state = std::mem::take(&mut self.mesh_state);
        let outside = self.locate_into(&mut state);
        self.mesh_state = state;
        let rect = self.maps.rect();
        self.cells.compute(&self.generators, rect, &self.density, self.law.needs_jacobian())?;
        let law = self.law.velocities(self.gain, &self.cells, &mut self.v_virtual);
        let (gain, maps) = (self.gain, &self.maps);
        let generators = self.cells.generators();
        type Row<'a> = (((((&'a mut Vec2, &'a FollowerLocation), &'a Vec2), &'a Vec2), &'a Vec2), &'a Vec2);
        let map_back = |(((((v, loc), p_v), v_v), g), off): Row<'_>| {
            // Clipped or separated generators: pull the follower to its generator.
            let v_v = v_v + (g - p_v) * gain;
            let map = maps.map(loc.map_mesh - 1).expect("locate_into returns valid meshes");
            *v = map.world_velocity(*p_v, v_v) - off * gain;
        };
        self.desired
            .par_iter_mut()
            .zip(&self.locations)
            .zip(&self.p_virtual)
            .zip(&self.v_virtual)
            .zip(generators)
            .zip(&self.offsets)
            .with_min_len(min_split(self.positions.len(), PAR_LEN))
            .for_each(map_back);
        let saturated = self.model.command(&self.positions, &self.desired, &mut self.velocities);
        self.safety.commands_changed(&self.velocities);
        self.report = StepReport { metrics: self.metrics(outside), law, saturated };
        Ok(&self.report)
    }

    /// Moves the followers by `dt_s` with the held commands filtered against the obstacles of
    /// `world` that each follower senses ([`crate::safety`]: no follower gets closer than
    /// `min_clearance_m` to an obstacle, nor deeper inside the clearance band), through the
    /// motion model (the single integrator: explicit Euler `p += dt v`). The held commands
    /// stay the law's; the velocities used are [`Coverage::applied_velocities_world`].
    ///
    /// Errors: [`FollowerError::BadTimeStep`] for a negative or non-finite `dt_s`,
    /// [`FollowerError::BarrierStep`] when `barrier_rate · dt_s > 1`.
    pub fn advance(&mut self, dt_s: f64, world: &World) -> Result<AdvanceReport, FollowerError> {
        self.advance_among(dt_s, world, LeaderBodies::NONE)
    }

    /// [`Self::advance`] among the leaders: with `safety.mode = "barrier"`
    /// ([`Self::set_safety`]) every follower's command is filtered against the obstacles it
    /// senses, the other followers and the `leaders` in one QP ([`crate::safety::pairs`]), so
    /// that no two robots come closer than their radii plus `safety.margin_m`; the report then
    /// carries `safety_active`, `infeasible` and the exact `pair_clearance` after the step.
    /// Without it the leaders are not used (only checked) and this is [`Self::advance`].
    ///
    /// Errors: as [`Self::advance`]; [`FollowerError::VelocityCount`],
    /// [`FollowerError::NonFiniteLeader`] and [`FollowerError::BadLeaderRadius`] for bad
    /// leader bodies.
    pub fn advance_among(
        &mut self,
        dt_s: f64,
        world: &World,
        leaders: LeaderBodies<'_>,
    ) -> Result<AdvanceReport, FollowerError> {
        if !(dt_s.is_finite() && dt_s >= 0.0) {
            return Err(FollowerError::BadTimeStep(dt_s));
        }
        let barrier_rate = self.safety.barrier().barrier_rate;
        if barrier_rate * dt_s > 1.0 {
            return Err(FollowerError::BarrierStep { barrier_rate, dt_s });
        }
        check_leaders(&leaders)?;
        let speed_limit = self.model.speed_limit_mps();
        if self.safety.pair_params().is_some() {
            self.safety.filter_pairs(
                world,
                &self.positions,
                &self.velocities,
                &mut self.applied,
                leaders,
                dt_s,
                speed_limit,
            );
            self.model.advance(&mut self.positions, &mut self.applied, dt_s);
            self.safety.measure_pairs(&self.positions, leaders, dt_s);
            return Ok(*self.safety.report());
        }
        self.safety.filter(world, &self.positions, &self.velocities, &mut self.applied, dt_s, speed_limit);
        self.model.advance(&mut self.positions, &mut self.applied, dt_s);
        self.safety.measure(&self.positions, &self.velocities);
        Ok(*self.safety.report())
    }

    /// Locates every follower in `domain` now (mesh number or 0, virtual u, v), without
    /// touching the commands or the hysteresis state. Cheap: no Voronoi computation.
    pub fn locate_all(&mut self, domain: &dyn LeaderDomain) -> Result<&[FollowerLocation], FollowerError> {
        self.maps.rebuild(domain)?;
        let mut state = std::mem::take(&mut self.scratch_state);
        state.clone_from(&self.mesh_state);
        self.locate_into(&mut state);
        self.scratch_state = state;
        Ok(&self.locations)
    }

    /// Metrics and cells at the current state, for recording, without changing the commands
    /// or the hysteresis state. Afterwards [`Coverage::locations`] and
    /// [`Coverage::cell_virtual`] describe this state.
    pub fn evaluate(&mut self, domain: &dyn LeaderDomain) -> Result<&CoverageMetrics, FollowerError> {
        self.maps.rebuild(domain)?;
        check_finite(&self.positions)?;
        let mut state = std::mem::take(&mut self.scratch_state);
        state.clone_from(&self.mesh_state);
        let outside = self.locate_into(&mut state);
        self.scratch_state = state;
        self.cells.compute(&self.generators, self.maps.rect(), &self.density, false)?;
        self.evaluation = self.metrics(outside);
        Ok(&self.evaluation)
    }

    fn metrics(&self, outside: usize) -> CoverageMetrics {
        let (mut e, mut e2) = (0.0, 0.0);
        for (c, p) in self.cells.centroids().iter().zip(&self.p_virtual) {
            let d = (c - p).norm_squared();
            e += d.sqrt();
            e2 += d;
        }
        CoverageMetrics {
            e_c: e,
            e_c_squared: e2,
            outside,
            max_rung_jump_m: self.maps.max_rung_jump(),
            separated: self.cells.separated(),
        }
    }

    /// Fills locations, virtual positions, offsets and clipped generators; returns the number
    /// of followers outside. `state` is the hysteresis memory, updated in place.
    fn locate_into(&mut self, state: &mut [MaybeMesh]) -> usize {
        let rect = self.maps.rect();
        let margin = CLIP_MARGIN_FRACTION * self.maps.spacing();
        let n = self.positions.len();
        let blank = FollowerLocation { mesh: 0, map_mesh: 1, p_virtual: Vec2::zeros() };
        self.locations.resize(n, blank);
        self.p_virtual.resize(n, Vec2::zeros());
        self.offsets.resize(n, Vec2::zeros());
        self.generators.resize(n, Vec2::zeros());
        let maps = &self.maps;
        type Row<'a> =
            (((((&'a Vec2, &'a mut MaybeMesh), &'a mut FollowerLocation), &'a mut Vec2), &'a mut Vec2), &'a mut Vec2);
        let locate = |(((((p, s), out), p_v), off), g): Row<'_>| {
            let loc = maps.locate(*p, s.get().map(MeshIndex::index));
            *s = MaybeMesh::some(MeshIndex::new(loc.mesh));
            *out = FollowerLocation {
                mesh: if loc.inside { loc.mesh + 1 } else { 0 },
                map_mesh: loc.mesh + 1,
                p_virtual: loc.p_virtual,
            };
            *p_v = loc.p_virtual;
            *off = loc.world_offset;
            *g = rect.clip_open(loc.p_virtual, margin);
            usize::from(!loc.inside)
        };
        self.positions
            .par_iter()
            .zip(state.par_iter_mut())
            .zip(self.locations.par_iter_mut())
            .zip(self.p_virtual.par_iter_mut())
            .zip(self.offsets.par_iter_mut())
            .zip(self.generators.par_iter_mut())
            .with_min_len(min_split(n, PAR_LEN))
            .map(locate)
            .sum()
    }
}

fn check_finite(positions: &[Vec2]) -> Result<(), FollowerError> {
    match positions.iter().position(|p| !(p.x.is_finite() && p.y.is_finite())) {
        Some(index) => Err(FollowerError::NonFiniteFollower { index, x: positions[index].x, y: positions[index].y }),
        None => Ok(()),
    }
}

type Parts = (Box<dyn CoverageLaw>, Box<dyn FollowerModel>);

/// The built-in law `cfg.law` names and the built-in model `cfg.model` names (a
/// [`crate::SingleIntegrator`] with `cfg.max_speed_mps`, or a unicycle starting along heading 0).
fn built_in_parts(cfg: &FollowersConfig) -> Result<Parts, FollowerError> {
    check_law_name(&cfg.law, LawRegistry::BUILT_IN)?;
    let law = built_in(&cfg.law).expect("every name in LawRegistry::BUILT_IN has a built-in law");
    Ok((law, built_in_model(cfg, 0.0)))
}

/// The obstacle filter's clearance of the controlled point: the body's gap, plus its radius
/// and the model's body offset (`gap` itself, bit for bit, for point robots).
fn body_clearance(gap_m: f64, radius_m: f64, offset_m: f64) -> f64 {
    if radius_m == 0.0 && offset_m == 0.0 { gap_m } else { gap_m + radius_m + offset_m }
}

/// The centre's clearance must be sensed before it is reached.
fn check_barrier(barrier: &Barrier, radius_m: f64) -> Result<(), FollowerError> {
    if barrier.min_clearance_m < barrier.sensing_range_m {
        return Ok(());
    }
    Err(FollowerError::Config(InvalidKey::new(
        "radius_m",
        format!(
            "the obstacle clearance of a follower's centre, {} m (radius_m = {} m, the model's body offset and the \
             gap), must be below sensing_range_m = {} m",
            Short(barrier.min_clearance_m),
            Short(radius_m),
            Short(barrier.sensing_range_m)
        ),
    )))
}

fn check_leaders(leaders: &LeaderBodies<'_>) -> Result<(), FollowerError> {
    if leaders.positions_world.len() != leaders.velocities_world.len() {
        return Err(FollowerError::VelocityCount {
            positions: leaders.positions_world.len(),
            velocities: leaders.velocities_world.len(),
        });
    }
    if !(leaders.radius_m.is_finite() && leaders.radius_m >= 0.0) {
        return Err(FollowerError::BadLeaderRadius(leaders.radius_m));
    }
    let finite = |v: &Vec2| v.x.is_finite() && v.y.is_finite();
    match leaders.positions_world.iter().zip(leaders.velocities_world).position(|(p, v)| !(finite(p) && finite(v))) {
        None => Ok(()),
        Some(index) => {
            let (p, v) = (leaders.positions_world[index], leaders.velocities_world[index]);
            Err(FollowerError::NonFiniteLeader { index, px: p.x, py: p.y, vx: v.x, vy: v.y })
        }
    }
}

/// The world area of the leaders' meshes, m² (shoelace, each mesh counter-clockwise).
fn domain_area_m2(domain: &dyn LeaderDomain) -> (f64, f64) {
    let x = domain.positions_world();
    let (mut area, mut perimeter) = (0.0, 0.0);
    for m in domain.meshes() {
        let q = m.corners.map(|k| x[k]);
        area += herd_core::geom::signed_area(&q).abs();
        perimeter += (0..4).map(|k| (q[(k + 1) % 4] - q[k]).norm()).sum::<f64>();
    }
    (area, perimeter)
}

/// Random placement with bodies apart: uniform draws in Q̃ mapped to the world, each kept
/// only when its centre is at least 2 r from every kept one (random sequential addition).
/// Fails, naming `count`, when the bodies cannot fit (above the densest packing's density)
/// or the draws do not find room for all of them.
fn random_apart<R: Rng + ?Sized>(
    cfg: &FollowersConfig,
    domain: &dyn LeaderDomain,
    maps: &DomainMaps,
    rng: &mut R,
    virt: &mut Vec<Vec2>,
) -> Result<Vec<Vec2>, FollowerError> {
    let (n, r) = (cfg.count, cfg.radius_m);
    let rect = maps.rect();
    let (area, perimeter) = domain_area_m2(domain);
    // Disks of radius r centred in D lie in D ⊕ B_r; no packing of the plane is denser than
    // π/√12.
    let room = (area + perimeter * r + std::f64::consts::PI * r * r) * (std::f64::consts::PI / 12f64.sqrt())
        / (std::f64::consts::PI * r * r);
    let too_many = |placed: usize| {
        FollowerError::Config(InvalidKey::new(
            "count",
            format!(
                "{n} followers of radius_m = {} m do not fit without overlap in the start domain ({} m²; no packing \
                 holds more than {} of them, and random placement found room for {placed}): lower count or \
                 radius_m, or use init = \"grid\"",
                Short(r),
                Short(area),
                room.floor()
            ),
        ))
    };
    if n as f64 > room {
        return Err(too_many(0));
    }
    let cell = 2.0 * r;
    let mut buckets: std::collections::HashMap<(i64, i64), Vec<u32>> = std::collections::HashMap::new();
    let mut world: Vec<Vec2> = Vec::with_capacity(n);
    let key = |p: Vec2| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
    let attempts = 64 * n + 1000;
    for _ in 0..attempts {
        if world.len() == n {
            break;
        }
        let u = rng.random::<f64>() * rect.width;
        let v = rng.random::<f64>() * rect.height;
        let pv = Vec2::new(u, v);
        let p = maps.to_world(maps.mesh_of_u(u), pv).unwrap_or(pv);
        let (kx, ky) = key(p);
        let clash = (kx - 1..=kx + 1).any(|x| {
            (ky - 1..=ky + 1).any(|y| {
                buckets
                    .get(&(x, y))
                    .is_some_and(|b| b.iter().any(|&j| (p - world[j as usize]).norm_squared() < cell * cell))
            })
        });
        if !clash {
            buckets.entry((kx, ky)).or_default().push(world.len() as u32);
            world.push(p);
            virt.push(pv);
        }
    }
    if world.len() < n {
        return Err(too_many(world.len()));
    }
    Ok(world)
}

/// Every pair of placed bodies at least 2 r apart (grid and explicit placement).
fn check_apart(cfg: &FollowersConfig, positions: &[Vec2]) -> Result<(), FollowerError> {
    let r = cfg.radius_m;
    let mut grid = crate::safety::pairs::Grid::default();
    grid.build(positions, 2.0 * r);
    let mut worst: Option<(f64, usize, usize)> = None;
    for (i, p) in positions.iter().enumerate() {
        grid.for_each_near(*p, |j| {
            let d = (p - positions[j]).norm();
            if j > i && d < 2.0 * r && worst.is_none_or(|(w, _, _)| d < w) {
                worst = Some((d, i, j));
            }
        });
    }
    let Some((d, i, j)) = worst else { return Ok(()) };
    let (key, how) = match cfg.init {
        InitKind::Explicit => ("positions", "the explicit positions put"),
        InitKind::Grid => ("count", "init = \"grid\" puts"),
        InitKind::RandomInDomain => ("count", "random placement put"),
    };
    Err(FollowerError::Config(InvalidKey::new(
        key,
        format!(
            "{how} followers {i} and {j} {} m apart, closer than 2 radius_m = {} m: their bodies overlap (lower count \
             or radius_m)",
            Short(d),
            Short(2.0 * r)
        ),
    )))
}

/// `n` cell centres of a near-square grid over `[0, width] × [0, height]`, row by row.
pub(crate) fn grid_points(n: usize, width: f64, height: f64) -> impl Iterator<Item = Vec2> {
    let cols = ((n as f64 * width / height).sqrt().round() as usize).clamp(1, n.max(1));
    let rows = n.div_ceil(cols).max(1);
    (0..n).map(move |k| {
        let (r, c) = (k / cols, k % cols);
        Vec2::new((c as f64 + 0.5) * width / cols as f64, (r as f64 + 0.5) * height / rows as f64)
    })
}
