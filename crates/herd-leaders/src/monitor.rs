//! Cheap per-step health checks of the ladder: strains against the Lemma's bound, mesh
//! convexity and area, obstacle clearance, springs crossing obstacles, the safety filter's
//! activity, head centre, non-finite state.
//!
//! **Springs crossing an obstacle.** Every leader keeps at least its clearance d_k from every
//! obstacle, so a spring of length ℓ between leaders a and b can touch one only if
//! `d_a + d_b ≤ ℓ` (a point of the segment touching the obstacle is within d_a of a and d_b of
//! b, and those two distances add up to ℓ). The clearances come from the leaders' own sensors
//! (capped at R_s when nothing is sensed, a lower bound then), which the clearance monitor
//! computes anyway; only the springs that fail this test are checked exactly, against the
//! obstacles whose bounding box meets the spring's ([`herd_core::Obstacle::segment_distance`]).
//! Away from obstacles that costs one addition and comparison per spring.

use crate::config::LeadersConfig;
use crate::forces::sense_obstacles;
use crate::topology::Ladder;
use herd_core::geom::{min_corner_cross, signed_area};
use herd_core::{Aabb2, Vec2, World};

/// The Lemma's strain bound `e* = (2 − √2)/(2 + √2) = 3 − 2√2 ≈ 0.171573`: with every
/// |strain| below it no spring triangle degenerates, so every mesh stays strictly convex
/// (MATH.md §3).
pub const LEMMA_STRAIN_BOUND: f64 = 3.0 - 2.0 * std::f64::consts::SQRT_2;

/// The exact convexity threshold with both diagonals, `2 − √3 ≈ 0.267949` (MATH.md §3): the
/// Lemma's bound is sufficient, this one is tight.
pub const EXACT_CONVEXITY_STRAIN: f64 = 0.267_949_192_431_122_7;

/// Monitors of the network, refreshed after every step (and at construction).
///
/// Violations are never silent: each step that breaks the strain bound or leaves a mesh
/// non-convex is counted, and the peaks over the whole run are kept.
#[derive(Clone, Debug, PartialEq)]
pub struct NetworkMonitor {
    steps: u64,
    strain: Vec<f64>,
    max_abs_strain: f64,
    max_strain_edge: usize,
    strain_violation_edges: usize,
    strain_violation_steps: u64,
    peak_abs_strain: f64,
    mesh_area: Vec<f64>,
    mesh_min_cross: Vec<f64>,
    non_convex_meshes: usize,
    non_convex_steps: u64,
    min_mesh_cross_seen: f64,
    min_obstacle_distance_m: f64,
    closest_leader: Option<usize>,
    min_obstacle_distance_seen_m: f64,
    min_clearance_violation_steps: u64,
    /// Per leader: distance to the nearest sensed obstacle, at most R_s (a lower bound on the
    /// true distance; R_s when nothing is sensed).
    clearance_lower_bound_m: Vec<f64>,
    max_rest_length_m: f64,
    springs_crossing: usize,
    spring_crossing_steps: u64,
    first_crossing: Option<(u64, usize)>,
    barrier_active_leaders: usize,
    barrier_activations: u64,
    barrier_steps: u64,
    head_center: Vec2,
    non_finite: Option<(usize, &'static str)>,
}

impl NetworkMonitor {
    pub(crate) fn new(ladder: &Ladder) -> Self {
        Self {
            steps: 0,
            strain: vec![0.0; ladder.edges().len()],
            max_abs_strain: 0.0,
            max_strain_edge: 0,
            strain_violation_edges: 0,
            strain_violation_steps: 0,
            peak_abs_strain: 0.0,
            mesh_area: vec![0.0; ladder.meshes().len()],
            mesh_min_cross: vec![0.0; ladder.meshes().len()],
            non_convex_meshes: 0,
            non_convex_steps: 0,
            min_mesh_cross_seen: f64::INFINITY,
            min_obstacle_distance_m: f64::INFINITY,
            closest_leader: None,
            min_obstacle_distance_seen_m: f64::INFINITY,
            min_clearance_violation_steps: 0,
            clearance_lower_bound_m: vec![0.0; ladder.leader_count()],
            max_rest_length_m: ladder.edges().iter().map(|e| e.spring.rest_length_m).fold(0.0, f64::max),
            springs_crossing: 0,
            spring_crossing_steps: 0,
            first_crossing: None,
            barrier_active_leaders: 0,
            barrier_activations: 0,
            barrier_steps: 0,
            head_center: Vec2::zeros(),
            non_finite: None,
        }
    }

    /// Recomputes every monitor for the state `x, v`. Allocates nothing.
    pub(crate) fn update(&mut self, ladder: &Ladder, x: &[Vec2], v: &[Vec2], world: Option<&World>, p: &LeadersConfig) {
        self.non_finite = None;
        for k in 0..x.len() {
            if !(x[k].x.is_finite() && x[k].y.is_finite()) {
                self.non_finite = Some((k, "position"));
                break;
            }
            if !(v[k].x.is_finite() && v[k].y.is_finite()) {
                self.non_finite = Some((k, "velocity"));
                break;
            }
        }
        self.min_obstacle_distance_m = f64::INFINITY;
        self.closest_leader = None;
        if let Some(world) = world {
            for (k, &xk) in x.iter().enumerate() {
                let d = sense_obstacles(xk, world, p).min_distance_m;
                self.clearance_lower_bound_m[k] = d.min(p.sensing_range_m);
                if d < self.min_obstacle_distance_m {
                    self.min_obstacle_distance_m = d;
                    self.closest_leader = Some(k);
                }
            }
        }
        self.min_obstacle_distance_seen_m = self.min_obstacle_distance_seen_m.min(self.min_obstacle_distance_m);
        if self.min_obstacle_distance_m < p.min_clearance_m {
            self.min_clearance_violation_steps += 1;
        }
        self.max_abs_strain = 0.0;
        self.strain_violation_edges = 0;
        for (i, e) in ladder.edges().iter().enumerate() {
            let len = (x[e.a] - x[e.b]).norm();
            let s = len / e.spring.rest_length_m - 1.0;
            self.strain[i] = s;
            // NaN strains count as violations.
            if s.is_nan() || s.abs() >= LEMMA_STRAIN_BOUND {
                self.strain_violation_edges += 1;
            }
            if s.abs() > self.max_abs_strain || s.is_nan() {
                self.max_abs_strain = if s.is_nan() { f64::INFINITY } else { s.abs() };
                self.max_strain_edge = i;
            }
        }
        if self.strain_violation_edges > 0 {
            self.strain_violation_steps += 1;
        }
        self.springs_crossing = 0;
        if let Some(world) = world {
            self.update_crossings(ladder, x, world, p.sensing_range_m);
        }
        self.peak_abs_strain = self.peak_abs_strain.max(self.max_abs_strain);
        self.non_convex_meshes = 0;
        for (i, m) in ladder.meshes().iter().enumerate() {
            let quad = m.corners.map(|k| x[k]);
            let cross = min_corner_cross(&quad);
            let area = signed_area(&quad);
            self.mesh_min_cross[i] = cross;
            self.mesh_area[i] = area;
            if !(cross > 0.0 && area > 0.0) {
                self.non_convex_meshes += 1;
            }
            self.min_mesh_cross_seen =
                self.min_mesh_cross_seen.min(if cross.is_nan() { f64::NEG_INFINITY } else { cross });
        }
        if self.non_convex_meshes > 0 {
            self.non_convex_steps += 1;
        }
        self.head_center = 0.5 * (x[0] + x[1]);
    }

    /// Springs touching an obstacle (see the module docs): none can if every leader is
    /// farther than half the longest spring; otherwise each spring with `d_a + d_b ≤ ℓ` is
    /// checked exactly. Uses the strains and clearances of this update.
    fn update_crossings(&mut self, ladder: &Ladder, x: &[Vec2], world: &World, sensing_range_m: f64) {
        // Lengths from strains carry a relative rounding of about 1e-16: widen by 1e-9.
        const WIDEN: f64 = 1.0 + 1e-9;
        let longest_m = self.max_rest_length_m * (1.0 + self.max_abs_strain) * WIDEN;
        if 2.0 * self.min_obstacle_distance_m.min(sensing_range_m) > longest_m {
            return;
        }
        let mut first = None;
        let lower = &self.clearance_lower_bound_m;
        for (i, (e, &s)) in ladder.edges().iter().zip(&self.strain).enumerate() {
            let len_m = e.spring.rest_length_m * (1.0 + s) * WIDEN;
            // A NaN length or clearance fails this test and goes on to the exact one.
            let far_apart = (lower[e.a] + lower[e.b]).partial_cmp(&len_m) == Some(std::cmp::Ordering::Greater);
            if !far_apart && segment_touches_obstacle(world, x[e.a], x[e.b]) {
                self.springs_crossing += 1;
                first.get_or_insert(i);
            }
        }
        if let Some(edge) = first {
            self.spring_crossing_steps += 1;
            self.first_crossing.get_or_insert((self.steps, edge));
        }
    }

    pub(crate) fn count_step(&mut self) {
        self.steps += 1;
    }

    /// Records how many leaders' velocities the safety filter changed in this step.
    pub(crate) fn record_barrier(&mut self, active_leaders: usize) {
        self.barrier_active_leaders = active_leaders;
        self.barrier_activations += active_leaders as u64;
        if active_leaders > 0 {
            self.barrier_steps += 1;
        }
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Signed strain `len/rest − 1` of every edge, in [`Ladder::edges`] order.
    pub fn strains(&self) -> &[f64] {
        &self.strain
    }

    /// Current maximum |strain| (+∞ for a NaN strain).
    pub fn max_abs_strain(&self) -> f64 {
        self.max_abs_strain
    }

    /// Edge index (into [`Ladder::edges`]) of the current maximum |strain|.
    pub fn max_strain_edge(&self) -> usize {
        self.max_strain_edge
    }

    /// True when some edge now has |strain| ≥ [`LEMMA_STRAIN_BOUND`].
    pub fn strain_bound_exceeded(&self) -> bool {
        self.strain_violation_edges > 0
    }

    /// Number of edges now at or above the bound.
    pub fn strain_violation_edges(&self) -> usize {
        self.strain_violation_edges
    }

    /// Number of monitored states (construction and each step) that broke the bound.
    pub fn strain_violation_steps(&self) -> u64 {
        self.strain_violation_steps
    }

    /// Largest |strain| seen since construction.
    pub fn peak_abs_strain(&self) -> f64 {
        self.peak_abs_strain
    }

    /// Signed area of every mesh, m² (l0² at rest).
    pub fn mesh_signed_areas(&self) -> &[f64] {
        &self.mesh_area
    }

    /// Smallest corner cross product of every mesh, m² (> 0 ⇔ strictly convex CCW).
    pub fn mesh_min_corner_cross(&self) -> &[f64] {
        &self.mesh_min_cross
    }

    /// True when every mesh is now strictly convex and counter-clockwise.
    pub fn all_meshes_convex(&self) -> bool {
        self.non_convex_meshes == 0
    }

    /// Number of meshes now not strictly convex CCW.
    pub fn non_convex_meshes(&self) -> usize {
        self.non_convex_meshes
    }

    /// Number of monitored states with some non-convex mesh.
    pub fn non_convex_steps(&self) -> u64 {
        self.non_convex_steps
    }

    /// Smallest mesh corner cross product seen since construction.
    pub fn min_corner_cross_seen(&self) -> f64 {
        self.min_mesh_cross_seen
    }

    /// Current minimum leader–obstacle distance, metres; +∞ when no obstacle is within the
    /// sensing range of any leader (the monitor uses the leaders' own sensors).
    pub fn min_obstacle_distance_m(&self) -> f64 {
        self.min_obstacle_distance_m
    }

    /// The leader at that minimum distance.
    pub fn closest_leader(&self) -> Option<usize> {
        self.closest_leader
    }

    /// Smallest leader–obstacle distance seen since construction.
    pub fn min_obstacle_distance_seen_m(&self) -> f64 {
        self.min_obstacle_distance_seen_m
    }

    /// Number of monitored states (construction and each step) with some leader closer to an
    /// obstacle than `min_clearance_m` (counted with either `obstacle_response`; with
    /// `"barrier"` it stays 0 for a network that starts clear).
    pub fn min_clearance_violation_steps(&self) -> u64 {
        self.min_clearance_violation_steps
    }

    /// Number of springs (edges) whose segment now touches or crosses an obstacle.
    pub fn springs_crossing(&self) -> usize {
        self.springs_crossing
    }

    /// Number of steps after which some spring touched or crossed an obstacle.
    pub fn spring_crossing_steps(&self) -> u64 {
        self.spring_crossing_steps
    }

    /// The first spring ever seen touching or crossing an obstacle: its index in
    /// [`Ladder::edges`] (the lowest one, if several did at that step).
    pub fn first_crossing_edge(&self) -> Option<usize> {
        self.first_crossing.map(|(_, edge)| edge)
    }

    /// The step after which [`Self::first_crossing_edge`] was seen.
    pub fn first_crossing_step(&self) -> Option<u64> {
        self.first_crossing.map(|(step, _)| step)
    }

    /// Number of leaders whose velocity the safety filter changed in the last step.
    pub fn barrier_active_leaders(&self) -> usize {
        self.barrier_active_leaders
    }

    /// Filter activations since construction: the sum over steps of
    /// [`Self::barrier_active_leaders`] (0 with `obstacle_response = "capped"`).
    pub fn barrier_activations(&self) -> u64 {
        self.barrier_activations
    }

    /// Number of steps in which the safety filter changed some leader's velocity.
    pub fn barrier_steps(&self) -> u64 {
        self.barrier_steps
    }

    /// Head centre `c_x = (x1 + x2)/2`.
    pub fn head_center(&self) -> Vec2 {
        self.head_center
    }

    /// First leader with a non-finite position or velocity, and which.
    pub fn non_finite(&self) -> Option<(usize, &'static str)> {
        self.non_finite
    }
}

/// True when the segment `[a, b]` touches some obstacle (exact, parry), checking only the
/// obstacles whose bounding box meets the segment's.
fn segment_touches_obstacle(world: &World, a: Vec2, b: Vec2) -> bool {
    let seg_box = Aabb2::new(a.inf(&b), a.sup(&b));
    world.obstacles().iter().any(|o| seg_box.intersects(&o.aabb()) && o.segment_distance(a, b) <= 0.0)
}
