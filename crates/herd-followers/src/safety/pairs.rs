//! The robot–robot safety filter (`safety.mode = "barrier"`): every follower's command is
//! changed as little as possible so that no two robots come closer than the sum of their
//! radii plus `safety.margin_m`, follower–follower, follower–leader and follower–obstacle.
//!
//! # The condition
//!
//! For robots i, j with centres p_i, p_j, radii r_i, r_j and the margin m, let
//! `d = p_i − p_j`, `s = r_i + r_j + m` and
//!
//! ```text
//! h_ij = ‖d‖² − s²              (≥ 0 ⇔ the pair is at least s apart)
//! ```
//!
//! Every robot moves `p ← p + dt v` (dt the step, v its filtered velocity). The discrete-time
//! barrier asks `h_ij(t + dt) ≥ (1 − γ) h_ij(t)`, γ = `safety.gamma` ∈ (0, 1]. Since
//!
//! ```text
//! h_ij(t + dt) = ‖d + dt (v_i − v_j)‖² − s² = h_ij + 2 dt d·(v_i − v_j) + dt² ‖v_i − v_j‖²,
//! ```
//!
//! the *linear* condition `2 dt d·(v_i − v_j) ≥ −γ h_ij` is sufficient (the dropped term is
//! ≥ 0). It is split between the two:
//!
//! * **follower pair, half each** (the Robotarium's split): i keeps
//!   `n·v_i ≥ −γ h_ij / (4 dt ‖d‖)` with `n = d/‖d‖`, and j keeps the same with `−n`; adding
//!   the two gives the linear condition. What the split needs: both see the pair (the test
//!   "is j near i" is computed from `‖p_i − p_j‖²`, bit for bit the same from either side) and
//!   both keep their half *or brake* (`v = 0` keeps a half whose right-hand side is ≤ 0, i.e.
//!   whenever `h_ij ≥ 0`);
//! * **leader L, all of it** (leaders do not react to followers): with the leader's velocity
//!   over the step v_L, `n·v_i ≥ n·v_L − γ h_iL / (2 dt ‖d‖)`;
//! * **obstacle**, all of it: the obstacle barrier of [`crate::safety`]
//!   (`n·(v − v_o) ≥ −α (d − d_min)`) with `d_min = radius_m + max(min_clearance_m, margin_m)`.
//!
//! Each follower solves one small QP, `min ‖w − u‖²` over all its constraints (u its held
//! command), exactly in the plane (by clipping, then projecting); then the result is limited to the speed cap
//! `c` (the motion model's limit and, when the world has obstacles, the obstacle filter's
//! sensing cap; with neither, the fastest command or twice the fastest leader) by moving
//! towards the slowest feasible velocity, which stays feasible (the feasible set is convex).
//!
//! # Why no pair ever gets closer
//!
//! *A pair with `h ≥ 0` at t keeps `h ≥ 0` at t + dt*, for every pair, constrained or not:
//!
//! * constraints that no velocity of speed ≤ c can break (right-hand side `b ≤ −c`) are left
//!   out: `n·v ≥ −‖v‖ ≥ −c ≥ b`. Every velocity used has speed ≤ c;
//! * a follower pair farther apart than `R_ff = 2r + m + 2 c dt` is left out: neither moves
//!   more than `c dt`, so it is still ≥ s apart after the step. A leader farther than
//!   `s + (c + ‖v_L‖) dt` likewise;
//! * every other pair is in both robots' QPs, and each keeps its half (sum: the linear
//!   condition, so `h(t + dt) ≥ (1 − γ) h(t) ≥ 0`) or brakes (a QP with no solution of
//!   speed ≤ c, or more than [`MAX_CONSTRAINTS`] constraints: v = 0, counted as
//!   infeasible), which keeps its half when `h ≥ 0`.
//!
//! A pair that starts closer than s (`h < 0`) gets `h(t + dt) ≥ h(t)`: it never closes. So
//! the smallest clearance never falls below the smaller of its value at t = 0 and the
//! margin. A leader is the exception: a leader that runs at a follower that has no escape of
//! speed ≤ c (faster than the follower, or the follower cornered) cannot be avoided by the
//! follower alone; that follower's QP is infeasible and counted.
//!
//! # Neighbours, and the exact smallest clearance
//!
//! The pairs are found in the *world* frame, in a uniform bucket grid of cell ≥ R_ff (O(N),
//! nothing allocated once warm): every pair closer than the cell is in adjacent cells. The
//! virtual frame's Delaunay neighbours are not used: the piecewise perspective maps distort
//! distances, followers outside the domain are compressed into it, and the triangulation is
//! that of the last coverage update, so a close world pair need not be a Delaunay edge there
//! and the guarantee would not be a theorem. The smallest clearance (centre distance minus
//! radii) over all follower pairs, and over all follower–leader pairs, is exact: the smallest
//! pair distance found over adjacent cells is the global one as soon as it is at most the
//! cell (any closer pair would have been looked at); otherwise the cell is doubled and the
//! search repeated.

use super::qp::Constraint;
use super::shapes::Shapes;
use crate::parallel::min_split;
use herd_core::Vec2;
use herd_core::geom::cross;
use rayon::prelude::*;

/// Constraints one follower's QP holds (obstacles, followers and leaders that can matter);
/// a follower with more brakes, counted as infeasible.
pub const MAX_CONSTRAINTS: usize = 48;

/// Followers per rayon task (from [`crate::PARALLEL_MIN_GENERATORS`] on).
const PAR_LEN: usize = 1024;

/// The leaders as the followers' filter sees them over one step: positions at the start of
/// the step (the time of the followers' positions) and velocities such that a leader is at
/// `position + dt_s · velocity` at its end (for a leader integrator that is not a single
/// Euler step, pass `(x(t + dt) − x(t)) / dt`). Leaders do not react to followers.
#[derive(Clone, Copy, Debug)]
pub struct LeaderBodies<'a> {
    /// Leader positions at the start of the step, world frame, m.
    pub positions_world: &'a [Vec2],
    /// Leader velocities over the step, world frame, m/s.
    pub velocities_world: &'a [Vec2],
    /// Every leader's body radius, m (finite, ≥ 0).
    pub radius_m: f64,
}

impl LeaderBodies<'_> {
    /// No leaders.
    pub const NONE: LeaderBodies<'static> = LeaderBodies { positions_world: &[], velocities_world: &[], radius_m: 0.0 };
}

/// The pair filter's parameters: the followers' radius, `[safety]`'s margin and γ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairParams {
    /// Every follower's radius as the filter sees it, m (the body radius, plus the
    /// projection distance for a unicycle).
    pub radius_m: f64,
    /// The gap kept between bodies, m.
    pub margin_m: f64,
    /// γ ∈ (0, 1], per step.
    pub gamma: f64,
}

/// A uniform bucket grid over the bounding box of a point set: counting sort, reused buffers.
#[derive(Clone, Debug, Default)]
pub(crate) struct Grid {
    origin: Vec2,
    inv_cell: f64,
    cell_m: f64,
    cols: usize,
    rows: usize,
    /// `start[c]..start[c + 1]` are the items of cell c.
    start: Vec<u32>,
    next: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<u32>,
}

impl Grid {
    /// Sorts `points` into cells of at least `min_cell_m` (larger when the box would need
    /// more than 4 N + 16 cells).
    pub fn build(&mut self, points: &[Vec2], min_cell_m: f64) {
        let n = points.len();
        self.items.clear();
        self.cell_of.clear();
        if n == 0 {
            (self.cols, self.rows) = (0, 0);
            return;
        }
        let (mut lo, mut hi) = (points[0], points[0]);
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let w = hi - lo;
        let max_cells = (4 * n + 16) as f64;
        let mut cell = min_cell_m.max((w.x + w.y) * 1e-12).max(f64::MIN_POSITIVE);
        loop {
            let cells = ((w.x / cell).floor() + 1.0) * ((w.y / cell).floor() + 1.0);
            if cells <= max_cells {
                break;
            }
            cell *= 2.0;
        }
        self.origin = lo;
        self.cell_m = cell;
        self.inv_cell = 1.0 / cell;
        self.cols = (w.x * self.inv_cell).floor() as usize + 1;
        self.rows = (w.y * self.inv_cell).floor() as usize + 1;
        let cells = self.cols * self.rows;
        // Room for the most cells any build of n points asks for: no allocation once warm.
        if self.start.capacity() < 4 * n + 17 {
            self.start.reserve(4 * n + 17 - self.start.len());
            self.next.reserve(4 * n + 17 - self.next.len());
        }
        crate::buffers::resize(&mut self.start, cells + 1, 0);
        for p in points {
            let c = self.cell_index(*p);
            self.cell_of.push(c as u32);
            self.start[c + 1] += 1;
        }
        for c in 0..cells {
            self.start[c + 1] += self.start[c];
        }
        self.next.clear();
        self.next.extend_from_slice(&self.start[..cells]);
        self.items.resize(n, 0);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.next[c as usize];
            self.items[*slot as usize] = i as u32;
            *slot += 1;
        }
    }

    /// The cell side, m.
    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    #[inline]
    fn coords(&self, p: Vec2) -> (usize, usize) {
        let x = ((p.x - self.origin.x) * self.inv_cell).floor().max(0.0) as usize;
        let y = ((p.y - self.origin.y) * self.inv_cell).floor().max(0.0) as usize;
        (x.min(self.cols - 1), y.min(self.rows - 1))
    }

    #[inline]
    fn cell_index(&self, p: Vec2) -> usize {
        let (x, y) = self.coords(p);
        y * self.cols + x
    }

    /// Calls `f` with every item in the 3 × 3 cells around `p`'s cell (clamped to the grid),
    /// which holds every item closer to `p` than the cell side; in cell order.
    #[inline]
    pub fn for_each_near(&self, p: Vec2, mut f: impl FnMut(usize)) {
        if self.cols == 0 {
            return;
        }
        let (x, y) = self.coords(p);
        for cy in y.saturating_sub(1)..=(y + 1).min(self.rows - 1) {
            let row = cy * self.cols;
            let (a, b) = (row + x.saturating_sub(1), row + (x + 1).min(self.cols - 1));
            for &k in &self.items[self.start[a] as usize..self.start[b + 1] as usize] {
                f(k as usize);
            }
        }
    }
}

/// What one follower's filter did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct PairCounts {
    /// Velocity changed.
    pub active: usize,
    /// No velocity of speed ≤ cap met every constraint (or too many): braked.
    pub infeasible: usize,
}

impl std::ops::Add for PairCounts {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self { active: self.active + o.active, infeasible: self.infeasible + o.infeasible }
    }
}

/// The smallest clearances of one state, m (+∞ when there is no such pair).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairClearance {
    /// min over follower pairs of ‖p_i − p_j‖ − 2r.
    pub followers_m: f64,
    /// min over follower–leader pairs of ‖p_i − x_L‖ − r − r_L.
    pub leaders_m: f64,
}

impl PairClearance {
    /// No pairs.
    pub const NONE: Self = Self { followers_m: f64::INFINITY, leaders_m: f64::INFINITY };

    /// The smaller of the two.
    pub fn min_m(&self) -> f64 {
        self.followers_m.min(self.leaders_m)
    }
}

/// The constraints of one follower (fixed capacity `N`: nothing is allocated).
#[derive(Clone, Copy, Debug)]
struct Constraints<const N: usize> {
    list: [Constraint; N],
    count: usize,
    /// A constraint with no direction (coincident robots): brake.
    degenerate: bool,
}

impl<const N: usize> Constraints<N> {
    #[inline]
    fn new() -> Self {
        Self { list: [Constraint::default(); N], count: 0, degenerate: false }
    }

    /// Keeps `c` unless no velocity within `cap` can break it.
    #[inline]
    fn push(&mut self, c: Constraint, cap: f64) {
        if c.b <= -cap {
            return;
        }
        if self.count < N {
            self.list[self.count] = c;
        }
        self.count += 1;
    }

    #[inline]
    fn as_slice(&self) -> &[Constraint] {
        &self.list[..self.count.min(N)]
    }
}

/// Constraints kept by the first look (most followers have fewer); a follower with more
/// looks again with room for [`MAX_CONSTRAINTS`].
const FEW: usize = 8;

/// The pair filter's state inside [`crate::Coverage`]: parameters and the two grids.
#[derive(Clone, Debug)]
pub(crate) struct PairFilter {
    pub params: PairParams,
    followers: Grid,
    leaders: Grid,
    /// Leader positions at the end of the step (for the clearance after the move).
    leader_end: Vec<Vec2>,
    /// The leaders' speeds over the step.
    leader_speed: Vec<f64>,
}

/// One step's fixed inputs of the per-follower QP.
#[derive(Clone, Copy)]
struct StepInputs<'a> {
    params: PairParams,
    dt_s: f64,
    cap_mps: f64,
    range_ff_m: f64,
    positions: &'a [Vec2],
    leaders: LeaderBodies<'a>,
    leader_speed: &'a [f64],
    barrier_rate: f64,
    min_clearance_m: f64,
}

impl PairFilter {
    pub fn new(params: PairParams) -> Self {
        Self {
            params,
            followers: Grid::default(),
            leaders: Grid::default(),
            leader_end: Vec::new(),
            leader_speed: Vec::new(),
        }
    }

    /// `applied` = every follower's command filtered against the obstacles in `shapes`
    /// (barrier `barrier_rate`, clearance `min_clearance_m`), the other followers and the
    /// leaders, for a step of `dt_s`, limited to `cap_mps` (`None`: no limit but the fastest
    /// command or twice the fastest leader). On the pool for large N; each
    /// follower's result depends only on the inputs, not on the thread count.
    #[allow(clippy::too_many_arguments)]
    pub fn filter(
        &mut self,
        shapes: &Shapes,
        barrier_rate: f64,
        min_clearance_m: f64,
        positions: &[Vec2],
        commands: &[Vec2],
        applied: &mut [Vec2],
        leaders: LeaderBodies<'_>,
        dt_s: f64,
        cap_mps: Option<f64>,
    ) -> PairCounts {
        let params = self.params;
        self.leader_speed.clear();
        self.leader_speed.extend(leaders.velocities_world.iter().map(|v| v.norm()));
        let fastest = self.leader_speed.iter().fold(0.0, |a: f64, &b| a.max(b));
        // No limit given (no model limit, no obstacles): the fastest command, or twice the
        // fastest leader, so that no command is slowed unless a constraint binds.
        let cap_mps = cap_mps.unwrap_or_else(|| {
            let fastest_command = commands.iter().fold(0.0, |a: f64, v| a.max(v.norm_squared())).sqrt();
            fastest_command.max(2.0 * fastest)
        });
        let range_ff_m = 2.0 * params.radius_m + params.margin_m + 2.0 * cap_mps * dt_s;
        // A hair above the range, so that rounding in the cell coordinates loses no pair.
        let widen = 1.0 + 1e-9;
        self.followers.build(positions, range_ff_m * widen);
        let range_fl_m = params.radius_m + leaders.radius_m + params.margin_m + (cap_mps + fastest) * dt_s;
        self.leaders.build(leaders.positions_world, range_fl_m * widen);
        let inputs = StepInputs {
            params,
            dt_s,
            cap_mps,
            range_ff_m,
            positions,
            leaders,
            leader_speed: &self.leader_speed,
            barrier_rate,
            min_clearance_m,
        };
        let (fg, lg) = (&self.followers, &self.leaders);
        let n = positions.len();
        applied
            .par_iter_mut()
            .zip(commands)
            .enumerate()
            .with_min_len(min_split(n, PAR_LEN))
            .map(|(i, (v, v0))| {
                let (w, infeasible) = one(&inputs, shapes, fg, lg, i, *v0);
                *v = w;
                PairCounts { active: usize::from(w != *v0), infeasible: usize::from(infeasible) }
            })
            .reduce(PairCounts::default, |a, b| a + b)
    }

    /// The exact smallest clearances at `positions` (followers) and `leader_positions`.
    pub fn clearance(&mut self, positions: &[Vec2], leader_positions: &[Vec2], leader_radius_m: f64) -> PairClearance {
        let r = self.params.radius_m;
        let start_cell = (2.0 * r + self.params.margin_m).max(1e-9);
        let mut out = PairClearance::NONE;
        if positions.len() >= 2 {
            let mut cell = start_cell;
            loop {
                self.followers.build(positions, cell);
                let c = self.followers.cell_m();
                let grid = &self.followers;
                let best_sq = positions
                    .par_iter()
                    .enumerate()
                    .with_min_len(min_split(positions.len(), PAR_LEN))
                    .map(|(i, p)| {
                        let mut best = f64::INFINITY;
                        grid.for_each_near(*p, |j| {
                            if j != i {
                                best = best.min((p - positions[j]).norm_squared());
                            }
                        });
                        best
                    })
                    .reduce(|| f64::INFINITY, f64::min);
                let one_cell = self.followers.cols == 1 && self.followers.rows == 1;
                let sure = c * (1.0 - 1e-9);
                if best_sq <= sure * sure || one_cell {
                    out.followers_m = best_sq.sqrt() - 2.0 * r;
                    break;
                }
                cell = 2.0 * c;
            }
        }
        if !leader_positions.is_empty() && !positions.is_empty() {
            let mut cell = start_cell + leader_radius_m;
            loop {
                self.leaders.build(leader_positions, cell);
                let c = self.leaders.cell_m();
                let grid = &self.leaders;
                let best_sq = positions
                    .par_iter()
                    .with_min_len(min_split(positions.len(), PAR_LEN))
                    .map(|p| {
                        let mut best = f64::INFINITY;
                        grid.for_each_near(*p, |k| best = best.min((p - leader_positions[k]).norm_squared()));
                        best
                    })
                    .reduce(|| f64::INFINITY, f64::min);
                let one_cell = self.leaders.cols == 1 && self.leaders.rows == 1;
                let sure = c * (1.0 - 1e-9);
                if best_sq <= sure * sure || one_cell {
                    out.leaders_m = best_sq.sqrt() - r - leader_radius_m;
                    break;
                }
                cell = 2.0 * c;
            }
        }
        out
    }

    /// [`Self::clearance`] after a step: leaders at `position + dt_s · velocity`.
    pub fn clearance_after(&mut self, positions: &[Vec2], leaders: LeaderBodies<'_>, dt_s: f64) -> PairClearance {
        let mut end = std::mem::take(&mut self.leader_end);
        end.clear();
        end.extend(leaders.positions_world.iter().zip(leaders.velocities_world).map(|(x, v)| x + v * dt_s));
        let out = self.clearance(positions, &end, leaders.radius_m);
        self.leader_end = end;
        out
    }
}

/// One follower's filtered velocity, and whether it braked.
#[inline]
fn one(inp: &StepInputs<'_>, shapes: &Shapes, fg: &Grid, lg: &Grid, i: usize, v0: Vec2) -> (Vec2, bool) {
    let few = collect::<FEW>(inp, shapes, fg, lg, i);
    if few.count <= FEW {
        return resolve::<FEW, { FEW + 4 }>(&few, v0, inp.cap_mps);
    }
    let all = collect::<MAX_CONSTRAINTS>(inp, shapes, fg, lg, i);
    resolve::<MAX_CONSTRAINTS, MAX_VERTICES>(&all, v0, inp.cap_mps)
}

/// Every constraint of follower `i` that a velocity within the cap could break.
#[inline]
fn collect<const N: usize>(inp: &StepInputs<'_>, shapes: &Shapes, fg: &Grid, lg: &Grid, i: usize) -> Constraints<N> {
    let (p, cap) = (inp.positions[i], inp.cap_mps);
    let mut cons = Constraints::<N>::new();
    shapes.for_each_within(p, |s, v_o| {
        cons.push(Constraint::barrier(s, v_o, inp.barrier_rate, inp.min_clearance_m), cap);
    });
    let pr = inp.params;
    let s_ff = 2.0 * pr.radius_m + pr.margin_m;
    let range_sq = inp.range_ff_m * inp.range_ff_m;
    let half = pr.gamma / (4.0 * inp.dt_s);
    fg.for_each_near(p, |j| {
        if j == i {
            return;
        }
        let d = p - inp.positions[j];
        let d2 = d.norm_squared();
        if d2 >= range_sq {
            return;
        }
        if d2 == 0.0 {
            cons.degenerate = true;
            return;
        }
        let len = d2.sqrt();
        let h = d2 - s_ff * s_ff;
        cons.push(Constraint { n: d / len, b: -half * h / len }, cap);
    });
    let s_fl = pr.radius_m + inp.leaders.radius_m + pr.margin_m;
    let full = pr.gamma / (2.0 * inp.dt_s);
    lg.for_each_near(p, |k| {
        let d = p - inp.leaders.positions_world[k];
        let reach = s_fl + (cap + inp.leader_speed[k]) * inp.dt_s;
        let d2 = d.norm_squared();
        if d2 >= reach * reach {
            return;
        }
        if d2 == 0.0 {
            cons.degenerate = true;
            return;
        }
        let len = d2.sqrt();
        let n = d / len;
        let h = d2 - s_fl * s_fl;
        cons.push(Constraint { n, b: n.dot(&inp.leaders.velocities_world[k]) - full * h / len }, cap);
    });
    cons
}

/// The command itself when it meets every constraint within the cap, else the QP's answer,
/// else zero (braked, `true`).
#[inline]
fn resolve<const N: usize, const V: usize>(cons: &Constraints<N>, v0: Vec2, cap: f64) -> (Vec2, bool) {
    if cons.degenerate || cons.count > N {
        return (Vec2::zeros(), true);
    }
    let list = cons.as_slice();
    let rounding = 1.0 + 8.0 * f64::EPSILON;
    if v0.norm_squared() <= cap * cap * rounding && list.iter().all(|c| c.holds(v0)) {
        return (v0, false);
    }
    match solve_in::<V>(list, v0, cap) {
        Some(v) => (v, false),
        None => (Vec2::zeros(), true),
    }
}

/// Vertices a clipped polygon can have: the box's 4 plus one per constraint.
const MAX_VERTICES: usize = MAX_CONSTRAINTS + 4;

/// A convex polygon with fixed capacity `V`, counter-clockwise.
#[derive(Clone, Copy)]
struct Poly<const V: usize> {
    v: [Vec2; V],
    len: usize,
}

impl<const V: usize> Poly<V> {
    fn square(half_m: f64) -> Self {
        let mut v = [Vec2::zeros(); V];
        v[..4].copy_from_slice(&[
            Vec2::new(-half_m, -half_m),
            Vec2::new(half_m, -half_m),
            Vec2::new(half_m, half_m),
            Vec2::new(-half_m, half_m),
        ]);
        Self { v, len: 4 }
    }

    /// Keeps the part where `n·w ≥ b` (Sutherland–Hodgman against one line).
    fn clip(&self, c: &Constraint, out: &mut Poly<V>) {
        out.len = 0;
        for k in 0..self.len {
            let (a, b) = (self.v[k], self.v[(k + 1) % self.len]);
            let (fa, fb) = (c.n.dot(&a) - c.b, c.n.dot(&b) - c.b);
            if fa >= 0.0 {
                out.v[out.len] = a;
                out.len += 1;
            }
            if (fa >= 0.0) != (fb >= 0.0) {
                let t = fa / (fa - fb);
                out.v[out.len] = a + (b - a) * t;
                out.len += 1;
            }
        }
    }

    /// The point of the polygon nearest `q`.
    fn closest(&self, q: Vec2) -> Vec2 {
        if self.len == 1 {
            return self.v[0];
        }
        let inside = (0..self.len).all(|k| cross(self.v[(k + 1) % self.len] - self.v[k], q - self.v[k]) >= 0.0);
        if inside && self.len >= 3 {
            return q;
        }
        let mut best = (f64::INFINITY, q);
        for k in 0..self.len {
            let (a, b) = (self.v[k], self.v[(k + 1) % self.len]);
            let e = b - a;
            let e2 = e.norm_squared();
            let t = if e2 > 0.0 { ((q - a).dot(&e) / e2).clamp(0.0, 1.0) } else { 0.0 };
            let x = a + e * t;
            let d2 = (x - q).norm_squared();
            if d2 < best.0 {
                best = (d2, x);
            }
        }
        best.1
    }
}

/// The velocity nearest `v0` meeting every constraint `n·w ≥ b`, moved towards the slowest
/// such velocity until its speed is at most `cap`; `None` when no velocity of speed ≤ cap
/// meets them all. Exact up to rounding: the feasible set within a square of half-side
/// `cap + ‖v0‖` (which holds both projections whenever the slowest is within `cap`, the
/// projection onto a convex set being non-expansive) is built by clipping, then projected on.
#[cfg(test)]
pub(crate) fn solve(constraints: &[Constraint], v0: Vec2, cap: f64) -> Option<Vec2> {
    assert!(constraints.len() <= MAX_CONSTRAINTS, "at most MAX_CONSTRAINTS constraints");
    solve_in::<MAX_VERTICES>(constraints, v0, cap)
}

/// [`solve`] with room for `V − 4 ≥ constraints.len()` constraints.
#[inline]
fn solve_in<const V: usize>(constraints: &[Constraint], v0: Vec2, cap: f64) -> Option<Vec2> {
    let half = cap + v0.norm();
    let (mut a, mut b) = (Poly::<V>::square(half), Poly::<V>::square(half));
    for c in constraints {
        a.clip(c, &mut b);
        if b.len == 0 {
            return None;
        }
        std::mem::swap(&mut a, &mut b);
    }
    let inner = a.closest(Vec2::zeros());
    if inner.norm_squared() > cap * cap * (1.0 + 1e-12) {
        return None;
    }
    let v = a.closest(v0);
    Some(herd_core::geom::limit_norm_towards(inner, v, cap))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn constraint(angle_rad: f64, b: f64) -> Constraint {
        Constraint { n: Vec2::new(angle_rad.cos(), angle_rad.sin()), b }
    }

    #[test]
    fn the_grid_finds_every_point_within_a_cell() {
        let pts: Vec<Vec2> =
            (0..200).map(|k| Vec2::new((k as f64 * 0.37).sin() * 5.0, (k as f64 * 0.71).cos())).collect();
        let mut g = Grid::default();
        g.build(&pts, 0.3);
        let c = g.cell_m();
        assert!(c >= 0.3);
        for (i, p) in pts.iter().enumerate() {
            let mut seen = vec![false; pts.len()];
            g.for_each_near(*p, |j| seen[j] = true);
            for (j, q) in pts.iter().enumerate() {
                if (p - q).norm() < c {
                    assert!(seen[j], "{i} {j}");
                }
            }
        }
    }

    #[test]
    fn solve_agrees_with_the_exact_2d_programme() {
        // v.x ≥ 0 and v.y ≥ 0 from (−1, −2): the origin; within a cap of 10.
        let c = [constraint(0.0, 0.0), constraint(std::f64::consts::FRAC_PI_2, 0.0)];
        assert!(solve(&c, Vec2::new(-1.0, -2.0), 10.0).unwrap().norm() < 1e-15);
        assert_eq!(solve(&c, Vec2::new(-1.0, 2.0), 10.0).unwrap(), Vec2::new(0.0, 2.0));
        // Contradicting: none.
        assert_eq!(solve(&[constraint(0.0, 1.0), constraint(std::f64::consts::PI, 1.0)], Vec2::zeros(), 10.0), None);
        // Feasible only faster than the cap: none.
        assert_eq!(solve(&[constraint(0.0, 2.0)], Vec2::zeros(), 1.0), None);
    }

    proptest! {
        /// The clipping solver gives the QP's exact answer (`qp::closest_feasible`), then
        /// the same speed limiting.
        #[test]
        fn solve_matches_the_vertex_enumeration(
            cons in prop::collection::vec((-3.2f64..3.2, -5.0f64..0.5), 1..8),
            v0 in (-20.0f64..20.0, -20.0f64..20.0),
            cap in 0.5f64..30.0,
        ) {
            let c: Vec<Constraint> = cons.iter().map(|&(a, b)| constraint(a, b)).collect();
            let v0 = Vec2::new(v0.0, v0.1);
            let exact = super::super::qp::closest_feasible(v0, &c);
            let inner = super::super::qp::closest_feasible(Vec2::zeros(), &c);
            match (solve(&c, v0, cap), exact, inner) {
                (Some(v), Some(e), Some(i)) => {
                    let want = herd_core::geom::limit_norm_towards(i, e, cap);
                    prop_assert!((v - want).norm() < 1e-7 * (1.0 + want.norm()), "{v} vs {want}");
                    prop_assert!(c.iter().all(|k| k.n.dot(&v) >= k.b - 1e-9));
                    prop_assert!(v.norm() <= cap * (1.0 + 1e-12));
                }
                (None, _, Some(i)) => prop_assert!(i.norm() > cap * (1.0 - 1e-9), "{i} within {cap}"),
                (None, None, None) => {}
                (got, e, i) => prop_assert!(false, "{got:?} {e:?} {i:?}"),
            }
        }
    }
}
