//! The force on one leader, from its local view only (MATH.md §2).
//!
//! This module is the decentralised controller: [`leader_force`] sees a [`LocalView`] that
//! holds the leader's own state, what its own sensor reports, the states of its graph
//! neighbours (with the rest lengths of the joining springs) and, for the head leaders 1 and 2
//! only, the reference. Nothing else of the network is reachable from it.

use crate::config::{DamperKind, LeadersConfig};
use herd_core::{Vec2, World};

/// A neighbour's state as leader k sees it, with the rest length of the joining spring.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeighbourState {
    /// Neighbour index, 0-based.
    pub index: usize,
    /// x_l, world frame.
    pub position: Vec2,
    /// ẋ_l, world frame.
    pub velocity: Vec2,
    /// l_kl, metres.
    pub rest_length_m: f64,
}

/// What only the head leaders (1 and 2) receive: the reference, and which neighbour is the
/// other head leader (its partner across the head rung).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadReference {
    /// The other head leader (0 or 1); it must be among the neighbours.
    pub partner: usize,
    /// Γ(t).
    pub position: Vec2,
    /// Γ̇(t).
    pub velocity: Vec2,
    /// Γ̈(t).
    pub acceleration: Vec2,
    /// τ(t), the path tangent (normalised again here).
    pub tangent: Vec2,
}

/// Everything leader k knows when it computes its force.
#[derive(Clone, Copy, Debug)]
pub struct LocalView<'a> {
    /// Own index, 0-based.
    pub index: usize,
    /// x_k.
    pub position: Vec2,
    /// ẋ_k.
    pub velocity: Vec2,
    /// States of the graph neighbours N_k.
    pub neighbours: &'a [NeighbourState],
    /// f_sens^k as computed from the leader's own sensor ([`sense_obstacles`]).
    pub sensing_force: Vec2,
    /// `Some` for leaders 1 and 2 only.
    pub head: Option<HeadReference>,
    /// Gains.
    pub params: &'a LeadersConfig,
}

/// Spring force on k from the spring to l: `s_kl = −κ (‖x_k − x_l‖ − l_kl) (x_k − x_l)/‖x_k − x_l‖`.
/// Zero when the two leaders coincide (the direction is undefined; the strain monitor then
/// reports a strain of −1).
#[inline]
pub fn spring_force(x_k: Vec2, x_l: Vec2, rest_length_m: f64, stiffness: f64) -> Vec2 {
    let d = x_k - x_l;
    let len = d.norm();
    if len > 0.0 { -stiffness * (len - rest_length_m) / len * d } else { Vec2::zeros() }
}

/// Damper force on k from the dashpot to l: isotropic `−c (ẋ_k − ẋ_l)` or axial
/// `−c ((ẋ_k − ẋ_l)·n) n`, `n = (x_k − x_l)/‖x_k − x_l‖`.
#[inline]
pub fn damper_force(x_k: Vec2, v_k: Vec2, x_l: Vec2, v_l: Vec2, damping: f64, kind: DamperKind) -> Vec2 {
    let dv = v_k - v_l;
    match kind {
        DamperKind::Isotropic => -damping * dv,
        DamperKind::Axial => {
            let d = x_k - x_l;
            let len2 = d.norm_squared();
            if len2 > 0.0 { -damping * dv.dot(&d) / len2 * d } else { Vec2::zeros() }
        }
    }
}

/// Magnitude of the sensing force at distance `d` from an obstacle (MATH.md §2.6):
/// `F_max` for `d ≤ δ`, `min(k1 φ_s(d), F_max)` for `δ < d < R_s` with
/// `φ_s(d) = (d − δ)^−2 − (R_s − δ)^−2`, and 0 for `d ≥ R_s` (or a NaN distance).
#[inline]
pub fn sensing_magnitude(distance_m: f64, params: &LeadersConfig) -> f64 {
    let (delta, range) = (params.safe_distance_m, params.sensing_range_m);
    // NaN falls into the "no force" branch.
    if distance_m.is_nan() || distance_m >= range {
        return 0.0;
    }
    if distance_m <= delta {
        return params.max_sensing_force;
    }
    let phi = (distance_m - delta).powi(-2) - (range - delta).powi(-2);
    (params.sensing_gain * phi).min(params.max_sensing_force).max(0.0)
}

/// What one leader's sensor reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensed {
    /// f_sens^k: the sum over every obstacle within range, each along its own outward
    /// direction n_k (the obstacle's outward normal when the leader is inside it).
    pub force: Vec2,
    /// Distance to the nearest obstacle within range (+∞ when none), metres.
    pub min_distance_m: f64,
    /// Number of obstacles within range.
    pub contacts: usize,
}

/// The leader's sensor: every obstacle within `R_s`, each with its own nearest point.
/// Allocates nothing.
pub fn sense_obstacles(position: Vec2, world: &World, params: &LeadersConfig) -> Sensed {
    let mut out = Sensed { force: Vec2::zeros(), min_distance_m: f64::INFINITY, contacts: 0 };
    world.for_each_within(position, params.sensing_range_m, |c| {
        out.force += sensing_magnitude(c.distance, params) * c.normal_outward;
        out.min_distance_m = out.min_distance_m.min(c.distance);
        out.contacts += 1;
    });
    out
}

/// Tracking force on a head leader (MATH.md §2.4): with `c_x = (x_k + x_partner)/2` and
/// `v_ref = Γ̇ + k2 (Γ − c_x)`, `f = m k_v (v_ref − ẋ_k) + (M/2)(k3 Γ̇ + m Γ̈)`.
#[inline]
pub fn tracking_force(x_k: Vec2, v_k: Vec2, x_partner: Vec2, head: &HeadReference, p: &LeadersConfig) -> Vec2 {
    let c_x = 0.5 * (x_k + x_partner);
    let v_ref = head.velocity + p.tracking_gain * (head.position - c_x);
    let half_m = 0.5 * p.count as f64;
    p.mass_kg * p.tracking_servo * (v_ref - v_k) + half_m * (p.friction * head.velocity + p.mass_kg * head.acceleration)
}

/// Orienting couple on the head rung (MATH.md §2.5): the force on leader 1 (the right head
/// leader, index 0) is
///
/// ```text
/// f_orient^1 = −k4 ((x1 − x2)·τ) ((1 + ĥ·τ)/2)² ĥ,        f_orient^2 = −f_orient^1,
/// ```
///
/// with unit τ and ĥ the unit normal of the rung pointing forward (x1 − x2 turned by +90°,
/// which is τ itself when the ladder is aligned). The paper's couple, `−k4 ((x1 − x2)·τ) τ`,
/// also pushes along the rung: with ψ the angle from the body's heading ĥ to τ and
/// ℓ = ‖x1 − x2‖ it compresses the rung by `k4 ℓ sin²ψ` (the whole force at ψ = 90°, where it
/// exerts no torque at all). This one acts perpendicular to the rung only, so it turns the
/// rung and never compresses or stretches it. Its torque is
///
/// ```text
/// T(ψ) = k4 ℓ² sin ψ cos⁴(ψ/2)        (the paper's: k4 ℓ² sin ψ cos ψ)
/// ```
///
/// * the two agree to third order in ψ (both `k4 ℓ² (ψ − 2ψ³/3 + O(ψ⁵))`), and the force
///   differs from the paper's by O(ψ²) (the compression): the linearised operators and the
///   time-step limit are unchanged, and small misalignments (curves) turn as before;
/// * T > 0 on the whole of 0 < ψ < 180°: no equilibrium at 90°, and the body turns the short
///   way, towards τ (k4 ℓ²/4 at ψ = 90°);
/// * its largest value, 0.518 k4 ℓ² at ψ ≈ 48°, is within 4 % of the paper's 0.5 k4 ℓ² (at
///   45°), so it bends the first mesh no more than the paper's couple does: the full
///   `k4 ℓ² sin ψ` would (peak strains above e* when started 90° off).
///
/// The code applies the paper's couple while ψ < 30° and this one from ψ = 60° on, blended by
/// a smoothstep in cos ψ between: the turning couple alone, though equal to the paper's to
/// third order in ψ, changed the bundled paper run enough to stall TVD-C's convergence
/// (E_c 0.126 instead of 0.0003 at the goal), so near alignment the paper's dynamics are kept.
///
/// Zero when τ is zero or not finite, or when the two leaders coincide.
#[inline]
pub fn orienting_couple(x1: Vec2, x2: Vec2, tangent: Vec2, orienting_gain: f64) -> Vec2 {
    let n = tangent.norm();
    let rung = x1 - x2;
    let len = rung.norm();
    if !(n > 0.0 && n.is_finite() && len > 0.0) {
        return Vec2::zeros();
    }
    let tau = tangent / n;
    let forward = Vec2::new(-rung.y, rung.x) / len;
    let cos_psi = forward.dot(&tau);
    let paper = -orienting_gain * rung.dot(&tau) * tau;
    // The paper's couple while the misalignment ψ is below 30°, the turning one from 60° on,
    // a smoothstep between (in cos ψ): bundled runs, which stay well aligned, keep the paper's
    // dynamics (the coverage laws were tuned on them), a body started far off turns.
    let w = ((COS_30_DEG - cos_psi) / (COS_30_DEG - 0.5)).clamp(0.0, 1.0);
    if w == 0.0 {
        return paper;
    }
    let w = w * w * (3.0 - 2.0 * w);
    let half_cos = 0.5 * (1.0 + cos_psi);
    let turning = -orienting_gain * rung.dot(&tau) * half_cos * half_cos * forward;
    (1.0 - w) * paper + w * turning
}

/// cos 30°.
const COS_30_DEG: f64 = 0.866_025_403_784_438_6;

/// Internal force on leader k: `Σ_{l ∈ N_k} (s_kl + d_kl)`.
#[inline]
pub fn internal_force(view: &LocalView<'_>) -> Vec2 {
    let p = view.params;
    let mut f = Vec2::zeros();
    for n in view.neighbours {
        f += spring_force(view.position, n.position, n.rest_length_m, p.stiffness);
        f += damper_force(view.position, view.velocity, n.position, n.velocity, p.damping, p.damper);
    }
    f
}

/// The total force `m ẍ_k` on one leader from its local view:
/// springs and dampers to its neighbours, friction `−k3 ẋ_k`, its sensed obstacle force and,
/// for the head leaders, tracking and orienting (which use the partner's position, a
/// neighbour across the head rung; without the partner among the neighbours the head terms
/// are left out).
pub fn leader_force(view: &LocalView<'_>) -> Vec2 {
    let p = view.params;
    let mut f = internal_force(view) - p.friction * view.velocity + view.sensing_force;
    if let Some(head) = &view.head
        && let Some(partner) = view.neighbours.iter().find(|n| n.index == head.partner)
    {
        f += tracking_force(view.position, view.velocity, partner.position, head, p);
        // Leader 1 (the lower index) is on the right; leader 2 takes the exact negative.
        f += if view.index < head.partner {
            orienting_couple(view.position, partner.position, head.tangent, p.orienting_gain)
        } else {
            -orienting_couple(partner.position, view.position, head.tangent, p.orienting_gain)
        };
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> LeadersConfig {
        LeadersConfig::default()
    }

    #[test]
    fn sensing_force_is_continuous_at_range_and_saturates_inside_delta() {
        let p = params();
        assert_eq!(sensing_magnitude(1.0, &p), 0.0);
        assert_eq!(sensing_magnitude(1.5, &p), 0.0);
        assert!(sensing_magnitude(1.0 - 1e-9, &p) < 1e-7);
        assert!(sensing_magnitude(1.0 - 1e-9, &p) > 0.0);
        assert_eq!(sensing_magnitude(0.2, &p), 20.0);
        assert_eq!(sensing_magnitude(0.0, &p), 20.0);
        assert_eq!(sensing_magnitude(f64::NAN, &p), 0.0);
        // Unsaturated in between: k1 φ_s(0.6) = 0.5 (1/0.16 − 1/0.64).
        assert!((sensing_magnitude(0.6, &p) - 0.5 * (1.0 / 0.16 - 1.0 / 0.64)).abs() < 1e-12);
        // Monotone non-increasing in d.
        let mut prev = f64::INFINITY;
        for i in 0..=1000 {
            let m = sensing_magnitude(1.2 * i as f64 / 1000.0, &p);
            assert!(m <= prev + 1e-15);
            prev = m;
        }
    }

    #[test]
    fn orienting_turns_the_rung_and_matches_the_paper_to_first_order() {
        let tau = Vec2::new(1.0, 0.0);
        let paper = |x1: Vec2, x2: Vec2| -50.0 * (x1 - x2).dot(&tau) * tau;
        // Aligned (rung ⊥ τ): no force; τ of any length, zero τ or coincident leaders: none.
        let (x1, x2) = (Vec2::new(0.0, -0.5), Vec2::new(0.0, 0.5));
        assert_eq!(orienting_couple(x1, x2, 3.0 * tau, 50.0), Vec2::zeros());
        assert_eq!(orienting_couple(x1, x2, Vec2::zeros(), 50.0), Vec2::zeros());
        assert_eq!(orienting_couple(x1, x1, tau, 50.0), Vec2::zeros());
        // Below 30° of misalignment: the paper's couple exactly.
        let x1 = Vec2::new(0.3, -0.5);
        assert_eq!(orienting_couple(x1, x2, tau, 50.0), paper(x1, x2));
        // From 60° on: perpendicular to the rung.
        let x1 = Vec2::new(2.0, -0.5);
        let rung = x1 - x2;
        let f = orienting_couple(x1, x2, tau, 50.0);
        assert!(f.dot(&rung).abs() < 1e-12);
        // 90° off (the body heading +y, leader 1 at +x): the paper's force is all along the
        // rung (a compression of k4 ℓ = 50 N); this one is k4 ℓ/4 = 12.5 N backwards on leader
        // 1, turning the body clockwise, the short way to τ = +x.
        let (x1, x2) = (Vec2::new(0.5, 0.0), Vec2::new(-0.5, 0.0));
        assert!((paper(x1, x2) - Vec2::new(-50.0, 0.0)).norm() < 1e-12);
        assert!((orienting_couple(x1, x2, tau, 50.0) - Vec2::new(0.0, -12.5)).norm() < 1e-12);
        // Torque k4 ℓ² sin ψ cos⁴(ψ/2) on a unit rung at heading ψ (leader 1 on its right),
        // against the paper's k4 ℓ² sin ψ cos ψ: equal to O(ψ⁵); positive on (0, π).
        let torque = |psi: f64, f: &dyn Fn(Vec2, Vec2) -> Vec2| {
            let heading = Vec2::new(psi.cos(), psi.sin());
            let right = Vec2::new(heading.y, -heading.x);
            let (x1, x2) = (0.5 * right, -0.5 * right);
            let f1 = f(x1, x2);
            // Couple: r × f1 with r = x1 − x2, negated so that turning towards τ is positive.
            -((x1 - x2).x * f1.y - (x1 - x2).y * f1.x)
        };
        let ours = |x1: Vec2, x2: Vec2| orienting_couple(x1, x2, tau, 50.0);
        for psi in [1e-3, 1e-2, 0.1] {
            assert_eq!(torque(psi, &ours), torque(psi, &paper), "ψ = {psi}: the paper's couple near alignment");
        }
        for deg in [60.0f64, 75.0, 90.0, 120.0] {
            let psi = deg.to_radians();
            assert!((torque(psi, &ours) - 50.0 * psi.sin() * (0.5 * psi).cos().powi(4)).abs() < 1e-12, "{deg}°");
        }
        for i in 1..180 {
            let psi = (i as f64).to_radians();
            assert!(torque(psi, &ours) > 0.0 && torque(psi, &ours) <= 0.519 * 50.0, "ψ = {i}°");
        }
        // First order at the aligned state: the forces differ by O(ε²).
        for eps in [1e-3, 1e-4] {
            let (x1, x2) = (Vec2::new(eps, -0.5), Vec2::new(0.0, 0.5));
            let diff = (orienting_couple(x1, x2, tau, 50.0) - paper(x1, x2)).norm();
            assert!(diff < 50.0 * eps * eps, "ε = {eps}: {diff}");
        }
    }

    #[test]
    fn axial_damper_acts_along_the_edge_only() {
        let f = damper_force(
            Vec2::new(1.0, 0.0),
            Vec2::new(2.0, 3.0),
            Vec2::zeros(),
            Vec2::zeros(),
            4.0,
            DamperKind::Axial,
        );
        assert!((f - Vec2::new(-8.0, 0.0)).norm() < 1e-12);
        let g = damper_force(
            Vec2::new(1.0, 0.0),
            Vec2::new(2.0, 3.0),
            Vec2::zeros(),
            Vec2::zeros(),
            4.0,
            DamperKind::Isotropic,
        );
        assert!((g - Vec2::new(-8.0, -12.0)).norm() < 1e-12);
        assert_eq!(spring_force(Vec2::zeros(), Vec2::zeros(), 1.0, 200.0), Vec2::zeros());
    }
}
