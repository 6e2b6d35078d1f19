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
//! condition `h² ω² + 2hγ < 4`; in general it is sufficient. The limit is the largest such h.
//! Plain explicit Euler amplifies every undamped mode by `√(1 + ω² h²)` per step and is not
//! offered.
//!
//! **The limit is one root, not a search in h.** With `t = 2/h`, `4I − h²K − 2hC ≻ 0` is
//! `P(t) = t² I − t C − K ≻ 0`. For a unit vector u, `uᵀP(t)u = t² − t c(u) − k(u)` (c, k the
//! Rayleigh quotients of C and K) is positive for t > 0 exactly when
//! `t > t(u) = (c + √(c² + 4k))/2`. So P(t) ≻ 0 ⇔ `t > t* = max_u t(u)`, and the semi-implicit
//! Euler limit is **`h* = 2/t*`**. (t* is the largest eigenvalue of the quadratic eigenproblem
//! `det P(t) = 0`, whose roots are all real, and of the symmetric `[[C, Gᵀ], [G, 0]]` for any
//! `K = GᵀG`.) For commuting K and C, per mode, `h* = 4/(γ + √(γ² + 4ω²))`, Jury's bound.
//! Since t(u) grows with c and k, `max(√λ_K, λ_C) ≤ t* ≤ (λ_C + √(λ_C² + 4λ_K))/2`.
//! For the defaults (λ_K = 1106 1/s², ω_max = 33.3 rad/s, λ_C = 29.7 1/s) `h*` = 0.0391 s,
//! MATH.md §7's 0.039 s; the tests check it against the exact spectral limit of the dense
//! linear amplification matrix.
//!
//! **RK4**: every eigenvalue μ of the linear system solves `μ² + c μ + k = 0` with
//! `c = u*Cu/u*u ∈ [0, λ_C]` and `k = u*Ku/u*u ∈ [0, λ_K]`, so `Re μ ≤ 0` and
//! `|μ| ≤ max(√λ_K, λ_C)`. The RK4 stability region contains the closed left half-disk of
//! radius [`RK4_HALF_DISK_RADIUS`] = 2.6 (its smallest left-half-plane boundary radius is
//! 2.6156, at 122.7°), so `h ≤ 2.6 / max(√λ_K, λ_C)` is sufficient.
//!
//! # Computation: certified upper bounds by block Cholesky
//!
//! λ_K, λ_C and t* are each the largest root σ* of a pencil that is positive definite
//! exactly above it: `σI − K`, `σI − C`, `σ²I − σC − K`. Every returned value is a σ at
//! which that was *proved* by a factorisation, so it is an upper bound on σ*, and both
//! limits are lower bounds on the true ones (safe) whatever the search did on the way.
//!
//! Why this and not the alternatives: a Ritz value (Lanczos, as before) is a *lower* bound on
//! λ_max, and a residual bound only certifies the largest eigenvalue given a gap estimate; a
//! Fourier analysis of the uniform ladder plus Weyl's inequality for the head terms is
//! rigorous but adds their whole norm (λ_C ≤ 34.4 1/s against 29.7 1/s for the defaults); a
//! dense eigen-solve costs O(M³). Deciding P(σ) ≻ 0 by factorisation is exact, O(M), and its
//! floating-point error is bounded a priori; the search only has to propose good σ.
//!
//! * **Structure.** With row r holding the (x, y) of leaders 2r and 2r + 1, K and C are block
//!   tridiagonal with 4 × 4 blocks, and uniform: one diagonal block for the head row, one for
//!   the tail row, one for every row between, one coupling block (`blocks`; they are read off
//!   [`LinearisedOperators`] of the 6-leader ladder). The blocks are normalised first
//!   (`λ(αK) = αλ(K)`, `t*(α²K, αC) = α t*(K, C)`, α from Gershgorin), so every number is O(1)
//!   whatever the units.
//! * **The test.** P(σ) ≻ 0 iff block Cholesky (`D₀ = P₀₀`, `D_r = L_r L_rᵀ`,
//!   `W_r = L_r⁻¹ P_{r,r+1}`, `D_{r+1} = P_{r+1,r+1} − W_rᵀ W_r`) finds every pivot block
//!   positive definite: O(M) time, O(1) memory (a block Sturm count that only asks "no
//!   eigenvalue above σ?"). In floating point a factorisation that completes is the exact
//!   one of `P(σ) + E` with `|E| ≤ γ_{w+1} |Lᵀ||L|` (the backward error of Cholesky, Higham,
//!   *Accuracy and Stability of Numerical Algorithms*, ch. 10, with n replaced by the
//!   bandwidth w = 7), so `‖E‖₂ ≤ (2w + 1) γ_{w+1} max pᵢᵢ ≈ 1.3e-14 max pᵢᵢ`; forming and
//!   scaling P(σ) costs at most `4u (a + b‖C‖ + c‖K‖)` more (Gershgorin). The test factors
//!   `P(σ) − δI` with `δ = 1e-13 (a + b‖C‖ + c‖K‖)`, seven times both, so success proves
//!   P(σ) ≻ 0; the price is that bounds are about δ (2e-13 to 5e-13 relative) above σ*.
//! * **The search** (M ≤ 2000). Inverse iteration `x ← P(σ_hi)⁻¹ x`, with the current
//!   certified bound σ_hi as the shift, drives x to the top mode; its Rayleigh functional
//!   (`xᵀKx/xᵀx` for the linear pencils, t(x) for the quadratic one) is a lower bound on σ*.
//!   The next candidate is that lower bound plus its last gain (at least twice the margin),
//!   at most halfway to σ_hi; a candidate that fails the test raises the lower end and
//!   quadruples the next step. As σ_hi closes on σ* the iteration's contraction
//!   `(σ_hi − σ*)/(σ_hi − σ₂)` goes to zero, so convergence is superlinear: 1 to 11 steps
//!   (one solve and at most one factorisation each) per root, stopping when the bracket is
//!   below 2e-13 relative plus two margins (so within about 5e-13 of σ*). The start is
//!   Gershgorin's bound and a vector alternating from row to row (the top modes of a spring
//!   chain zig-zag); for t*, the bracket above and the better of the λ_K and λ_C iterates.
//!   For the defaults (M = 10) the whole computation takes about 0.1 M instructions, against
//!   2.0 M for the Lanczos process with regula falsi in h that it replaces.
//! * **Long ladders** (M > 2000), whose spectrum top is dense (gaps O(1/M²)), so inverse
//!   iteration would crawl. The (M − 2)-leader ladder's P(σ) is the leading block of the
//!   M-leader one's plus a positive semi-definite term (b and c times the springs to the last
//!   row), so whenever the longer ladder passes the test the shorter one does: σ* never
//!   decreases with M. It converges to the semi-infinite ladder's, in practice as O(1/M²) at a
//!   band edge and faster for a head mode above the band. So the 2000-leader root is solved as
//!   above, and the whole ladder is tested at `σ*(2000)(1 + ε)` for ε = 1e-10, 4e-10, 1.6e-9,
//!   … until it passes (a failing test stops at its first non-positive pivot). For the
//!   defaults the result is 4e-6 relative above σ*(2000) for every M ≥ 4000 (limit
//!   0.0366883 s against 0.0366885 s for M = 2000; the tests bound the gap by 1e-4, and since
//!   the exact limit of the longer ladder lies between, by 1e-4 of it), in about 20 ms for
//!   M = 10⁵ and 0.15 s for M = 10⁶ (release), with O(1) memory beyond the ladder.
//!
//! The tests compare the result with dense eigen-solvers and, for M up to 2000, with a
//! converged Lanczos process; `examples/stability_limit.rs` prints the figures.

use crate::config::LeadersConfig;
use crate::config::{DamperKind, IntegratorKind};
use crate::topology::Ladder;
use herd_core::Vec2;
use herd_core::domain::ladder_rest_positions;

mod blocks;

use blocks::{Factor, RowBlocks, RowVector, is_positive_definite};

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

    /// K and C as dense 2M × 2M matrices (index `2·leader + axis`), by applying the sparse
    /// operators to unit vectors: O(M²) memory, for small ladders, tests and examples.
    pub fn dense(&self) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
        let m = self.leader_count();
        let n = 2 * m;
        let (mut k, mut c) = (nalgebra::DMatrix::zeros(n, n), nalgebra::DMatrix::zeros(n, n));
        let mut u = vec![Vec2::zeros(); m];
        let (mut ku, mut cu) = (vec![Vec2::zeros(); m], vec![Vec2::zeros(); m]);
        for j in 0..n {
            u.iter_mut().for_each(|x| *x = Vec2::zeros());
            u[j / 2][j % 2] = 1.0;
            self.apply_stiffness(&u, &mut ku);
            self.apply_damping(&u, &mut cu);
            for i in 0..n {
                k[(i, j)] = ku[i / 2][i % 2];
                c[(i, j)] = cu[i / 2][i % 2];
            }
        }
        (k, c)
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
}

/// The stability numbers of one network.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityLimits {
    /// λ_max(K), 1/s² (ω_max²): a certified upper bound, at most about 5e-13 relative above
    /// the exact value for M ≤ 2000 (see the module docs for longer ladders).
    pub lambda_stiffness: f64,
    /// λ_max(C), 1/s: a certified upper bound, as `lambda_stiffness`.
    pub lambda_damping: f64,
    /// Semi-implicit Euler limit, seconds: a certified lower bound on the largest h with
    /// `λ_max(h²K + 2hC) < 4`, as close as the λ.
    pub semi_implicit_euler_s: f64,
    /// RK4 limit, seconds: `2.6 / max(√λ_K, λ_C)` of the bounds above.
    pub rk4_s: f64,
}

impl StabilityLimits {
    /// Computes the limits for `ladder` with `params` (see the module docs). Never panics and
    /// always returns promptly: parameters that overflow the analysis give NaN limits, which
    /// [`crate::LeaderNetwork::check_time_step`] reports (validated parameters never do).
    pub fn compute(ladder: &Ladder, params: &LeadersConfig) -> Self {
        let rows = ladder.leader_count() / 2;
        let (k, c) = RowBlocks::of_ladder(ladder.leader_count(), params);
        let mut search = Search::default();
        let (lambda_k, x_k) = search.largest_eigenvalue(&k, rows);
        let (lambda_c, x_c) = search.largest_eigenvalue(&c, rows);
        let t = search.largest_quadratic_root(&k, &c, [lambda_k, lambda_c], rows, [x_k, x_c]);
        // λ_max(h² K + 2h C) < 4 ⇔ h < 2/t* (module docs), and t ≥ t*.
        let semi = reciprocal_limit(2.0, t);
        let rate = if lambda_k.is_nan() || lambda_c.is_nan() { f64::NAN } else { lambda_k.sqrt().max(lambda_c) };
        let rk4 = reciprocal_limit(RK4_HALF_DISK_RADIUS, rate);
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

/// `numerator / rate` seconds; no limit for a zero rate, NaN for a NaN one.
fn reciprocal_limit(numerator: f64, rate: f64) -> f64 {
    if rate > 0.0 {
        numerator / rate
    } else if rate == 0.0 {
        f64::INFINITY
    } else {
        f64::NAN
    }
}

/// Ladders of up to this many rows (2000 leaders) are solved to full precision; the root of a
/// longer one is bracketed from this one's (module docs).
const EXACT_ROWS: usize = 1000;

/// Relative safety margin of a definiteness test: `P(σ) − δI` is factored, with
/// δ = `MARGIN` × (a + b‖C‖ + c‖K‖) (module docs).
const MARGIN: f64 = 1e-13;

/// A search stops when its certified upper bound is within this, relative, plus two margins,
/// of its lower bound.
const TOLERANCE: f64 = 2e-13;

/// Cap on the inverse-iteration steps of one search (1 to 11 are needed).
const MAX_ITERATIONS: usize = 200;

/// First relative step above the 2000-leader root when testing a longer ladder.
const FIRST_EXCESS: f64 = 1e-10;

/// `P(σ) = a(σ) I − b(σ) C − c(σ) K` for normalised K and C: `σ I − K` (linear) or
/// `σ² I − σ C − K` (quadratic). For σ > 0 it is positive definite exactly above its largest
/// root σ* (module docs).
#[derive(Clone, Copy, Debug)]
struct Pencil {
    k: RowBlocks,
    c: RowBlocks,
    quadratic: bool,
    /// Gershgorin bounds of `k` and `c` (≤ 1), which scale the margin.
    norm_k: f64,
    norm_c: f64,
}

impl Pencil {
    /// λ_max of one operator: `σ I − s`.
    fn linear(s: RowBlocks, norm: f64) -> Self {
        Self { k: s, c: RowBlocks::zero(), quadratic: false, norm_k: norm, norm_c: 0.0 }
    }

    fn coefficients(&self, sigma: f64) -> (f64, f64, f64) {
        if self.quadratic { (sigma * sigma, sigma, 1.0) } else { (sigma, 0.0, 1.0) }
    }

    /// The blocks of `P(σ) − δ I`.
    fn at(&self, sigma: f64) -> RowBlocks {
        let (a, b, c) = self.coefficients(sigma);
        let margin = MARGIN * (a + b * self.norm_c + c * self.norm_k);
        RowBlocks::combine(&self.k, &self.c, a, b, c, margin)
    }

    /// The margin δ of [`Self::at`] as a shift of σ: P's slope in σ is 1 (linear), and at
    /// least σ at and above the root (quadratic: `2σ − c ≥ σ` there).
    fn margin(&self, sigma: f64) -> f64 {
        let (a, b, c) = self.coefficients(sigma);
        let m = MARGIN * (a + b * self.norm_c + c * self.norm_k);
        if self.quadratic { m / sigma } else { m }
    }

    /// The Rayleigh functional: the positive root of `xᵀ P(σ) x = 0`, a lower bound on σ*
    /// (σ* is its maximum over x).
    fn functional(&self, x: &[RowVector]) -> f64 {
        let xx: f64 = x.iter().map(|v| v.norm_squared()).sum();
        let k = self.k.quadratic_form(x) / xx;
        if self.quadratic {
            let c = self.c.quadratic_form(x) / xx;
            0.5 * (c + (c * c + 4.0 * k.max(0.0)).sqrt())
        } else {
            k
        }
    }
}

/// Buffers of the searches of one [`StabilityLimits::compute`]: two factors (the current
/// shift's and a candidate's) and the iterate.
#[derive(Debug, Default)]
struct Search {
    factor: Factor,
    spare: Factor,
    x: Vec<RowVector>,
}

impl Search {
    /// A certified upper bound on λ_max(`s`) (`rows` rows), and the last iterate.
    fn largest_eigenvalue(&mut self, s: &RowBlocks, rows: usize) -> (f64, Vec<RowVector>) {
        let g = s.gershgorin(rows);
        self.x = start_vector(rows.min(EXACT_ROWS));
        let lambda = if g == 0.0 {
            0.0
        } else if g.is_finite() {
            g * self.largest_root(&Pencil::linear(s.scaled(1.0 / g), 1.0), rows, 1.0, 0.0)
        } else {
            f64::NAN
        };
        (lambda, std::mem::take(&mut self.x))
    }

    /// A certified upper bound on the largest root t* of `t² I − t C − K`, given upper bounds
    /// `[λ_K, λ_C]` and the last iterates of their searches.
    fn largest_quadratic_root(
        &mut self,
        k: &RowBlocks,
        c: &RowBlocks,
        [lambda_k, lambda_c]: [f64; 2],
        rows: usize,
        iterates: [Vec<RowVector>; 2],
    ) -> f64 {
        let (gk, gc) = (k.gershgorin(rows), c.gershgorin(rows));
        // Units in which ‖K‖, ‖C‖ ≤ 1: t*(α²K, αC) = α t*(K, C).
        let alpha = gk.sqrt().max(gc);
        if !(alpha.is_finite() && lambda_k.is_finite() && lambda_c.is_finite()) {
            return f64::NAN;
        }
        if alpha == 0.0 {
            return 0.0;
        }
        let p = Pencil {
            k: k.scaled(1.0 / alpha).scaled(1.0 / alpha),
            c: c.scaled(1.0 / alpha),
            quadratic: true,
            norm_k: gk / alpha / alpha,
            norm_c: gc / alpha,
        };
        let (lk, lc) = (lambda_k / alpha / alpha, lambda_c / alpha);
        let upper = 0.5 * (lc + (lc * lc + 4.0 * lk).sqrt());
        let [a, b] = iterates;
        let (fa, fb) = (p.functional(&a), p.functional(&b));
        let (lower, x) = if fa >= fb { (fa, a) } else { (fb, b) };
        self.x = x;
        alpha * self.largest_root(&p, rows, upper, if lower.is_finite() { lower } else { 0.0 })
    }

    /// A certified upper bound on the largest root σ* of `p` on `rows` rows, from an upper
    /// bound `upper` (doubled until certified) and a lower bound `lower`, starting from the
    /// iterate in `self.x` (module docs). NaN if nothing can be certified.
    fn largest_root(&mut self, p: &Pencil, rows: usize, upper: f64, lower: f64) -> f64 {
        let exact = rows.min(EXACT_ROWS);
        let mut hi = upper;
        let mut doublings = 0;
        while !self.factor.factor(&p.at(hi), exact) {
            hi *= 2.0;
            doublings += 1;
            if doublings > 64 || !hi.is_finite() {
                return f64::NAN;
            }
        }
        // `best`: the best Rayleigh functional, a lower bound on σ*; `failed`: the largest
        // candidate that failed the test (so σ* > failed − margin).
        let mut best = lower.clamp(0.0, hi);
        let mut failed = best;
        let mut boost = 1.0;
        for _ in 0..MAX_ITERATIONS {
            self.factor.solve(&mut self.x);
            let norm = self.x.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt();
            if norm > 0.0 && norm.is_finite() {
                self.x.iter_mut().for_each(|v| *v /= norm);
            } else {
                self.x = start_vector(exact);
            }
            let f = p.functional(&self.x).min(hi);
            let gain = if f > best { f - best } else { 0.0 };
            best = best.max(f);
            let margin = p.margin(hi);
            if hi - best.max(failed - margin) <= TOLERANCE * hi + 2.0 * margin {
                break;
            }
            // The functional converges at least linearly: its last gain estimates its error.
            let base = best.max(failed);
            let step = boost * gain.max(2.0 * margin + 0.25 * TOLERANCE * hi);
            let candidate = base + step.min(0.5 * (hi - base));
            if self.spare.factor(&p.at(candidate), exact) {
                std::mem::swap(&mut self.factor, &mut self.spare);
                hi = candidate;
                boost = 1.0;
            } else {
                failed = candidate;
                boost *= 4.0;
            }
        }
        if rows == exact {
            return hi;
        }
        // A longer ladder: its root is at least the 2000-leader one's, and in practice only
        // a few 1e-6 above it (module docs). Step up until the whole ladder passes.
        let mut excess = FIRST_EXCESS;
        for _ in 0..64 {
            let candidate = hi * (1.0 + excess);
            if is_positive_definite(&p.at(candidate), rows) {
                return candidate;
            }
            excess *= 4.0;
        }
        f64::NAN
    }
}

/// The start of inverse iteration, one [`RowVector`] per row: deterministic, with components
/// in every mode (no symmetry), and alternating in sign from row to row, since the top modes
/// of a chain of springs are its zig-zag ones (this halves the iterations for long ladders).
fn start_vector(rows: usize) -> Vec<RowVector> {
    let f = |k: usize| {
        let t = k as f64;
        Vec2::new((1.0 + 0.7548776662 * t).sin() + 0.3, (2.0 + 0.5698402910 * t).cos() - 0.2)
    };
    (0..rows)
        .map(|r| {
            let (a, b) = (f(2 * r), f(2 * r + 1));
            let sign = if r % 2 == 0 { 1.0 } else { -1.0 };
            RowVector::new(a.x, a.y, b.x, b.y) * sign
        })
        .collect()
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
    fn parameters_that_overflow_the_analysis_give_nan_limits_promptly() {
        // `validate` rejects all of these; `compute` must still neither panic nor hang.
        let d = LeadersConfig::default();
        for (cfg, what) in [
            (LeadersConfig { mass_kg: 1e-308, ..d }, "mass_kg = 1e-308"),
            (LeadersConfig { stiffness: 1e308, ..d }, "stiffness = 1e308"),
            (LeadersConfig { damping: 1e308, ..d }, "damping = 1e308"),
            (LeadersConfig { tracking_servo: f64::INFINITY, ..d }, "tracking_servo = inf"),
            (LeadersConfig { mass_kg: f64::NAN, ..d }, "mass_kg = NaN"),
        ] {
            for count in [10, 4000] {
                let s = StabilityLimits::compute(&Ladder::new(count, 1.0).unwrap(), &cfg);
                for limit in [s.semi_implicit_euler_s, s.rk4_s] {
                    assert!(limit.is_nan() || (limit.is_finite() && limit > 0.0), "{what}, M = {count}: {s:?}");
                }
            }
        }
        // Without any stiffness or damping there is no limit.
        let free = LeadersConfig {
            stiffness: 0.0,
            damping: 0.0,
            friction: 0.0,
            tracking_servo: 0.0,
            orienting_gain: 0.0,
            ..d
        };
        let s = StabilityLimits::compute(&Ladder::new(10, 1.0).unwrap(), &free);
        assert_eq!((s.semi_implicit_euler_s, s.rk4_s), (f64::INFINITY, f64::INFINITY), "{s:?}");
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
