//! The safety filter (`obstacle_response = "barrier"`, MATH.md §2.6a): a discrete
//! control-barrier condition on each leader's velocity that no force can overcome.
//!
//! The paper's sensing force (§2.6) saturates at `max_sensing_force`, while the head's
//! tracking servo does not: with a gate narrower than the ladder the head is pushed into an
//! obstacle. The filter leaves the forces alone and acts on the velocity of each step instead,
//! after the velocity update and before the position update, using only what the leader's own
//! sensor reports (every obstacle within `sensing_range_m`).
//!
//! # The condition
//!
//! For every sensed obstacle j with signed distance d_j (negative inside) and outward unit
//! normal n_j ([`herd_core::ObstacleContact::normal_outward`]), the step's velocity v must
//! satisfy
//!
//! ```text
//! v·n_j ≥ −α (d_j − d_min)          α = barrier_rate, d_min = min_clearance_m
//! ```
//!
//! and the step length must stay within the sensor's horizon, `h ‖v‖ ≤ R_s − d_min`.
//!
//! # Why it holds the clearance: convexity
//!
//! Every obstacle C is convex, so its signed distance `sd(x) = sup_{‖n‖=1} (n·x − σ_C(n))`
//! (σ_C the support function) is convex, and n_j, the maximising direction, is a subgradient
//! of it at x: `sd(y) ≥ sd(x) + n_j·(y − x)` for every y, inside the obstacle or outside. The
//! position update is `x' = x + h v`, so
//!
//! ```text
//! sd(x') ≥ d + h v·n ≥ d − αh (d − d_min) = (1 − αh) d + αh d_min.
//! ```
//!
//! With `αh ≤ 1` (checked by [`crate::LeaderNetwork::check_time_step`]) the right-hand side is
//! a convex combination of d and d_min: **if d ≥ d_min then sd(x') ≥ d_min**, and if d < d_min
//! (a leader that starts too close, or inside) then `sd(x') − d_min ≥ (1 − αh)(d − d_min)`:
//! it is pushed out at rate α and never goes further in. An obstacle the sensor does not
//! report is at distance ≥ R_s, and `h‖v‖ ≤ R_s − d_min` keeps x' at least d_min from it. The
//! guarantee needs nothing else of the dynamics: the tracking servo, the springs and the
//! sensing force may push with any force.
//!
//! # Enforcing it
//!
//! Each condition is a half-plane of velocities. The filter projects v onto the violated ones
//! in turn, `v += (b_j − v·n_j) n_j` with `b_j = −α (d_j − d_min)` (a projection onto a
//! half-plane that the velocity violates shortens it when `b_j ≤ 0`), for up to
//! [`PROJECTION_PASSES`] passes over the sensed obstacles (alternating projections onto
//! half-planes). If some condition is still violated, v = 0, which satisfies every condition
//! when every d_j ≥ d_min. Finally v is shortened to the horizon (scaling by c ∈ [0, 1] keeps
//! `c v·n ≥ c b ≥ b` when b ≤ 0). Each projection aims a hair inside its half-plane (by
//! 10⁻¹² of the velocity's scale), so its rounding never leaves the condition violated.
//!
//! An obstacle at distance d ≥ d_min + ‖v‖/α cannot bind (`v·n ≥ −‖v‖ ≥ −α(d − d_min)`), so
//! the filter first compares the leader's nearest sensed distance with that radius and, when
//! nothing is nearer, returns at once: away from obstacles it costs one comparison (the
//! nearest distance comes from the force evaluation's own sensing).
//!
//! Allocates nothing: each pass is one sensor query with the projection in its callback.

use crate::config::LeadersConfig;
use herd_core::{ObstacleContact, Vec2, World};

/// Passes of alternating projections before the filter falls back to v = 0.
pub const PROJECTION_PASSES: usize = 4;

/// Relative margin by which a projection aims inside its half-plane.
const AIM_INSIDE: f64 = 1e-12;

/// The right-hand side `b = −α (d − d_min) + v_o·n` of the condition `v·n ≥ b` for one
/// contact of a leader at `position` (signed distance: negative inside the obstacle) with an
/// obstacle translating at `obstacle_velocity` (zero when static): the condition on the
/// velocity relative to the obstacle, (v − v_o)·n ≥ −α (d − d_min).
#[inline]
pub fn barrier_bound_mps(
    contact: &ObstacleContact,
    position: Vec2,
    obstacle_velocity: Vec2,
    params: &LeadersConfig,
) -> f64 {
    -params.barrier_rate * (contact.signed_distance(position) - params.min_clearance_m)
        + obstacle_velocity.dot(&contact.normal_outward)
}

/// The largest speed that keeps a step of `dt_s` within the sensor's horizon,
/// `(R_s − d_min)/h`, m/s.
#[inline]
pub fn horizon_speed_mps(params: &LeadersConfig, dt_s: f64) -> f64 {
    (params.sensing_range_m - params.min_clearance_m) / dt_s
}

/// The safety filter of one step: the world, the parameters and the step length, with the
/// constants its per-leader test needs. Build it once per step ([`Self::new`]) and call
/// [`Self::apply`] for each leader.
#[derive(Clone, Copy, Debug)]
pub struct BarrierFilter<'a> {
    world: &'a World,
    params: &'a LeadersConfig,
    horizon_speed_mps: f64,
    horizon_speed_sq: f64,
    /// The fastest obstacle's speed, m/s (0 in a static world).
    obstacle_speed_mps: f64,
}

impl<'a> BarrierFilter<'a> {
    /// The filter for steps of `dt_s` in `world` (`dt_s > 0`, `barrier_rate · dt_s ≤ 1` for
    /// the guarantee).
    pub fn new(world: &'a World, params: &'a LeadersConfig, dt_s: f64) -> Self {
        // An unsensed obstacle is R_s away; leader and obstacle together must not close that
        // in one step: h (‖v‖ + ‖v_o‖) ≤ R_s − d_min.
        let obstacle_speed_mps = world.max_obstacle_speed_mps();
        let horizon = (horizon_speed_mps(params, dt_s) - obstacle_speed_mps).max(0.0);
        Self { world, params, horizon_speed_mps: horizon, horizon_speed_sq: horizon * horizon, obstacle_speed_mps }
    }

    /// The filtered velocity of one leader at `position` with the step's velocity `velocity`
    /// (after its update, before the position update `x' = x + dt_s v`).
    ///
    /// `nearest_m` is the distance to the nearest obstacle the leader's sensor reports at
    /// `position` (+∞ for none), as the force evaluation found it; a smaller value is safe (it
    /// only makes the filter look closer). Returns `Some(v')` when the filter changes the
    /// velocity, `None` when `velocity` already satisfies every condition. Away from
    /// obstacles this is a few comparisons; allocates nothing.
    #[inline]
    pub fn apply(&self, position: Vec2, velocity: Vec2, nearest_m: f64) -> Option<Vec2> {
        let speed_sq = velocity.norm_squared();
        // No sensed obstacle within d_min + ‖v‖/α (α·gap ≥ ‖v‖), and the step within the
        // horizon: nothing binds. +∞ passes; NaN does not.
        let gap_rate = self.params.barrier_rate * (nearest_m - self.params.min_clearance_m) - self.obstacle_speed_mps;
        if gap_rate >= 0.0 && gap_rate * gap_rate >= speed_sq && speed_sq <= self.horizon_speed_sq {
            return None;
        }
        self.enforce(position, velocity, nearest_m)
    }

    /// The projections, the fallback and the horizon cap (the rare path of [`Self::apply`]).
    #[inline(never)]
    fn enforce(&self, position: Vec2, velocity: Vec2, nearest_m: f64) -> Option<Vec2> {
        let params = self.params;
        let speed = velocity.norm();
        let mut v = velocity;
        // No sensed obstacle within d_min + ‖v‖/α: no condition binds (NaN goes on).
        let binding_radius = params.min_clearance_m + (speed + self.obstacle_speed_mps) / params.barrier_rate;
        if nearest_m.partial_cmp(&binding_radius).is_none_or(|o| o == std::cmp::Ordering::Less) {
            v = self.project(position, velocity).unwrap_or_else(Vec2::zeros);
        }
        if v.norm() > self.horizon_speed_mps {
            // Slow down towards a velocity that meets every condition: 0 in a static world
            // (every b ≤ 0 outside the band); with moving obstacles, the conditions projected
            // from 0 (an approaching obstacle may need an escape velocity, b > 0).
            let inner = if self.obstacle_speed_mps > 0.0 {
                self.project(position, Vec2::zeros()).unwrap_or_else(Vec2::zeros)
            } else {
                Vec2::zeros()
            };
            v = herd_core::geom::limit_norm_towards(inner, v, self.horizon_speed_mps);
        }
        (v != velocity).then_some(v)
    }

    /// Alternating projections of `velocity` onto the conditions of the obstacles sensed at
    /// `position`; `None` if some condition still fails after [`PROJECTION_PASSES`] passes.
    fn project(&self, position: Vec2, velocity: Vec2) -> Option<Vec2> {
        let params = self.params;
        let obstacles = self.world.obstacles();
        let mut v = velocity;
        for pass in 0..=PROJECTION_PASSES {
            let project = pass < PROJECTION_PASSES;
            let mut violated = false;
            // One condition per convex part: a non-convex polygon's pieces each (MATH.md §10.8).
            self.world.for_each_part_within(position, params.sensing_range_m, |c| {
                let b = barrier_bound_mps(&c, position, obstacles[c.obstacle].velocity_mps(), params);
                let vn = v.dot(&c.normal_outward);
                if vn < b {
                    violated = true;
                    if project {
                        let aim = b + AIM_INSIDE * (v.norm() + b.abs());
                        v += (aim - vn) * c.normal_outward;
                    }
                }
            });
            if !violated {
                return Some(v);
            }
        }
        None
    }
}

/// [`BarrierFilter::apply`] for one leader (builds the filter; a step builds it once).
pub fn filter_velocity(
    position: Vec2,
    velocity: Vec2,
    nearest_m: f64,
    dt_s: f64,
    world: &World,
    params: &LeadersConfig,
) -> Option<Vec2> {
    BarrierFilter::new(world, params, dt_s).apply(position, velocity, nearest_m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use herd_core::{Aabb2, Obstacle, ObstacleShape};

    fn world() -> World {
        let disk = Obstacle::new(ObstacleShape::Circle { center: Vec2::new(0.0, 0.0), radius: 1.0 }).unwrap();
        World::new(Aabb2::new(Vec2::new(-10.0, -10.0), Vec2::new(10.0, 10.0)), vec![disk]).unwrap()
    }

    #[test]
    fn filter_projects_onto_the_half_plane_and_leaves_tangential_motion() {
        let p = LeadersConfig::default();
        let w = world();
        // 0.1 m from the unit disk, on +x: b = −20 (0.1 − 0.05) = −1 m/s.
        let x = Vec2::new(1.1, 0.0);
        let v = Vec2::new(-5.0, 2.0);
        let out = filter_velocity(x, v, w.distance(x), 1e-3, &w, &p).unwrap();
        assert!((out.x + 1.0).abs() < 1e-9 && (out.y - 2.0).abs() < 1e-15, "{out}");
        assert!(out.x >= -1.0);
        // Moving away, or approaching slower than α (d − d_min): untouched.
        assert_eq!(filter_velocity(x, Vec2::new(-0.9, 7.0), w.distance(x), 1e-3, &w, &p), None);
        assert!(filter_velocity(x, Vec2::new(3.0, 0.0), w.distance(x), 1e-3, &w, &p).is_none());
    }

    #[test]
    fn filter_pushes_a_leader_inside_outwards() {
        let p = LeadersConfig::default();
        let w = world();
        // 0.3 m inside: b = −20 (−0.3 − 0.05) = 7 m/s outward, from rest.
        let x = Vec2::new(0.0, 0.7);
        let out = filter_velocity(x, Vec2::zeros(), 0.0, 1e-3, &w, &p).unwrap();
        assert!((out - Vec2::new(0.0, 7.0)).norm() < 1e-9, "{out}");
    }

    #[test]
    fn filter_caps_the_step_at_the_sensor_horizon() {
        let p = LeadersConfig::default();
        let w = world();
        let x = Vec2::new(5.0, 5.0);
        let out = filter_velocity(x, Vec2::new(3000.0, 4000.0), f64::INFINITY, 1e-3, &w, &p).unwrap();
        assert!((out.norm() - 950.0).abs() < 1e-9 && (out.x / out.y - 0.75).abs() < 1e-12, "{out}");
    }
}
