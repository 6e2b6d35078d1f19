//! The followers' obstacle safety filter: a decentralised, discrete-time barrier on every
//! follower's velocity (MATH.md, "Followers' safety filter").
//!
//! Each follower senses the obstacles within its own `sensing_range_m` and keeps, for every
//! sensed obstacle with signed distance `d` (negative inside) and outward unit normal `n`,
//!
//! ```text
//! v·n ≥ −α (d − d_min)        α = barrier_rate (1/s), d_min = min_clearance_m
//! ```
//!
//! The velocity used is the one closest to the held command that meets every such constraint
//! (an exact 2-D quadratic programme), then scaled down, if need be, to the motion model's
//! speed limit and to the sensing cap `α (sensing_range_m − d_min)`.
//!
//! # Why no follower enters an obstacle
//!
//! Let O be a convex obstacle, `d` its signed distance, and for a follower at `p` let π be the
//! nearest boundary point and `n` the outward unit normal of a line supporting O at π
//! (`(p − π)/‖p − π‖` outside, `(π − p)/‖π − p‖` inside, the face normal on the boundary). O
//! lies in the half-plane `H = {q : n·(q − π) ≤ 0}`, and a point's signed distance to O is at
//! least its signed distance to H. Hence, for every `q`,
//!
//! ```text
//! d(q) ≥ n·(q − π) = d(p) + n·(q − p)          (n·(p − π) = d(p))
//! ```
//!
//! (`d` is convex and `n` a subgradient at `p`). A single-integrator step `p' = p + h v`
//! (h = dt) with `v·n ≥ −α (d(p) − d_min)` therefore gives
//!
//! ```text
//! d(p') ≥ d(p) + h v·n ≥ (1 − α h) d(p) + α h d_min.
//! ```
//!
//! When `α h ≤ 1` (checked: [`crate::check_time_step`]) the right-hand side is a convex
//! combination, so `d(p) ≥ d_min` implies `d(p') ≥ d_min`, however large `‖v‖` is; and when
//! `d(p) < d_min`, `d_min − d(p') ≤ (1 − α h)(d_min − d(p))`: the follower moves out.
//!
//! The constraint holds for *every* obstacle, not only the sensed ones: an obstacle that is not
//! sensed is at least `sensing_range_m` away, and `‖v‖ ≤ α (sensing_range_m − d_min)` gives
//! `v·n ≥ −‖v‖ ≥ −α (d − d_min)`. Scaling `v` by `s ∈ (0, 1]` keeps every constraint whose
//! right-hand side is ≤ 0 (`s v·n ≥ v·n` when `v·n < 0`) and keeps `v·n > 0` for the others,
//! so the speed limits cost nothing of the guarantee outside the clearance band and only slow
//! the way out inside it. `v = 0` meets every constraint with `d ≥ d_min`, so a feasible
//! velocity exists whenever the follower is outside the band; inside it, between two obstacles
//! closer than `2 d_min`, the constraints may contradict each other, and the follower then
//! stops (it gets no closer to any obstacle).
//!
//! # Which followers are checked
//!
//! A follower whose speed is at most `s` and which is at least `d_min + s/α` from every
//! obstacle meets every constraint with its command as it is, and needs no check. Each
//! follower keeps a lower bound on its distance to every obstacle from its last check (an
//! exact evaluation after a move: exact within the sensing range, the distance to the
//! obstacle's bounding box beyond it), and a bound `s_b` on its speed since then (1.25 times
//! its command's speed when last projected); it loses at most `s_b·dt` of the distance per
//! step, so the bound says, as a time, until when the follower needs no check. A command
//! faster than `s_b` re-projects the bound from that moment; a slower one changes nothing.
//! The times are sorted every 0.05 s into a list of those that end before the next sort,
//! visited in order; bounds made in between that end sooner wait in a short list visited every
//! step. A step therefore costs, beyond copying the commands, work in proportion to the
//! followers near enough to an obstacle to need a look — one held at a post by the filter
//! is checked every step, one standing still beside it not at all — and each coverage update
//! one comparison per follower. A new world (any obstacle differing in any bit) drops every
//! bound.
//!
//! ```
//! use herd_core::{Aabb2, Obstacle, ObstacleShape, Vec2, World};
//! use herd_followers::safety::Barrier;
//!
//! let post = Obstacle::new(ObstacleShape::Circle { center: Vec2::new(1.0, 0.0), radius: 0.5 })?;
//! let world = World::new(Aabb2::new(Vec2::new(-5.0, -5.0), Vec2::new(5.0, 5.0)), vec![post])?;
//! let barrier = Barrier { sensing_range_m: 1.0, min_clearance_m: 0.05, barrier_rate: 20.0 };
//! // 0.3 m from the post, heading straight at it at 10 m/s: v·n ≥ −20 (0.3 − 0.05) = −5 m/s.
//! let out = barrier.filter(&world, Vec2::new(0.2, 0.0), Vec2::new(10.0, 0.0), None);
//! assert!((out.velocity - Vec2::new(5.0, 0.0)).norm() < 1e-12);
//! assert_eq!((out.sensed, out.stopped), (1, false));
//! # Ok::<(), herd_core::WorldError>(())
//! ```

pub mod pairs;
mod qp;
mod shapes;

pub use pairs::{LeaderBodies, MAX_CONSTRAINTS, PairClearance, PairParams};
pub use qp::MAX_SENSED_OBSTACLES;

use crate::config::FollowersConfig;
use crate::parallel::min_split_light;
use herd_core::{Vec2, World};
use pairs::PairFilter;
use qp::{Constraint, Resolved, Sensed, limit_speed};
use rayon::prelude::*;
use shapes::Shapes;

/// Followers per rayon task of the passes over every follower (from
/// [`crate::parallel::PARALLEL_MIN_LIGHT`] on).
const PAR_LEN: usize = 8192;

/// How often the followers' times are sorted into the due list, s.
const SCAN_PERIOD_S: f64 = 0.05;

/// A bound is projected with this multiple of the command's speed, so that a slightly faster
/// command at the next coverage update needs no new projection.
const SPEED_HEADROOM: f64 = 1.25;

/// The barrier's parameters (`followers.sensing_range_m`, `min_clearance_m`, `barrier_rate`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Barrier {
    /// Obstacles closer than this are sensed, metres (> 0).
    pub sensing_range_m: f64,
    /// The clearance d_min the barrier keeps, metres (0 ≤ d_min < sensing range).
    pub min_clearance_m: f64,
    /// α, 1/s (> 0): the largest approach speed is α (d − d_min).
    pub barrier_rate: f64,
}

impl Barrier {
    /// From `[followers]` (validated by [`FollowersConfig::validate_parameters`]).
    pub fn from_config(cfg: &FollowersConfig) -> Self {
        Self {
            sensing_range_m: cfg.sensing_range_m,
            min_clearance_m: cfg.min_clearance_m,
            barrier_rate: cfg.barrier_rate,
        }
    }

    /// The filtered velocity of one follower at `p_world` with command `v_world`, from the
    /// obstacles of `world` within the sensing range, limited to `speed_limit_mps` (none when
    /// `None`) and to the sensing cap. This is what [`crate::Coverage::advance`] does for
    /// every follower it checks (it keeps the obstacles' closed forms between steps; this
    /// builds them for the one call).
    pub fn filter(&self, world: &World, p_world: Vec2, v_world: Vec2, speed_limit_mps: Option<f64>) -> Filtered {
        let mut shapes = Shapes::default();
        shapes.rebuild(world, self.sensing_range_m);
        let mut sensed = 0;
        shapes.for_each_within(p_world, |_, _| sensed += 1);
        let out = self.resolve(&shapes, p_world, v_world, self.speed_cap(speed_limit_mps, shapes.max_speed_mps()));
        Filtered { velocity: out.velocity, sensed, stopped: out.stopped }
    }

    /// The filtered velocity at `p` for the command `v0`: the command itself (speed-capped)
    /// when it meets every sensed constraint; otherwise the closest velocity that does. One
    /// look at the obstacles keeps the first few constraints on the stack; a follower sensing
    /// more that needs filtering takes a second look, with room for all of them.
    #[inline]
    fn resolve(&self, shapes: &Shapes, p: Vec2, v0: Vec2, cap: f64) -> Resolved {
        let (rate, clearance) = (self.barrier_rate, self.min_clearance_m);
        let mut few = Few::default();
        shapes.for_each_within(p, |s, v_o| few.push(Constraint::barrier(s, v_o, rate, clearance), v0));
        // A command that meets every condition only needs its speed limited; with moving
        // obstacles and a command above the cap, limiting it may break a condition (b > 0),
        // so it goes through the programme, which slows down towards a feasible velocity.
        if few.met && (shapes.max_speed_mps() == 0.0 || v0.norm_squared() <= cap * cap) {
            return Resolved { velocity: self.keep_or_limit(v0, cap, shapes.max_speed_mps()), stopped: false };
        }
        if few.count <= FEW {
            return qp::resolve(&few.constraints[..few.count], v0, cap);
        }
        let mut sensed = Sensed::new();
        shapes.for_each_within(p, |s, v_o| sensed.push(Constraint::barrier(s, v_o, rate, clearance)));
        sensed.resolve(v0, cap)
    }

    /// The speed limit of a filtered velocity: the model's, and the sensing cap
    /// `α (R − d_min) − ‖v_o‖_max` ([`Self::sensing_cap`]).
    fn speed_cap(&self, model_mps: Option<f64>, obstacle_speed_mps: f64) -> f64 {
        let cap = self.sensing_cap(obstacle_speed_mps);
        model_mps.map_or(cap, |m| m.min(cap))
    }

    /// `α (R − d_min) − ‖v_o‖_max` (at least 0), which makes the constraints of the obstacles
    /// beyond the range hold: (v − v_o)·n ≥ −‖v‖ − ‖v_o‖ ≥ −α (R − d_min) ≥ −α (d − d_min).
    fn sensing_cap(&self, obstacle_speed_mps: f64) -> f64 {
        (self.barrier_rate * (self.sensing_range_m - self.min_clearance_m) - obstacle_speed_mps).max(0.0)
    }

    /// A command that meets every constraint, limited to `cap`, but returned bit for bit when
    /// `cap` is the motion model's limit (below the sensing cap) and the command exceeds it
    /// only by rounding: the coverage step has already scaled it to that speed, and scaling it
    /// again would change it in the last bits, which a chaotic law (TVD-C) amplifies into a
    /// different run. The sensing cap, which the guarantee needs, is applied exactly.
    #[inline]
    fn keep_or_limit(&self, v0: Vec2, cap: f64, obstacle_speed_mps: f64) -> Vec2 {
        let sensing_cap = self.sensing_cap(obstacle_speed_mps);
        let rounding = 1.0 + 8.0 * f64::EPSILON;
        if cap < sensing_cap && v0.norm_squared() <= cap * cap * rounding { v0 } else { limit_speed(v0, cap) }
    }

    /// Until when a follower at least `margin_m` from every obstacle at `t0_s`, moving at
    /// most at `bound_mps`, meets every constraint: `t0 + (margin − d_min − v/α)/v`.
    #[inline]
    fn clear_until_s(&self, margin_m: f64, t0_s: f64, bound_mps: f64) -> f64 {
        let spare = margin_m - self.min_clearance_m - bound_mps / self.barrier_rate;
        if bound_mps > 0.0 {
            t0_s + spare / bound_mps
        } else if spare >= 0.0 {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        }
    }
}

/// Constraints kept on the stack by the first look at the obstacles.
const FEW: usize = 4;

/// The first look: whether the command meets every constraint, and the first [`FEW`] of them.
#[derive(Clone, Copy, Debug)]
struct Few {
    constraints: [Constraint; FEW],
    count: usize,
    met: bool,
}

impl Default for Few {
    fn default() -> Self {
        Self { constraints: [Constraint::default(); FEW], count: 0, met: true }
    }
}

impl Few {
    #[inline]
    fn push(&mut self, c: Constraint, v0: Vec2) {
        self.met &= c.holds(v0);
        if self.count < FEW {
            self.constraints[self.count] = c;
        }
        self.count += 1;
    }
}

/// What [`Barrier::filter`] made of one follower's command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Filtered {
    /// The velocity to move with, world frame, m/s.
    pub velocity: Vec2,
    /// Obstacles sensed.
    pub sensed: usize,
    /// True when no velocity met every constraint (or more than [`MAX_SENSED_OBSTACLES`]
    /// were sensed) and the follower stops.
    pub stopped: bool,
}

/// What one [`crate::Coverage::advance`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdvanceReport {
    /// Followers whose velocity the filter changed (constraints or speed cap).
    pub filtered: usize,
    /// Followers stopped because their constraints contradicted each other (only possible
    /// closer than `min_clearance_m` to two obstacles) or too many obstacles were sensed.
    pub stopped: usize,
    /// Followers checked against the obstacles in this step; the others provably needed no
    /// filtering ([`crate::safety`], "Which followers are checked"). Every follower with
    /// `safety.mode = "barrier"`.
    pub checked: usize,
    /// `safety.mode = "barrier"`: followers whose command the robot–robot filter (obstacles,
    /// followers and leaders in one QP, [`pairs`]) changed; 0 otherwise.
    pub safety_active: usize,
    /// `safety.mode = "barrier"`: followers whose QP had no solution within the speed cap
    /// (or more than [`MAX_CONSTRAINTS`] constraints) and braked to zero; 0 otherwise.
    pub infeasible: usize,
    /// `safety.mode = "barrier"`: the exact smallest clearances (centre distance minus radii)
    /// over follower pairs and follower–leader pairs after the step, m; +∞ otherwise.
    pub pair_clearance: PairClearance,
}

impl Default for AdvanceReport {
    fn default() -> Self {
        Self {
            filtered: 0,
            stopped: 0,
            checked: 0,
            safety_active: 0,
            infeasible: 0,
            pair_clearance: PairClearance::NONE,
        }
    }
}

/// One follower's distance bound.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Watch {
    /// A lower bound on the distance to every obstacle at `margin_t_s`.
    margin_m: f64,
    margin_t_s: f64,
    /// A bound on the follower's speed since `margin_t_s`.
    bound_mps: f64,
    /// Until when the follower needs no check.
    clear_until_s: f64,
    /// In the urgent list.
    urgent: bool,
}

impl Watch {
    const UNKNOWN: Self =
        Self { margin_m: 0.0, margin_t_s: 0.0, bound_mps: 0.0, clear_until_s: f64::NEG_INFINITY, urgent: false };
}

#[derive(Clone, Copy, Debug, Default)]
struct Counts {
    filtered: usize,
    stopped: usize,
    checked: usize,
}

impl std::ops::Add for Counts {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            filtered: self.filtered + o.filtered,
            stopped: self.stopped + o.stopped,
            checked: self.checked + o.checked,
        }
    }
}

/// What the filter needs to know of one step.
#[derive(Clone, Copy, Debug)]
struct Step {
    t_s: f64,
    end_s: f64,
    cap_mps: f64,
}

/// The filter's state inside [`crate::Coverage`]: parameters, the obstacles' closed forms,
/// each follower's distance bound, the due lists, and its own clock (the sum of the steps).
#[derive(Debug)]
pub(crate) struct SafetyFilter {
    barrier: Barrier,
    shapes: Shapes,
    watch: Vec<Watch>,
    /// Each follower's `bound_mps²`, apart for the comparison at every command change.
    bound_sq: Vec<f64>,
    /// The followers whose time ends before `due_until_s`, by that time, as sorted at the
    /// last scan; those before `due_next` have been visited.
    due: Vec<(f64, u32)>,
    due_next: usize,
    due_until_s: f64,
    /// Followers given, since the last scan, a time that ends before `due_until_s`.
    urgent: Vec<u32>,
    /// Followers checked in this step, measured after the move.
    checked: Vec<u32>,
    /// Every follower is checked in this step (first step, new world).
    all: bool,
    clock_s: f64,
    step: Step,
    report: AdvanceReport,
    /// The robot–robot filter (`safety.mode = "barrier"`), which then checks every follower
    /// every step against obstacles, followers and leaders in one QP.
    pairs: Option<PairFilter>,
}

impl SafetyFilter {
    pub(crate) fn new(barrier: Barrier, followers: usize) -> Self {
        Self {
            barrier,
            shapes: Shapes::default(),
            watch: vec![Watch::UNKNOWN; followers],
            bound_sq: vec![0.0; followers],
            due: Vec::with_capacity(followers),
            due_next: 0,
            due_until_s: f64::NEG_INFINITY,
            urgent: Vec::with_capacity(followers),
            checked: Vec::with_capacity(followers),
            all: true,
            clock_s: 0.0,
            step: Step { t_s: 0.0, end_s: 0.0, cap_mps: 0.0 },
            report: AdvanceReport::default(),
            pairs: None,
        }
    }

    /// The same filter with the robot–robot barrier on.
    pub(crate) fn with_pairs(barrier: Barrier, followers: usize, params: PairParams) -> Self {
        Self { pairs: Some(PairFilter::new(params)), ..Self::new(barrier, followers) }
    }

    /// The robot–robot barrier's parameters, when it is on.
    pub(crate) fn pair_params(&self) -> Option<PairParams> {
        self.pairs.as_ref().map(|p| p.params)
    }

    /// The robot–robot filter's pass: every follower's command filtered against the sensed
    /// obstacles, the other followers and the leaders in one QP ([`pairs`]). Distance bounds
    /// are not kept in this mode (`all` stays set).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn filter_pairs(
        &mut self,
        world: &World,
        positions: &[Vec2],
        commands: &[Vec2],
        applied: &mut [Vec2],
        leaders: LeaderBodies<'_>,
        dt_s: f64,
        model_speed_limit_mps: Option<f64>,
    ) {
        let barrier = self.barrier;
        if !self.shapes.describes(world, barrier.sensing_range_m) {
            self.shapes.rebuild(world, barrier.sensing_range_m);
        }
        self.all = true;
        // Without obstacles the sensing cap is not needed: the model's limit, if any.
        let cap_mps = if self.shapes.len() == 0 {
            model_speed_limit_mps
        } else {
            Some(barrier.speed_cap(model_speed_limit_mps, self.shapes.max_speed_mps()))
        };
        let t = self.clock_s;
        self.step = Step { t_s: t, end_s: t + dt_s, cap_mps: cap_mps.unwrap_or(f64::INFINITY) };
        let pairs = self.pairs.as_mut().expect("filter_pairs is called with the pair filter on");
        let counts = pairs.filter(
            &self.shapes,
            barrier.barrier_rate,
            barrier.min_clearance_m,
            positions,
            commands,
            applied,
            leaders,
            dt_s,
            cap_mps,
        );
        self.report = AdvanceReport {
            filtered: counts.active,
            stopped: counts.infeasible,
            checked: positions.len(),
            safety_active: counts.active,
            infeasible: counts.infeasible,
            pair_clearance: PairClearance::NONE,
        };
    }

    /// After the robot–robot filter's move: the exact clearances into the report. Ends the
    /// step.
    pub(crate) fn measure_pairs(&mut self, positions: &[Vec2], leaders: LeaderBodies<'_>, dt_s: f64) {
        self.clock_s = self.step.end_s;
        if let Some(p) = self.pairs.as_mut() {
            self.report.pair_clearance = p.clearance_after(positions, leaders, dt_s);
        }
    }

    /// The exact smallest clearances now (the pair filter's radius, or `radius_m` without it).
    pub(crate) fn pair_clearance(
        &mut self,
        positions: &[Vec2],
        leader_positions: &[Vec2],
        leader_radius_m: f64,
        radius_m: f64,
    ) -> PairClearance {
        match self.pairs.as_mut() {
            Some(p) => p.clearance(positions, leader_positions, leader_radius_m),
            None => PairFilter::new(PairParams { radius_m, margin_m: 0.0, gamma: 1.0 }).clearance(
                positions,
                leader_positions,
                leader_radius_m,
            ),
        }
    }

    pub(crate) fn barrier(&self) -> &Barrier {
        &self.barrier
    }

    pub(crate) fn report(&self) -> &AdvanceReport {
        &self.report
    }

    /// The held commands changed (now, at the filter's clock): a follower whose new command
    /// is faster than its bound's speed gets its bound projected from now with the new speed.
    /// Called right after the commands are written, while they are in cache.
    pub(crate) fn commands_changed(&mut self, commands: &[Vec2]) {
        if self.all || self.shapes.len() == 0 {
            return; // the next step evaluates every follower anyway
        }
        let (barrier, t) = (self.barrier, self.clock_s);
        for (i, (b2, v0)) in self.bound_sq.iter_mut().zip(commands).enumerate() {
            let s2 = v0.norm_squared();
            if s2 <= *b2 {
                continue;
            }
            let w = &mut self.watch[i];
            let margin_m = w.margin_m - w.bound_mps * (t - w.margin_t_s);
            let bound_mps = SPEED_HEADROOM * s2.sqrt();
            let clear_until_s = barrier.clear_until_s(margin_m, t, bound_mps);
            *w = Watch { margin_m, margin_t_s: t, bound_mps, clear_until_s, urgent: w.urgent };
            *b2 = bound_mps * bound_mps;
            if clear_until_s < self.due_until_s && !w.urgent {
                w.urgent = true;
                self.urgent.push(i as u32);
            }
        }
    }

    /// Pass 1: `applied` = the filtered `commands` at `positions` for a step of `dt_s`.
    pub(crate) fn filter(
        &mut self,
        world: &World,
        positions: &[Vec2],
        commands: &[Vec2],
        applied: &mut [Vec2],
        dt_s: f64,
        model_speed_limit_mps: Option<f64>,
    ) {
        let barrier = self.barrier;
        let t = self.clock_s;
        if !self.shapes.describes(world, barrier.sensing_range_m) {
            // Another world (an obstacle moved, or changed velocity): nothing is known of the
            // distances, so every follower is checked this step.
            self.shapes.rebuild(world, barrier.sensing_range_m);
            self.all = true;
        }
        let cap_mps = barrier.speed_cap(model_speed_limit_mps, self.shapes.max_speed_mps());
        self.step = Step { t_s: t, end_s: t + dt_s, cap_mps };
        applied.copy_from_slice(commands);
        self.checked.clear();
        self.report = AdvanceReport::default();
        if self.shapes.len() == 0 {
            return;
        }
        if self.all {
            self.filter_all(positions, commands, applied);
        } else {
            self.filter_due(positions, commands, applied);
        }
    }

    /// Every follower checked (first step, new world), on the pool for large N.
    fn filter_all(&mut self, positions: &[Vec2], commands: &[Vec2], applied: &mut [Vec2]) {
        let (barrier, shapes, step) = (self.barrier, &self.shapes, self.step);
        let one = |((p, v0), v): ((&Vec2, &Vec2), &mut Vec2)| {
            let out = barrier.resolve(shapes, *p, *v0, step.cap_mps);
            *v = out.velocity;
            Counts { filtered: usize::from(out.velocity != *v0), stopped: usize::from(out.stopped), checked: 1 }
        };
        let n = positions.len();
        let counts = positions
            .par_iter()
            .zip(commands)
            .zip(applied.par_iter_mut())
            .with_min_len(min_split_light(n, PAR_LEN))
            .map(one)
            .reduce(Counts::default, |a, b| a + b);
        self.report = AdvanceReport {
            filtered: counts.filtered,
            stopped: counts.stopped,
            checked: counts.checked,
            ..AdvanceReport::default()
        };
    }

    /// The followers whose time has ended, from the due and urgent lists, on the calling thread.
    fn filter_due(&mut self, positions: &[Vec2], commands: &[Vec2], applied: &mut [Vec2]) {
        let (barrier, step) = (self.barrier, self.step);
        if step.end_s > self.due_until_s {
            self.scan(step.end_s.max(step.t_s + SCAN_PERIOD_S));
        }
        let mut counts = Counts::default();
        let mut check = |k: usize, w: &mut Watch, checked: &mut Vec<u32>| {
            w.clear_until_s = f64::INFINITY; // checked: not again in this step; measured after it
            let out = barrier.resolve(&self.shapes, positions[k], commands[k], step.cap_mps);
            applied[k] = out.velocity;
            counts = counts
                + Counts {
                    filtered: usize::from(out.velocity != commands[k]),
                    stopped: usize::from(out.stopped),
                    checked: 1,
                };
            checked.push(k as u32);
        };
        for &i in &self.urgent {
            let w = &mut self.watch[i as usize];
            if step.end_s > w.clear_until_s {
                check(i as usize, w, &mut self.checked);
            }
        }
        // A time changes only when its follower is checked or re-projected, and a new time that
        // ends before the next scan puts the follower in the urgent list: the due list, sorted
        // when made, is visited once, in order.
        while let Some(&(until_s, i)) = self.due.get(self.due_next) {
            if step.end_s <= until_s {
                break;
            }
            self.due_next += 1;
            let w = &mut self.watch[i as usize];
            if step.end_s > w.clear_until_s {
                check(i as usize, w, &mut self.checked);
            }
        }
        self.report = AdvanceReport {
            filtered: counts.filtered,
            stopped: counts.stopped,
            checked: counts.checked,
            ..AdvanceReport::default()
        };
    }

    /// Sorts the followers whose time ends before `until_s`, the next scan, into the due list.
    fn scan(&mut self, until_s: f64) {
        self.due_until_s = until_s;
        self.due.clear();
        self.due_next = 0;
        self.urgent.clear();
        for (i, w) in self.watch.iter_mut().enumerate() {
            w.urgent = false;
            if w.clear_until_s < until_s {
                self.due.push((w.clear_until_s, i as u32));
            }
        }
        self.due.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    }

    /// Pass 2, after the move: the checked followers' distances become their bounds. Ends the
    /// step.
    pub(crate) fn measure(&mut self, positions: &[Vec2], commands: &[Vec2]) {
        let step = self.step;
        self.clock_s = step.end_s;
        if self.shapes.len() == 0 {
            return;
        }
        let (barrier, shapes) = (self.barrier, &self.shapes);
        let bound = |p: Vec2, v0: Vec2, urgent: bool| {
            let margin_m = shapes.clearance_lower_m(p);
            let bound_mps = SPEED_HEADROOM * v0.norm();
            let clear_until_s = barrier.clear_until_s(margin_m, step.end_s, bound_mps);
            Watch { margin_m, margin_t_s: step.end_s, bound_mps, clear_until_s, urgent }
        };
        if self.all {
            let n = positions.len();
            self.watch
                .par_iter_mut()
                .zip(self.bound_sq.par_iter_mut())
                .zip(positions)
                .zip(commands)
                .with_min_len(min_split_light(n, PAR_LEN))
                .for_each(|(((w, b2), p), v0)| {
                    *w = bound(*p, *v0, false);
                    *b2 = w.bound_mps * w.bound_mps;
                });
            self.all = false;
            self.scan(step.end_s + SCAN_PERIOD_S);
            return;
        }
        for &i in &self.checked {
            let k = i as usize;
            let w = bound(positions[k], commands[k], self.watch[k].urgent);
            self.watch[k] = w;
            self.bound_sq[k] = w.bound_mps * w.bound_mps;
            if w.clear_until_s < self.due_until_s && !w.urgent {
                self.watch[k].urgent = true;
                self.urgent.push(i);
            }
        }
    }

    /// The smallest distance from a follower to an obstacle of the last advance's world, exact
    /// (+∞ without obstacles). The bounds skip every follower that cannot be nearer than the
    /// nearest found so far.
    pub(crate) fn min_distance_m(&self, positions: &[Vec2]) -> f64 {
        if self.shapes.len() == 0 {
            return f64::INFINITY;
        }
        let t = self.clock_s;
        let mut best = f64::INFINITY;
        for (p, w) in positions.iter().zip(&self.watch) {
            let lower = if self.all { f64::NEG_INFINITY } else { w.margin_m - w.bound_mps * (t - w.margin_t_s) };
            // Above the best so far by more than rounding: cannot be the nearest.
            if lower > best + 1e-9 {
                continue;
            }
            best = best.min(self.shapes.distance_m(*p));
        }
        best
    }
}
