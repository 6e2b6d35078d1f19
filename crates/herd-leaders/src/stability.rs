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
//! h. It lies in the bracket `4/(λ_C + √(λ_C² + 4 λ_K)) ≤ h* ≤ min(2/√λ_K, 2/λ_C)`
//! (from `λ_max(A + B) ≤ λ_max(A) + λ_max(B)` and `λ_max(A + B) ≥ λ_max(A)` for PSD A, B)
//! and is refined by regula falsi (Illinois variant), each λ_max coming from the Lanczos
//! process on the sparse operator (converged to 1e-14 relative; checked against a dense
//! eigen-solver in the tests and, for M = 1000, by `examples/stability_limit.rs`).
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

use crate::config::LeadersConfig;
use crate::config::{DamperKind, IntegratorKind};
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
    p: LeadersConfig,
    m: usize,
}

impl LinearisedOperators {
    /// K and C of `ladder` at rest, heading +x (the spectra do not depend on the heading).
    pub fn at_rest(ladder: &Ladder, params: &LeadersConfig) -> Self {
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
    pub fn compute(ladder: &Ladder, params: &LeadersConfig) -> Self {
        let ops = LinearisedOperators::at_rest(ladder, params);
        let mut work = Lanczos::new(ops.leader_count());
        let lambda_k = work.lambda_max(&ops, 1.0, 0.0);
        let lambda_c = work.lambda_max(&ops, 0.0, 1.0);
        let semi = if lambda_k <= 0.0 && lambda_c <= 0.0 {
            f64::INFINITY
        } else {
            // f(h) = λ_max(h² K + 2h C) − 4 is increasing and convex; bracket it and refine
            // with the Illinois variant of regula falsi, keeping f(lo) < 0 ≤ f(hi).
            let f = |work: &mut Lanczos, h: f64| work.lambda_max(&ops, h * h, 2.0 * h) - 4.0;
            let mut lo = 4.0 / (lambda_c + (lambda_c * lambda_c + 4.0 * lambda_k).sqrt());
            let mut hi = f64::INFINITY;
            if lambda_k > 0.0 {
                hi = hi.min(2.0 / lambda_k.sqrt());
            }
            if lambda_c > 0.0 {
                hi = hi.min(2.0 / lambda_c);
            }
            let (mut f_lo, mut f_hi) = (f(&mut work, lo), f(&mut work, hi).max(0.0));
            if f_lo >= 0.0 {
                // Only possible through round-off at the lower bound: keep it, shrunk.
                lo *= 1.0 - 1e-9;
            } else {
                let mut side = 0i8;
                for _ in 0..200 {
                    if hi - lo <= 1e-12 * hi {
                        break;
                    }
                    let mut h = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
                    if !(h > lo && h < hi) {
                        h = 0.5 * (lo + hi);
                    }
                    let fh = f(&mut work, h);
                    if fh < 0.0 {
                        lo = h;
                        f_lo = fh;
                        if side == -1 {
                            f_hi *= 0.5;
                        }
                        side = -1;
                    } else {
                        hi = h;
                        f_hi = fh;
                        if side == 1 {
                            f_lo *= 0.5;
                        }
                        side = 1;
                    }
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

fn dot(u: &[Vec2], w: &[Vec2]) -> f64 {
    u.iter().zip(w).map(|(x, y)| x.dot(y)).sum()
}

/// λ_max of a symmetric PSD operator by the Lanczos process (no re-orthogonalisation: lost
/// orthogonality only duplicates converged Ritz values, and every Ritz value stays below
/// λ_max). The largest eigenvalue of the tridiagonal matrix comes from Sturm-sequence
/// bisection. Buffers are allocated once, at construction of the network.
#[derive(Debug)]
struct Lanczos {
    q_prev: Vec<Vec2>,
    q: Vec<Vec2>,
    w: Vec<Vec2>,
    tmp: Vec<Vec2>,
    alpha: Vec<f64>,
    beta: Vec<f64>,
}

impl Lanczos {
    fn new(n: usize) -> Self {
        let z = vec![Vec2::zeros(); n];
        Self { q_prev: z.clone(), q: z.clone(), w: z.clone(), tmp: z, alpha: Vec::new(), beta: Vec::new() }
    }

    /// λ_max(a K + b C).
    fn lambda_max(&mut self, ops: &LinearisedOperators, a: f64, b: f64) -> f64 {
        // Exact arithmetic would stop at the dimension; allow a little beyond it.
        let dim = 2 * ops.leader_count();
        let max_steps = dim + 16;
        self.q = start_vector(ops.leader_count());
        let nq = dot(&self.q, &self.q).sqrt();
        self.q.iter_mut().for_each(|x| *x /= nq);
        self.q_prev.iter_mut().for_each(|x| *x = Vec2::zeros());
        self.alpha.clear();
        self.beta.clear();
        let mut beta_prev = 0.0;
        let (mut theta, mut stable_checks) = (f64::NEG_INFINITY, 0);
        for j in 0..max_steps {
            ops.apply_combination(a, b, &self.q, &mut self.tmp, &mut self.w);
            let alpha = dot(&self.q, &self.w);
            for i in 0..self.w.len() {
                self.w[i] -= alpha * self.q[i] + beta_prev * self.q_prev[i];
            }
            let beta = dot(&self.w, &self.w).sqrt();
            self.alpha.push(alpha);
            let last = j + 1 == max_steps || !beta.is_finite() || beta <= 1e-13 * alpha.abs().max(beta_prev);
            if j % 8 == 7 || last {
                let t = tridiagonal_max(&self.alpha, &self.beta);
                if (t - theta).abs() <= 1e-14 * t.abs() {
                    stable_checks += 1;
                } else {
                    stable_checks = 0;
                }
                theta = t;
                if stable_checks >= 2 || last {
                    break;
                }
            }
            self.beta.push(beta);
            beta_prev = beta;
            std::mem::swap(&mut self.q_prev, &mut self.q);
            for i in 0..self.w.len() {
                self.q[i] = self.w[i] / beta;
            }
        }
        theta.max(0.0)
    }
}

/// Largest eigenvalue of the symmetric tridiagonal matrix with diagonal `a` and
/// off-diagonal `b` (`b.len() ≥ a.len() − 1`; extra entries ignored), by bisection on the
/// Sturm count.
fn tridiagonal_max(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len();
    if n == 0 {
        return 0.0;
    }
    let off = |i: usize| if i < n - 1 { b[i].abs() } else { 0.0 };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        let r = off(i) + if i > 0 { off(i - 1) } else { 0.0 };
        lo = lo.min(a[i] - r);
        hi = hi.max(a[i] + r);
    }
    // count(x) = number of eigenvalues < x.
    let count = |x: f64| {
        let mut c = 0usize;
        let mut d = 1.0;
        for i in 0..n {
            let b2 = if i > 0 { b[i - 1] * b[i - 1] } else { 0.0 };
            d = a[i] - x - if i > 0 { b2 / d } else { 0.0 };
            if d == 0.0 {
                d = -f64::MIN_POSITIVE.sqrt();
            }
            if d < 0.0 {
                c += 1;
            }
        }
        c
    };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi || hi - lo <= 1e-16 * hi.abs() {
            break;
        }
        if count(mid) == n { hi = mid } else { lo = mid }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::LeadersConfig;

    #[test]
    fn default_limits_match_math_section_7() {
        let cfg = LeadersConfig::default();
        let ladder = Ladder::new(cfg.count, cfg.spacing_m).unwrap();
        let s = StabilityLimits::compute(&ladder, &cfg);
        // ω_max = 33.3 rad/s and dt_max = 0.039 s (MATH.md §7). MATH's damping rate 34.4 1/s
        // adds the maxima c λ_L + k3 + k_v, an upper bound on λ_max(C) = 29.7 1/s.
        assert!((s.lambda_stiffness.sqrt() - 33.3).abs() < 0.1, "{s:?}");
        assert!(s.lambda_damping > 4.0 * 7.24 && s.lambda_damping <= 34.4, "{s:?}");
        assert!((s.semi_implicit_euler_s - 0.039).abs() < 5e-4, "{s:?}");
        assert!((s.rk4_s - 2.6 / 33.26).abs() < 1e-3, "{s:?}");
    }

    #[test]
    fn tridiagonal_max_matches_closed_form() {
        // tridiag(−1, 2, −1) of size n: λ_max = 2 − 2 cos(nπ/(n+1)).
        for n in [1usize, 2, 5, 50] {
            let a = vec![2.0; n];
            let b = vec![-1.0; n];
            let exact = 2.0 - 2.0 * (n as f64 * std::f64::consts::PI / (n as f64 + 1.0)).cos();
            assert!((tridiagonal_max(&a, &b) - exact).abs() < 1e-12, "n = {n}");
        }
        assert_eq!(tridiagonal_max(&[], &[]), 0.0);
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
