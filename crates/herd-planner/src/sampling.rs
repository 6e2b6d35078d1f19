//! What the sampling planners (`rrt-star`, [`crate::rrt`]; `prm`, [`crate::prm`]) share:
//! the free-space test on the exact geometry, the seeded sampler, a bucket grid for nearest
//! neighbours, the post-processing of a found path, and the budget error.
//!
//! **Free space.** No grid: every test is an exact distance query on the world's obstacle
//! shapes ([`World::segment_distance`]). A sampled point is free when it lies inside the
//! bounds and at least `clearance_m + margin_m` from every obstacle; a segment between two
//! sampled points is free when it does (the bounds are convex, so its ends being inside is
//! enough). Start and goal need only keep `clearance_m`; a segment from one of them keeps
//! `clearance_m + margin_m` or, when that end is nearer an obstacle, that end's own distance
//! (at least `clearance_m`), as the grid planners' end connections do. No segment may touch
//! an obstacle, even with zero clearance. The extra `margin_m` is the same room the grid
//! keeps for the spline to bow around the path without losing clearance.
//!
//! **Seeding.** Every draw comes from [`herd_core::rng::seeded_stream`]`(seed, Stream::Misc)`
//! with the seed of [`crate::PlannerConfig::seed`] (set from `sim.seed`): the same seed
//! gives the same path, bit for bit.
//!
//! **Post-processing**. The tree or roadmap path is shortcut by line of sight,
//! then pulled taut: each interior vertex moves towards the midpoint of its neighbours as far
//! as both its segments stay free (bisection), which never lengthens the path; the path is
//! shortcut again, each segment split in two, and the pull repeated (three levels in all).
//! Last, the segments are divided into pieces of at most `resolution_m`, so that the shared
//! smoothing ([`crate::smooth()`]) has intermediate points to put back where the spline bows
//! into an obstacle, exactly as with a grid path.

use crate::config::PlannerConfig;
use crate::grid::check_endpoints;
use crate::smooth::shortcut_by;
use herd_core::rng::{ChaCha8Rng, Stream, seeded_stream};
use herd_core::{Aabb2, PlanError, PlanningProblem, Vec2, World};
use rand::Rng;
use std::sync::Arc;

/// How often the post-processing splits the segments and pulls the path taut again.
const TAUT_LEVELS: usize = 3;
/// Rounds of vertex pulling per level (fewer when no vertex moves).
const TAUT_ROUNDS: usize = 6;
/// Bisection steps when a vertex cannot move all the way to its neighbours' midpoint.
const TAUT_BISECTIONS: usize = 8;

/// The sampling planners' error when the budget ran out: no path was found within
/// `planner.max_samples` draws. Carried as the source of [`PlanError::Planner`] (the
/// variant herd-core has for a planner's own error); downcast it to read the numbers.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "no path found within planner.max_samples = {max_samples} samples ({nodes} collision-free nodes kept); \
     raise planner.max_samples or planner.{other_key}"
)]
pub struct SampleBudgetExhausted {
    /// The planner kind, `rrt-star` or `prm`.
    pub kind: &'static str,
    /// `planner.max_samples`.
    pub max_samples: usize,
    /// Nodes when the planner gave up: of the tree (the start and the samples kept) or of
    /// the roadmap (start, goal and the free samples).
    pub nodes: usize,
    /// The other key that helps: `step_m` (RRT*) or `neighbours` (PRM).
    pub other_key: &'static str,
}

impl SampleBudgetExhausted {
    /// As a [`PlanError::Planner`].
    pub fn into_plan_error(self) -> PlanError {
        PlanError::Planner { kind: self.kind.to_owned(), source: Arc::new(self) }
    }
}

/// The sampling planners' parameters, read from `[planner]` (validated).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SamplingParams {
    pub max_samples: usize,
    pub step_m: f64,
    pub neighbours: usize,
    pub goal_bias: f64,
    pub margin_m: f64,
    pub resolution_m: f64,
    pub seed: u64,
}

impl SamplingParams {
    pub fn from_config(cfg: &PlannerConfig) -> Result<Self, PlanError> {
        cfg.validate_parameters().map_err(crate::config_error)?;
        Ok(Self {
            max_samples: cfg.max_samples,
            step_m: cfg.step_m,
            neighbours: cfg.neighbours,
            goal_bias: cfg.goal_bias,
            margin_m: cfg.margin_m,
            resolution_m: cfg.resolution_m,
            seed: cfg.seed,
        })
    }

    /// The seeded stream of this planner's draws.
    pub fn rng(&self) -> ChaCha8Rng {
        seeded_stream(self.seed, Stream::Misc)
    }
}

/// The collision test of the sampling planners (see the module docs).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FreeSpace<'a> {
    world: &'a World,
    start: Vec2,
    goal: Vec2,
    /// What a segment from the start keeps (at most `keep_m`).
    start_keep_m: f64,
    /// What a segment to the goal keeps (at most `keep_m`).
    goal_keep_m: f64,
    /// What every other segment and every sampled point keeps: clearance + margin.
    keep_m: f64,
}

impl<'a> FreeSpace<'a> {
    /// The free space of `problem` with the extra `margin_m`; start and goal must have been
    /// checked ([`check_endpoints`]).
    pub fn new(problem: &PlanningProblem<'a>, margin_m: f64) -> Self {
        let keep_m = problem.clearance_m + margin_m;
        // An end closer than clearance + margin keeps what it has (less a hair, so that the
        // segment distance's round-off cannot fail its own end), never less than the clearance.
        let end_keep = |p: Vec2| (problem.world.distance(p) - 1e-9).clamp(problem.clearance_m, keep_m);
        Self {
            world: problem.world,
            start: problem.start,
            goal: problem.goal,
            start_keep_m: end_keep(problem.start),
            goal_keep_m: end_keep(problem.goal),
            keep_m,
        }
    }

    pub fn bounds(&self) -> Aabb2 {
        self.world.bounds()
    }

    /// `p` with its distance to the nearest obstacle (exact, 0 inside one).
    pub fn probe(&self, p: Vec2) -> Probe {
        Probe { p, clearance_m: self.world.distance(p) }
    }

    /// `p` as a sampled node, if it may be one: inside the bounds and `clearance_m + margin_m`
    /// from every obstacle (and never on one).
    pub fn sample(&self, p: Vec2) -> Option<Probe> {
        let probe = self.probe(p);
        let free = self.world.bounds().contains(p) && probe.clearance_m >= self.keep_m && probe.clearance_m > 0.0;
        free.then_some(probe)
    }

    /// [`FreeSpace::segment_is_free`] for two probed points, without a segment query when
    /// their clearances prove it: every point of `[a, b]` of length `L` is within `L/2` of an
    /// end, so it keeps at least `(a.clearance + b.clearance − L)/2` from every obstacle.
    pub fn edge_is_free(&self, a: Probe, b: Probe) -> bool {
        let lower_bound_m = 0.5 * (a.clearance_m + b.clearance_m - (b.p - a.p).norm());
        // The bound is met with room for round-off; the ends' own rules only ask for less.
        if lower_bound_m >= self.keep_m + 1e-9 && lower_bound_m > 0.0 {
            let bounds = self.world.bounds();
            return bounds.contains(a.p) && bounds.contains(b.p);
        }
        self.segment_is_free(a.p, b.p)
    }

    /// True when the segment `[a, b]` keeps its clearance (see the module docs).
    pub fn segment_is_free(&self, a: Vec2, b: Vec2) -> bool {
        let mut keep_m = self.keep_m;
        if a == self.start || b == self.start {
            keep_m = keep_m.min(self.start_keep_m);
        }
        if a == self.goal || b == self.goal {
            keep_m = keep_m.min(self.goal_keep_m);
        }
        self.segment_keeps(a, b, keep_m)
    }

    fn segment_keeps(&self, a: Vec2, b: Vec2, keep_m: f64) -> bool {
        let bounds = self.world.bounds();
        if !(bounds.contains(a) && bounds.contains(b)) {
            return false;
        }
        let d = self.world.segment_distance(a, b);
        d >= keep_m && d > 0.0
    }
}

/// A point and its exact distance to the nearest obstacle, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Probe {
    pub p: Vec2,
    pub clearance_m: f64,
}

/// Uniform draws over the world's bounds.
pub(crate) fn uniform_point(rng: &mut ChaCha8Rng, bounds: Aabb2) -> Vec2 {
    let e = bounds.extents();
    let (u, v): (f64, f64) = (rng.random(), rng.random());
    // `u·e` < e, and the sum is clamped against round-off so that the point stays inside.
    Vec2::new((bounds.min.x + u * e.x).min(bounds.max.x), (bounds.min.y + v * e.y).min(bounds.max.y))
}

/// A node of a tree or roadmap: an index into a [`PointIndex`] (typed, so that it cannot be
/// mixed with other indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) struct NodeId(u32);

impl NodeId {
    pub fn new(index: usize) -> Self {
        Self(u32::try_from(index).expect("at most MAX_SAMPLES + 2 < 2³² nodes"))
    }

    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Points in a uniform bucket grid over the world's bounds, for nearest-neighbour queries.
///
/// The bucket size is chosen from the expected number of points and of neighbours asked for
/// (see [`PointIndex::new`]). Queries search rings of buckets outwards and stop as soon as no
/// unvisited bucket can hold a nearer point; ties are broken by node order, so results do
/// not depend on anything but the inserted points.
#[derive(Clone, Debug)]
pub(crate) struct PointIndex {
    origin: Vec2,
    bucket_m: f64,
    nx: usize,
    ny: usize,
    buckets: Vec<Vec<NodeId>>,
    points: Vec<Vec2>,
    clearances_m: Vec<f64>,
}

impl PointIndex {
    /// An empty index over `bounds` sized for about `expected` points and queries for the
    /// `k` nearest: about `k/2` points (at least 2) share a bucket, so that the `k` nearest
    /// are mostly found in the 3 × 3 buckets around the query.
    pub fn new(bounds: Aabb2, expected: usize, k: usize) -> Self {
        let e = bounds.extents();
        let area = e.x * e.y;
        let per_bucket = (k as f64 / 2.0).max(2.0);
        let bucket_m = (per_bucket * area / expected.max(1) as f64).sqrt().max(1e-6 * e.x.max(e.y));
        // At most about a million buckets whatever the bounds' shape.
        let bucket_m = bucket_m.max((area / 1e6).sqrt());
        let nx = ((e.x / bucket_m).ceil() as usize).max(1);
        let ny = ((e.y / bucket_m).ceil() as usize).max(1);
        Self {
            origin: bounds.min,
            bucket_m,
            nx,
            ny,
            buckets: vec![Vec::new(); nx * ny],
            points: Vec::new(),
            clearances_m: Vec::new(),
        }
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn position(&self, id: NodeId) -> Vec2 {
        self.points[id.index()]
    }

    pub fn probe(&self, id: NodeId) -> Probe {
        Probe { p: self.points[id.index()], clearance_m: self.clearances_m[id.index()] }
    }

    fn bucket_of(&self, p: Vec2) -> (usize, usize) {
        let fx = ((p.x - self.origin.x) / self.bucket_m).floor().clamp(0.0, (self.nx - 1) as f64);
        let fy = ((p.y - self.origin.y) / self.bucket_m).floor().clamp(0.0, (self.ny - 1) as f64);
        (fx as usize, fy as usize)
    }

    /// Adds a probed point and returns its id (ids count up from 0).
    pub fn insert(&mut self, probe: Probe) -> NodeId {
        let id = NodeId::new(self.points.len());
        let (ix, iy) = self.bucket_of(probe.p);
        self.buckets[iy * self.nx + ix].push(id);
        self.points.push(probe.p);
        self.clearances_m.push(probe.clearance_m);
        id
    }

    /// The node nearest to `p` (`None` when empty).
    pub fn nearest(&self, p: Vec2, scratch: &mut Vec<(f64, NodeId)>) -> Option<NodeId> {
        self.k_nearest(p, 1, scratch);
        scratch.first().map(|&(_, id)| id)
    }

    /// The `k` nodes nearest to `p` with their squared distances, nearest first, into `out`.
    pub fn k_nearest(&self, p: Vec2, k: usize, out: &mut Vec<(f64, NodeId)>) {
        out.clear();
        if k == 0 || self.points.is_empty() {
            return;
        }
        let order = |a: &(f64, NodeId), b: &(f64, NodeId)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        let (cx, cy) = self.bucket_of(p);
        let last_ring = self.nx.max(self.ny);
        for r in 0..=last_ring {
            self.visit_ring(cx, cy, r, |id| out.push(((self.points[id.index()] - p).norm_squared(), id)));
            if out.len() >= k {
                // Points in rings beyond `r` are more than r·bucket_m away.
                let reach = r as f64 * self.bucket_m;
                let (_, kth, _) = out.select_nth_unstable_by(k - 1, order);
                if kth.0 <= reach * reach {
                    break;
                }
            }
        }
        if out.len() > k {
            out.select_nth_unstable_by(k - 1, order);
            out.truncate(k);
        }
        out.sort_unstable_by(order);
    }

    /// Calls `f` for every node in the buckets at Chebyshev distance `r` from `(cx, cy)`
    /// (the ring's border only: its rows at `cy ± r` and its columns at `cx ± r`).
    fn visit_ring(&self, cx: usize, cy: usize, r: usize, mut f: impl FnMut(NodeId)) {
        let mut bucket = |ix: usize, iy: usize| self.buckets[iy * self.nx + ix].iter().copied().for_each(&mut f);
        let (x0, x1) = (cx.saturating_sub(r), (cx + r).min(self.nx - 1));
        if r == 0 {
            bucket(cx, cy);
            return;
        }
        for iy in [cy.checked_sub(r), Some(cy + r).filter(|&y| y < self.ny)].into_iter().flatten() {
            (x0..=x1).for_each(|ix| bucket(ix, iy));
        }
        let (y0, y1) = (cy.saturating_sub(r - 1), (cy + r - 1).min(self.ny - 1));
        for ix in [cx.checked_sub(r), Some(cx + r).filter(|&x| x < self.nx)].into_iter().flatten() {
            (y0..=y1).for_each(|iy| bucket(ix, iy));
        }
    }
}

/// What both sampling planners do around their search: check the ends, take the straight
/// segment when it is free, else run `search` (a path start → goal whose segments are free,
/// or the number of nodes it had when it gave up), and [`refine`] what it found.
pub(crate) fn plan_sampled(
    problem: &PlanningProblem<'_>,
    params: &SamplingParams,
    kind: &'static str,
    other_key: &'static str,
    search: impl FnOnce(&FreeSpace<'_>) -> Result<Vec<Vec2>, usize>,
) -> Result<Vec<Vec2>, PlanError> {
    check_endpoints(problem.world, problem.start, problem.goal, problem.clearance_m)?;
    let space = FreeSpace::new(problem, params.margin_m);
    if space.segment_is_free(problem.start, problem.goal) {
        return Ok(densify(&[problem.start, problem.goal], params.resolution_m));
    }
    match search(&space) {
        Ok(path) => Ok(refine(&space, &path, params.resolution_m)),
        Err(nodes) => {
            Err(SampleBudgetExhausted { kind, max_samples: params.max_samples, nodes, other_key }.into_plan_error())
        }
    }
}

/// Shortcuts, pulls taut and densifies a collision-free path (see the module docs). The ends
/// are kept exactly; every returned segment is free.
fn refine(space: &FreeSpace<'_>, path: &[Vec2], spacing_m: f64) -> Vec<Vec2> {
    let mut pts = shortcut(space, path);
    for level in 0..TAUT_LEVELS {
        if level > 0 {
            pts = split_segments(&pts);
        }
        pull_taut(space, &mut pts);
        pts = shortcut(space, &pts);
    }
    densify(&pts, spacing_m)
}

fn shortcut(space: &FreeSpace<'_>, path: &[Vec2]) -> Vec<Vec2> {
    shortcut_by(path, |a, b| space.segment_is_free(a, b)).into_iter().map(|i| path[i]).collect()
}

/// Every segment split at its midpoint (both halves of a free segment are free).
fn split_segments(pts: &[Vec2]) -> Vec<Vec2> {
    let mut out = Vec::with_capacity(2 * pts.len());
    for w in pts.windows(2) {
        out.push(w[0]);
        out.push(0.5 * (w[0] + w[1]));
    }
    out.extend(pts.last());
    out
}

/// Moves each interior vertex towards the midpoint of its neighbours as far as its two
/// segments stay free. `|a − p| + |p − b|` is convex in `p` and smallest on `[a, b]`, where
/// the midpoint lies, so no move lengthens the path.
fn pull_taut(space: &FreeSpace<'_>, pts: &mut [Vec2]) {
    for _ in 0..TAUT_ROUNDS {
        let mut moved = false;
        for i in 1..pts.len().saturating_sub(1) {
            let (a, v, b) = (pts[i - 1], pts[i], pts[i + 1]);
            let target = 0.5 * (a + b);
            if (target - v).norm() < 1e-6 {
                continue;
            }
            let at = |t: f64| v + t * (target - v);
            let ok = |t: f64| space.segment_is_free(a, at(t)) && space.segment_is_free(at(t), b);
            let t = if ok(1.0) {
                1.0
            } else {
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..TAUT_BISECTIONS {
                    let mid = 0.5 * (lo + hi);
                    if ok(mid) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                lo
            };
            if t > 0.0 {
                pts[i] = at(t);
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
}

/// The polyline with every segment divided into equal pieces of at most `spacing_m`.
fn densify(pts: &[Vec2], spacing_m: f64) -> Vec<Vec2> {
    let mut out = Vec::new();
    for w in pts.windows(2) {
        let pieces = ((w[1] - w[0]).norm() / spacing_m).ceil().clamp(1.0, 1e6) as usize;
        out.extend((0..pieces).map(|k| w[0] + (k as f64 / pieces as f64) * (w[1] - w[0])));
    }
    out.extend(pts.last());
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{circle, v};
    use proptest::prelude::*;

    fn brute_k_nearest(points: &[Vec2], p: Vec2, k: usize) -> Vec<(f64, NodeId)> {
        let mut all: Vec<(f64, NodeId)> =
            points.iter().enumerate().map(|(i, q)| ((q - p).norm_squared(), NodeId(i as u32))).collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        all.truncate(k);
        all
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn bucket_grid_k_nearest_equals_brute_force(
            points in proptest::collection::vec((0.0..30.0f64, -5.0..5.0f64), 1..300),
            q in (0.0..30.0f64, -5.0..5.0f64),
            k in 1usize..20,
            expected in 1usize..1000,
        ) {
            let bounds = Aabb2::new(v(0.0, -5.0), v(30.0, 5.0));
            let mut index = PointIndex::new(bounds, expected, k);
            let pts: Vec<Vec2> = points.iter().map(|&(x, y)| v(x, y)).collect();
            for p in &pts {
                index.insert(Probe { p: *p, clearance_m: 0.0 });
            }
            let mut out = Vec::new();
            index.k_nearest(v(q.0, q.1), k, &mut out);
            prop_assert_eq!(out, brute_k_nearest(&pts, v(q.0, q.1), k));
        }
    }

    #[test]
    fn refine_never_lengthens_and_keeps_segments_free() {
        let world = World::new(Aabb2::new(v(0.0, -5.0), v(20.0, 5.0)), vec![circle(10.0, 0.0, 1.0)]).unwrap();
        let problem = PlanningProblem { world: &world, start: v(1.0, 0.0), goal: v(19.0, 0.0), clearance_m: 0.5 };
        let space = FreeSpace::new(&problem, 0.03);
        // A wide detour above the disk.
        let path = [v(1.0, 0.0), v(5.0, 4.0), v(10.0, 4.5), v(15.0, 4.0), v(19.0, 0.0)];
        let length = |p: &[Vec2]| p.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>();
        let refined = refine(&space, &path, 0.05);
        assert_eq!(refined.first(), Some(&problem.start));
        assert_eq!(refined.last(), Some(&problem.goal));
        for w in refined.windows(2) {
            assert!(space.segment_is_free(w[0], w[1]), "{w:?}");
            assert!((w[1] - w[0]).norm() <= 0.05 + 1e-12);
        }
        // The taut path over the disk of radius 1.53: tangents and an arc, about 18.27 m.
        let taut = {
            let (r, d) = (1.53f64, 9.0f64);
            let tangent = (d * d - r * r).sqrt();
            let arc = r * (std::f64::consts::PI - 2.0 * (tangent / d).atan());
            2.0 * tangent + arc
        };
        assert!(length(&refined) < length(&path));
        assert!(length(&refined) < taut * 1.005, "{} vs {taut}", length(&refined));
    }

    #[test]
    fn end_segments_keep_only_the_clearance() {
        let world = World::new(Aabb2::new(v(0.0, -5.0), v(20.0, 5.0)), vec![circle(10.0, 0.0, 1.0)]).unwrap();
        let problem = PlanningProblem { world: &world, start: v(8.49, 0.0), goal: v(19.0, 0.0), clearance_m: 0.5 };
        let space = FreeSpace::new(&problem, 0.03);
        // The start is 0.51 m from the disk: free for its own segments, not as a sample.
        assert!(space.sample(problem.start).is_none());
        assert!(space.segment_is_free(problem.start, v(8.49, -3.0)));
        assert!(!space.segment_is_free(v(8.49, -0.1), v(8.49, -3.0)));
        // Its segments keep what it has: not one that passes nearer the disk.
        assert!(!space.segment_is_free(problem.start, v(8.495, -0.3)));
        // Outside the bounds or through the disk: never.
        assert!(!space.segment_is_free(v(1.0, 0.0), v(21.0, 0.0)));
        let zero = PlanningProblem { clearance_m: 0.0, ..problem };
        assert!(!FreeSpace::new(&zero, 0.0).segment_is_free(v(1.0, 1.0), v(19.0, 1.0)));
        assert!(FreeSpace::new(&zero, 0.0).sample(v(10.0, 0.0)).is_none());
        assert!(FreeSpace::new(&zero, 0.0).sample(v(10.0, 1.0)).is_none());
        assert!(FreeSpace::new(&zero, 0.0).sample(v(10.0, 1.1)).is_some());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn edge_test_by_clearances_agrees_with_the_segment_query(
            a in (0.0..20.0f64, -5.0..5.0f64),
            b in (0.0..20.0f64, -5.0..5.0f64),
        ) {
            let world = World::new(
                Aabb2::new(v(0.0, -5.0), v(20.0, 5.0)),
                vec![circle(10.0, 0.0, 1.0), crate::test_util::rect(4.0, 3.0, 1.0, 0.5)],
            )
            .unwrap();
            let problem = PlanningProblem { world: &world, start: v(0.5, 0.0), goal: v(19.5, 0.0), clearance_m: 0.5 };
            let space = FreeSpace::new(&problem, 0.03);
            let (pa, pb) = (space.probe(v(a.0, a.1)), space.probe(v(b.0, b.1)));
            prop_assert_eq!(space.edge_is_free(pa, pb), space.segment_is_free(pa.p, pb.p));
        }
    }

    #[test]
    fn budget_error_names_the_keys() {
        let e = SampleBudgetExhausted { kind: "rrt-star", max_samples: 50, nodes: 7, other_key: "step_m" };
        assert_eq!(
            e.clone().into_plan_error().to_string(),
            "planner `rrt-star` failed: no path found within planner.max_samples = 50 samples (7 collision-free \
             nodes kept); raise planner.max_samples or planner.step_m"
        );
    }
}
