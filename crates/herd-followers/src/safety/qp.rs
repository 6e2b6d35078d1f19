//! One follower's barrier constraints and the velocity closest to its command that meets
//! them: an exact quadratic programme in the plane.

use super::shapes::Support;
use herd_core::Vec2;
use herd_core::geom::cross;

/// Sensed obstacles one follower keeps constraints for; a follower sensing more stops.
pub const MAX_SENSED_OBSTACLES: usize = 16;

/// One sensed obstacle's constraint `n·v ≥ b`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Constraint {
    pub n: Vec2,
    pub b: f64,
}

impl Constraint {
    /// `n·(v − v_o) ≥ −α (d − d_min)` from the supporting half-plane of an obstacle
    /// translating at `v_o` (zero when static).
    #[inline]
    pub fn barrier(support: Support, obstacle_velocity: Vec2, barrier_rate: f64, min_clearance_m: f64) -> Self {
        let b = barrier_rate * (min_clearance_m - support.signed_m);
        Self {
            n: support.normal,
            b: if obstacle_velocity == Vec2::zeros() { b } else { b + support.normal.dot(&obstacle_velocity) },
        }
    }

    /// True when `v` meets the constraint (up to rounding).
    #[inline]
    pub fn holds(&self, v: Vec2) -> bool {
        self.n.dot(&v) >= self.b - 1e-12 * (self.b.abs() + v.x.abs() + v.y.abs())
    }
}

/// The constraints of one follower (fixed capacity: nothing is allocated).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sensed {
    constraints: [Constraint; MAX_SENSED_OBSTACLES],
    /// Obstacles sensed (may exceed the capacity).
    pub count: usize,
}

/// What [`Sensed::resolve`] chose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Resolved {
    pub velocity: Vec2,
    pub stopped: bool,
}

impl Sensed {
    pub fn new() -> Self {
        Self { constraints: [Constraint::default(); MAX_SENSED_OBSTACLES], count: 0 }
    }

    #[inline]
    pub fn push(&mut self, c: Constraint) {
        if self.count < MAX_SENSED_OBSTACLES {
            self.constraints[self.count] = c;
        }
        self.count += 1;
    }

    /// The velocity closest to `v0` that meets every constraint, scaled down to `speed_limit`
    /// (which keeps every constraint with b ≤ 0); zero, `stopped`, when they contradict each
    /// other or there were more than [`MAX_SENSED_OBSTACLES`].
    pub fn resolve(&self, v0: Vec2, speed_limit: f64) -> Resolved {
        if self.count > MAX_SENSED_OBSTACLES {
            return Resolved { velocity: Vec2::zeros(), stopped: true };
        }
        resolve(&self.constraints[..self.count], v0, speed_limit)
    }
}

/// [`Sensed::resolve`] for constraints held elsewhere.
#[inline]
pub(crate) fn resolve(constraints: &[Constraint], v0: Vec2, speed_limit: f64) -> Resolved {
    match closest_feasible(v0, constraints) {
        Some(v) if v.norm_squared() > speed_limit * speed_limit => {
            // Slow down towards the slowest feasible velocity: 0 when every b ≤ 0; with a
            // moving obstacle approaching (b > 0), the escape velocity it needs.
            let inner = closest_feasible(Vec2::zeros(), constraints).unwrap_or_else(Vec2::zeros);
            Resolved { velocity: herd_core::geom::limit_norm_towards(inner, v, speed_limit), stopped: false }
        }
        Some(v) => Resolved { velocity: v, stopped: false },
        None => Resolved { velocity: Vec2::zeros(), stopped: true },
    }
}

/// `v` scaled down to `speed_limit` (keeps every constraint with b ≤ 0: `s n·v ≥ n·v` when
/// `n·v < 0`, and `≥ 0 ≥ b` otherwise).
#[inline]
pub(crate) fn limit_speed(v: Vec2, speed_limit: f64) -> Vec2 {
    let s2 = v.norm_squared();
    if s2 > speed_limit * speed_limit { v * (speed_limit / s2.sqrt()) } else { v }
}

/// True when `v` meets every constraint (up to rounding).
#[inline]
fn feasible(v: Vec2, constraints: &[Constraint]) -> bool {
    constraints.iter().all(|c| c.holds(v))
}

/// The exact minimiser of ‖v − v0‖ subject to `n_j·v ≥ b_j` in 2-D, or `None` when the
/// constraints contradict each other. The minimiser is `v0` itself, the projection of `v0`
/// onto one constraint's line, or the crossing of two lines (at most two constraints are
/// active in the plane); the feasible candidate nearest `v0` is it.
pub(crate) fn closest_feasible(v0: Vec2, constraints: &[Constraint]) -> Option<Vec2> {
    if feasible(v0, constraints) {
        return Some(v0);
    }
    let mut best: Option<(f64, Vec2)> = None;
    let mut consider = |v: Vec2| {
        let d2 = (v - v0).norm_squared();
        if best.is_none_or(|(b, _)| d2 < b) && feasible(v, constraints) {
            best = Some((d2, v));
        }
    };
    for (j, a) in constraints.iter().enumerate() {
        let gap = a.b - a.n.dot(&v0);
        if gap > 0.0 {
            consider(v0 + a.n * gap);
        }
        for c in &constraints[j + 1..] {
            let det = cross(a.n, c.n);
            if det.abs() > 1e-12 {
                consider(Vec2::new((a.b * c.n.y - c.b * a.n.y) / det, (a.n.x * c.b - c.n.x * a.b) / det));
            }
        }
    }
    best.map(|(_, v)| v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn constraint(angle_rad: f64, b: f64) -> Constraint {
        Constraint { n: Vec2::new(angle_rad.cos(), angle_rad.sin()), b }
    }

    #[test]
    fn one_constraint_is_an_exact_projection_and_a_met_one_changes_nothing() {
        let c = [constraint(0.0, -1.0)];
        assert_eq!(closest_feasible(Vec2::new(-3.0, 2.0), &c), Some(Vec2::new(-1.0, 2.0)));
        assert_eq!(closest_feasible(Vec2::new(-0.5, 2.0), &c), Some(Vec2::new(-0.5, 2.0)));
    }

    #[test]
    fn a_corner_of_two_constraints_is_their_crossing() {
        // v.x ≥ 0 and v.y ≥ 0: from (−1, −2) the nearest feasible velocity is the origin.
        let c = [constraint(0.0, 0.0), constraint(std::f64::consts::FRAC_PI_2, 0.0)];
        let v = closest_feasible(Vec2::new(-1.0, -2.0), &c).unwrap();
        assert!(v.norm() < 1e-15, "{v}");
        // From (−1, 2) only the first is active.
        assert_eq!(closest_feasible(Vec2::new(-1.0, 2.0), &c), Some(Vec2::new(0.0, 2.0)));
    }

    #[test]
    fn contradicting_constraints_inside_the_band_have_no_solution() {
        // Squeezed between two obstacles, both closer than d_min: v.x ≥ 1 and −v.x ≥ 1.
        let c = [constraint(0.0, 1.0), constraint(std::f64::consts::PI, 1.0)];
        assert_eq!(closest_feasible(Vec2::new(0.3, 0.0), &c), None);
        let mut sensed = Sensed::new();
        c.iter().for_each(|k| sensed.push(*k));
        let out = sensed.resolve(Vec2::new(0.3, 0.0), f64::INFINITY);
        assert_eq!(out, Resolved { velocity: Vec2::zeros(), stopped: true });
        // More obstacles than the capacity: stop too.
        let mut many = Sensed::new();
        (0..=MAX_SENSED_OBSTACLES).for_each(|_| many.push(constraint(0.0, -1.0)));
        assert!(many.resolve(Vec2::new(0.3, 0.0), f64::INFINITY).stopped);
    }

    #[test]
    fn scaling_to_a_speed_limit_keeps_the_constraints_outside_the_band() {
        let c = [constraint(0.4, -2.0), constraint(2.0, -0.5), constraint(-1.9, -1.0)];
        let v = closest_feasible(Vec2::new(-30.0, 40.0), &c).unwrap();
        for s in [1.0, 0.5, 1e-3, 0.0] {
            assert!(feasible(v * s, &c), "{s}");
        }
    }

    proptest! {
        /// The filter's velocity is feasible and no feasible velocity is nearer the command:
        /// KKT, checked by sampling the feasible set around the answer.
        #[test]
        fn closest_feasible_is_the_nearest_feasible_velocity(
            cons in prop::collection::vec((-3.2f64..3.2, -5.0f64..0.0), 1..6),
            v0 in (-50.0f64..50.0, -50.0f64..50.0),
            probes in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 64),
        ) {
            // b ≤ 0 for all: v = 0 is feasible, so a solution exists.
            let c: Vec<Constraint> = cons.iter().map(|&(a, b)| constraint(a, b)).collect();
            let v0 = Vec2::new(v0.0, v0.1);
            let v = closest_feasible(v0, &c).expect("v = 0 is feasible");
            prop_assert!(feasible(v, &c));
            prop_assert!(v.norm() <= v0.norm() + 1e-9, "projection onto a set holding 0 is non-expansive");
            let d = (v - v0).norm();
            for (x, y) in probes {
                for scale in [1e-3, 1e-1, 10.0] {
                    let q = v + Vec2::new(x, y) * scale;
                    if c.iter().all(|k| k.n.dot(&q) >= k.b) {
                        prop_assert!((q - v0).norm() >= d - 1e-9 * (1.0 + d), "{q} is nearer {v0} than {v}");
                    }
                }
            }
        }
    }
}
