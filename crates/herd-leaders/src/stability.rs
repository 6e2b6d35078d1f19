//! The time-step limit of the leader integrators, from the network linearised at rest.
//!
//! # Derivation
//!
//! Linearise `m ẍ = F(x, ẋ)` about the rest ladder (springs at rest length, head on the
//! reference, τ along the ladder): `ẍ = −K x − C ẋ + (exogenous terms)`, with mass-normalised
//! 2M × 2M operators
//!
//! * K (times m) is the sum of the spring Hessians at rest length, `κ n nᵀ` on each edge's
//!   relative displacement (the geometric term `(1 − l/ℓ)(I − n nᵀ)` vanishes there), the
//!   orienting couple `k4 τ τᵀ` on `x1 − x2`, and the tracking loop's position feedback
//!   `(m k_v k2 / 2)` on `x1 + x2`, acting on both head leaders;
//! * C (times m) is `c L ⊗ I` (isotropic dashpots; L the graph Laplacian) or `c n nᵀ` per
//!   edge (axial), plus friction `k3 I` and the head servo `m k_v` on leaders 1 and 2.
//!
//! Both are symmetric positive semi-definite. The sensing barrier is left out: its stiffness
//! at saturation onset is about 268 N/m for the defaults, comparable to κ, and it acts on one
//! leader at a time (MATH.md §7).
//!
//! **Semi-implicit Euler** (`v' = v + h(−Kx − Cv)`, `x' = x + h v'`) is the two-step scheme
//! `(x₊ − 2x + x₋) + h² K x + h C (x − x₋) = 0`. Taking the inner product with `x₊ − x₋` gives
//! the discrete energy identity `E₊ − E = −(h/2) ‖x₊ − x₋‖²_C ≤ 0` for
//!
//! ```text
//! E = dᵀ (I − (h/2) C − (h²/4) K) d + (h²/4) ‖x₊ + x‖²_K,     d = x₊ − x,
//! ```
//!
//! which is positive definite, hence the scheme stable, whenever
//! **`λ_max(h² K + 2h C) < 4`**. For commuting K and C this is exactly the per-mode Jury
//! condition `h² ω² + 2hγ < 4`; in general it is sufficient. The limit is the largest such
//! h, found by bisection between the bracket
//! `4/(λ_C + √(λ_C² + 4 λ_K)) ≤ h* ≤ min(2/√λ_K, 2/λ_C)` (from `λ_max(A + B) ≤ λ_max(A) +
//! λ_max(B)` and `λ_max(A + B) ≥ λ_max(A)` for PSD A, B), with λ_max evaluated by power
//! iteration on the sparse operator (warm-started, converged to a relative change of 1e-13).
//! For the defaults (λ_K = 1106 1/s², ω_max = 33.3 rad/s, λ_C = 29.7 1/s) this gives
//! 0.0391 s, MATH.md §7's 0.039 s; the tests check it against the exact spectral limit of
//! the dense linear amplification matrix. Plain explicit Euler amplifies every undamped mode by `√(1 + ω² h²)` per step and
//! is not offered.
//!
//! **RK4**: every eigenvalue μ of the linear system solves `μ² + c μ + k = 0` with
//! `c = u*Cu/u*u ∈ [0, λ_C]` and `k = u*Ku/u*u ∈ [0, λ_K]`, so `Re μ ≤ 0` and
//! `|μ| ≤ max(√λ_K, λ_C)`. The RK4 stability region contains the closed left half-disk of
//! radius [`RK4_HALF_DISK_RADIUS`] = 2.6 (its smallest left-half-plane boundary radius is
//! 2.6156, at 122.7°), so `h ≤ 2.6 / max(√λ_K, λ_C)` is sufficient.

use crate::config::{DamperKind, IntegratorKind};
use crate::forces::ForceParams;
use crate::topology::Ladder;
use herd_core::Vec2;
use herd_core::domain::ladder_rest_positions;

/// Radius of a left half-disk contained in RK4's absolute stability region (the exact
/// largest is 2.6156; rounded down).
pub const RK4_HALF_DISK_RADIUS: f64 = 2.6;

/// The network linearised at rest: mass-normalised stiffness K and damping C as sparse
/// operators on `R^{2M}` (a vector is one [`Vec2`] per leader).
#[derive(Clone, Debug)]
pub struct LinearisedOperators {
    /// (a, b, unit edge direction n at rest).
    edges: Vec<(usize, usize, Vec2)>,
    tangent: Vec2,
    p: ForceParams,
    m: usize,
}

impl LinearisedOperators {
    /// K and C of `ladder` at rest, heading +x (the spectra do not depend on the heading).
    pub fn at_rest(ladder: &Ladder, params: &ForceParams) -> Self {
        let x = ladder_rest_positions(ladder.leader_count(), Vec2::zeros(), 0.0, ladder.spacing_m());
        let edges = ladder
            .edges()
            .iter()
            .map(|e| {
                let d = x[e.a] - x[e.b];
                (e.a, e.b, d / d.norm())
            })
            .collect();
        Self { edges, tangent: Vec2::new(1.0, 0.0), p: *params, m: ladder.leader_count() }
    }

    /// Number of leaders (the operators act on M vectors of R²).
    pub fn leader_count(&self) -> usize {
        self.m
    }

    /// `out = K u` (1/s² · m).
    pub fn apply_stiffness(&self, u: &[Vec2], out: &mut [Vec2]) {
        let p = &self.p;
        out.iter_mut().for_each(|o| *o = Vec2::zeros());
        let k = p.stiffness / p.mass_kg;
        for &(a, b, n) in &self.edges {
            let t = k * n.dot(&(u[a] - u[b])) * n;
            out[a] += t;
            out[b] -= t;
        }
        let t = p.orienting_gain / p.mass_kg * self.tangent.dot(&(u[0] - u[1])) * self.tangent;
        out[0] += t;
        out[1] -= t;
        let s = 0.5 * p.tracking_servo * p.tracking_gain * (u[0] + u[1]);
        out[0] += s;
        out[1] += s;
    }

    /// `out = C u` (1/s · m/s).
    pub fn apply_damping(&self, u: &[Vec2], out: &mut [Vec2]) {
        let p = &self.p;
        let f = p.friction / p.mass_kg;
        for (o, ui) in out.iter_mut().zip(u) {
            *o = f * ui;
        }
        let c = p.damping / p.mass_kg;
        for &(a, b, n) in &self.edges {
            let du = u[a] - u[b];
            let t = match p.damper {
                DamperKind::Isotropic => c * du,
                DamperKind::Axial => c * n.dot(&du) * n,
            };
            out[a] += t;
            out[b] -= t;
        }
        out[0] += p.tracking_servo * u[0];
        out[1] += p.tracking_servo * u[1];
    }

    /// `out = a K u + b C u`, with `tmp` as scratch.
    fn apply_combination(&self, a: f64, b: f64, u: &[Vec2], tmp: &mut [Vec2], out: &mut [Vec2]) {
        self.apply_stiffness(u, out);
        self.apply_damping(u, tmp);
        for (o, t) in out.iter_mut().zip(tmp.iter()) {
            *o = a * *o + b * t;
        }
    }
}

/// The stability numbers of one network.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityLimits {
    /// λ_max(K), 1/s² (ω_max²).
    pub lambda_stiffness: f64,
    /// λ_max(C), 1/s.
    pub lambda_damping: f64,
    /// Semi-implicit Euler limit, seconds.
    pub semi_implicit_euler_s: f64,
    /// RK4 limit, seconds.
    pub rk4_s: f64,
}

impl StabilityLimits {
    /// Computes the limits for `ladder` with `params` (see the module docs).
    pub fn compute(ladder: &Ladder, params: &ForceParams) -> Self {
        let ops = LinearisedOperators::at_rest(ladder, params);
        let n = ops.leader_count();
        let mut u = start_vector(n);
        let mut w = vec![Vec2::zeros(); n];
        let mut tmp = vec![Vec2::zeros(); n];
        let lambda_k = power_iteration(&ops, 1.0, 0.0, &mut u, &mut w, &mut tmp);
        let mut u_c = start_vector(n);
        let lambda_c = power_iteration(&ops, 0.0, 1.0, &mut u_c, &mut w, &mut tmp);
        let semi = if lambda_k <= 0.0 && lambda_c <= 0.0 {
            f64::INFINITY
        } else {
            let mut lo = 4.0 / (lambda_c + (lambda_c * lambda_c + 4.0 * lambda_k).sqrt());
            let mut hi = f64::INFINITY;
            if lambda_k > 0.0 {
                hi = hi.min(2.0 / lambda_k.sqrt());
            }
            if lambda_c > 0.0 {
                hi = hi.min(2.0 / lambda_c);
            }
            // Warm start from the stiffness eigenvector.
            for _ in 0..48 {
                if hi - lo <= 1e-10 * hi {
                    break;
                }
                let h = 0.5 * (lo + hi);
                let g = power_iteration(&ops, h * h, 2.0 * h, &mut u, &mut w, &mut tmp);
                if g < 4.0 {
                    lo = h;
                } else {
                    hi = h;
                }
            }
            lo
        };
        let rate = lambda_k.max(0.0).sqrt().max(lambda_c);
        let rk4 = if rate > 0.0 { RK4_HALF_DISK_RADIUS / rate } else { f64::INFINITY };
        Self { lambda_stiffness: lambda_k, lambda_damping: lambda_c, semi_implicit_euler_s: semi, rk4_s: rk4 }
    }

    /// The limit of `integrator`, seconds.
    pub fn limit_s(&self, integrator: IntegratorKind) -> f64 {
        match integrator {
            IntegratorKind::SemiImplicitEuler => self.semi_implicit_euler_s,
            IntegratorKind::Rk4 => self.rk4_s,
        }
    }
}

/// A deterministic start vector with components in every mode (no symmetry).
fn start_vector(n: usize) -> Vec<Vec2> {
    (0..n)
        .map(|k| {
            let t = k as f64;
            Vec2::new((1.0 + 0.7548776662 * t).sin() + 0.3, (2.0 + 0.5698402910 * t).cos() - 0.2)
        })
        .collect()
}

fn norm(u: &[Vec2]) -> f64 {
    u.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt()
}

/// λ_max(a K + b C) by power iteration (the operator is symmetric PSD, so the Rayleigh
/// quotients increase monotonically to λ_max). `u` is the warm start and returns the
/// eigenvector estimate.
fn power_iteration(ops: &LinearisedOperators, a: f64, b: f64, u: &mut [Vec2], w: &mut [Vec2], tmp: &mut [Vec2]) -> f64 {
    const MAX_ITER: usize = 20_000;
    const TOL: f64 = 1e-13;
    let nu = norm(u);
    if !(nu > 0.0 && nu.is_finite()) {
        u.copy_from_slice(&start_vector(u.len()));
    }
    let nu = norm(u);
    u.iter_mut().for_each(|x| *x /= nu);
    let mut rho_prev = f64::NEG_INFINITY;
    let mut rho = 0.0;
    for _ in 0..MAX_ITER {
        ops.apply_combination(a, b, u, tmp, w);
        rho = u.iter().zip(w.iter()).map(|(x, y)| x.dot(y)).sum::<f64>();
        let nw = norm(w);
        if !(nw > 0.0 && nw.is_finite()) {
            return rho.max(0.0);
        }
        for (x, y) in u.iter_mut().zip(w.iter()) {
            *x = y / nw;
        }
        if (rho - rho_prev).abs() <= TOL * rho.abs() {
            break;
        }
        rho_prev = rho;
    }
    rho
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::LeadersConfig;

    #[test]
    fn default_limits_match_math_section_7() {
        let cfg = LeadersConfig::default();
        let ladder = Ladder::new(cfg.count, cfg.spacing_m).unwrap();
        let s = StabilityLimits::compute(&ladder, &ForceParams::from_config(&cfg));
        // ω_max = 33.3 rad/s and dt_max = 0.039 s (MATH.md §7). MATH's damping rate 34.4 1/s
        // adds the maxima c λ_L + k3 + k_v, an upper bound on λ_max(C) = 29.7 1/s.
        assert!((s.lambda_stiffness.sqrt() - 33.3).abs() < 0.1, "{s:?}");
        assert!(s.lambda_damping > 4.0 * 7.24 && s.lambda_damping <= 34.4, "{s:?}");
        assert!((s.semi_implicit_euler_s - 0.039).abs() < 5e-4, "{s:?}");
        assert!((s.rk4_s - 2.6 / 33.26).abs() < 1e-3, "{s:?}");
    }

    #[test]
    fn rk4_region_contains_the_half_disk() {
        // |R(z)| ≤ 1 on a fine polar grid of the closed left half-disk of radius 2.6.
        let r = |zr: f64, zi: f64| {
            let z = nalgebra::Complex::new(zr, zi);
            (1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0).norm()
        };
        for i in 0..=400 {
            let th = std::f64::consts::FRAC_PI_2 * (1.0 + i as f64 / 400.0);
            for j in 1..=400 {
                let rho = RK4_HALF_DISK_RADIUS * j as f64 / 400.0;
                assert!(r(rho * th.cos(), rho * th.sin()) <= 1.0 + 1e-12, "θ = {th}, ρ = {rho}");
            }
        }
        // And 2.62 at 122.7° is outside: the constant is nearly tight.
        let th = 122.742f64.to_radians();
        assert!(r(2.62 * th.cos(), 2.62 * th.sin()) > 1.0);
    }
}
