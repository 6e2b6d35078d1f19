//! Virtual-domain densities φ and the quadrature rules used with them.

use crate::config::{DensityConfig, DensityKind};
use herd_core::Vec2;

/// One isotropic Gaussian component: `weight · exp(−‖q − mean‖² / (2σ²)) / (2πσ²)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaussianComponent {
    /// Mean, virtual frame.
    pub mean: Vec2,
    /// Standard deviation (> 0).
    pub sigma: f64,
    /// Weight (> 0).
    pub weight: f64,
}

/// A density over the virtual rectangle.
#[derive(Clone, Debug, PartialEq)]
pub enum Density {
    /// φ ≡ 1: closed-form (shoelace) masses, centroids and Jacobians.
    Uniform,
    /// A Gaussian mixture: fan-triangle quadrature for cells, Gauss–Legendre on edges.
    GaussianMixture {
        /// Components.
        components: Vec<GaussianComponent>,
        /// Quadrature rules.
        rules: QuadratureRules,
    },
}

impl Density {
    /// Default collapsed Gauss–Legendre order per direction on each fan triangle.
    pub const DEFAULT_TRIANGLE_ORDER: usize = 6;
    /// Default Gauss–Legendre points per Voronoi edge (Jacobian).
    pub const DEFAULT_EDGE_ORDER: usize = 8;

    /// From the (validated) `[followers.density]` table.
    pub fn from_config(cfg: &DensityConfig) -> Self {
        match cfg.kind {
            DensityKind::Uniform => Density::Uniform,
            DensityKind::GaussianMixture => Self::gaussian_mixture(
                cfg.components
                    .iter()
                    .map(|c| GaussianComponent {
                        mean: Vec2::new(c.mean[0], c.mean[1]),
                        sigma: c.sigma,
                        weight: c.weight,
                    })
                    .collect(),
                Self::DEFAULT_TRIANGLE_ORDER,
                Self::DEFAULT_EDGE_ORDER,
            ),
        }
    }

    /// A Gaussian mixture with the given quadrature orders (each clamped to 1..=64).
    pub fn gaussian_mixture(components: Vec<GaussianComponent>, triangle_order: usize, edge_order: usize) -> Self {
        Density::GaussianMixture { components, rules: QuadratureRules::new(triangle_order, edge_order) }
    }

    /// φ(q).
    #[inline]
    pub fn value(&self, q: Vec2) -> f64 {
        match self {
            Density::Uniform => 1.0,
            Density::GaussianMixture { components, .. } => gaussian_value(components, q),
        }
    }

    /// True for φ ≡ 1.
    pub fn is_uniform(&self) -> bool {
        matches!(self, Density::Uniform)
    }
}

#[inline]
pub(crate) fn gaussian_value(components: &[GaussianComponent], q: Vec2) -> f64 {
    let mut s = 0.0;
    for c in components {
        let inv = 1.0 / (c.sigma * c.sigma);
        let d2 = (q - c.mean).norm_squared();
        s += c.weight * inv / std::f64::consts::TAU * exp(-0.5 * d2 * inv);
    }
    s
}

/// Nodes per block of [`gaussian_values`] (a multiple of [`LANES`]).
pub(crate) const NODE_BLOCK: usize = 64;
/// Partial sums kept per accumulator of the quadrature loops (fixed, so results do not depend
/// on the instruction set).
pub(crate) const LANES: usize = 4;

/// `phi[k] = φ(origin + (rx[k], ry[k]))` for up to [`NODE_BLOCK`] nodes: the same arithmetic
/// as [`gaussian_value`], node by node, in loops without branches or calls (they vectorise).
#[inline(always)]
pub(crate) fn gaussian_values(components: &[GaussianComponent], origin: Vec2, rx: &[f64], ry: &[f64], phi: &mut [f64]) {
    let len = phi.len().min(rx.len()).min(ry.len()).min(NODE_BLOCK);
    let (rx, ry, phi) = (&rx[..len], &ry[..len], &mut phi[..len]);
    for (c_index, c) in components.iter().enumerate() {
        let inv = 1.0 / (c.sigma * c.sigma);
        let coef = c.weight * inv / std::f64::consts::TAU;
        let (mx, my) = (c.mean.x, c.mean.y);
        let term = |x: f64, y: f64| {
            let (dx, dy) = ((origin.x + x) - mx, (origin.y + y) - my);
            coef * exp(-0.5 * (dx * dx + dy * dy) * inv)
        };
        // The first component starts the sum (0 + t = t exactly for t ≥ 0).
        if c_index == 0 {
            phi.iter_mut().zip(rx).zip(ry).for_each(|((p, &x), &y)| *p = term(x, y));
        } else {
            phi.iter_mut().zip(rx).zip(ry).for_each(|((p, &x), &y)| *p += term(x, y));
        }
    }
}

/// e^x to within about one unit in the last place, for every finite x (0 below −745.2,
/// +∞ above 709.8), in plain arithmetic without branches or library calls, so that loops over
/// it vectorise and its cost does not depend on the state of the vector unit: glibc's `exp`
/// is VEX-encoded, and after AVX-512 code that used zmm16–31 (faer's GEMM kernels, which
/// `tvd-c` runs) every return from it into SSE code paid a state-transition penalty, which made
/// a Gaussian-density step 20× slower in a process that had run `tvd-c` before.
///
/// Cody–Waite reduction x = k ln 2 + r, |r| ≤ ln 2 / 2, a degree-13 Taylor polynomial for e^r
/// (truncation below 5e-18) and the scale 2^k applied as two powers of two (exact down to the
/// subnormal range).
#[inline(always)]
pub(crate) fn exp(x: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52: adding it rounds to an integer
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000); // ln 2 to 32 bits
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76); // ln 2 − LN2_HI
    const INV_FACT: [f64; 14] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let x = x.clamp(-745.2, 709.8);
    let k = (x * std::f64::consts::LOG2_E + SHIFT) - SHIFT;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let mut p = INV_FACT[13];
    for &c in INV_FACT[..13].iter().rev() {
        p = p * r + c;
    }
    // 2^k = 2^k1 · 2^k2 with k1 = round(k / 2): both factors are normal for k in [−1075, 1025].
    let k1 = (k * 0.5 + SHIFT) - SHIFT;
    let k2 = k - k1;
    let pow2 = |e: f64| f64::from_bits(((e + SHIFT).to_bits().wrapping_sub(SHIFT.to_bits()).wrapping_add(1023)) << 52);
    p * pow2(k1) * pow2(k2)
}

/// Gauss–Legendre nodes and weights on [0, 1].
pub fn gauss_legendre_01(n: usize) -> Vec<(f64, f64)> {
    let n = n.clamp(1, 64);
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        // Newton on P_n from the Chebyshev-like initial guess.
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 1 { x } else { p1 };
            let pnm1 = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pnm1) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push((0.5 * (1.0 - x), 0.5 * w));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Quadrature rules for a general density.
#[derive(Clone, Debug, PartialEq)]
pub struct QuadratureRules {
    /// Triangle rule: barycentric weights `(b0, b1, b2)` and weight `ω`, with
    /// `∫_T f ≈ |T| Σ ω f(b0 P0 + b1 P1 + b2 P2)` (collapsed Gauss–Legendre, Σ ω = 1).
    pub triangle: Vec<([f64; 3], f64)>,
    /// Edge rule on [0, 1]: `(t, ω)`, Σ ω = 1.
    pub edge: Vec<(f64, f64)>,
}

impl QuadratureRules {
    /// Rules of the given orders (clamped to 1..=64).
    pub fn new(triangle_order: usize, edge_order: usize) -> Self {
        let gl = gauss_legendre_01(triangle_order);
        let mut triangle = Vec::with_capacity(gl.len() * gl.len());
        // q = (1−s) P0 + s(1−t) P1 + s t P2, dq = 2|T| s ds dt.
        for &(s, ws) in &gl {
            for &(t, wt) in &gl {
                triangle.push(([1.0 - s, s * (1.0 - t), s * t], 2.0 * ws * wt * s));
            }
        }
        Self { triangle, edge: gauss_legendre_01(edge_order) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for n in 1..12 {
            let rule = gauss_legendre_01(n);
            for deg in 0..(2 * n) {
                let approx: f64 = rule.iter().map(|&(x, w)| w * x.powi(deg as i32)).sum();
                assert!((approx - 1.0 / (deg as f64 + 1.0)).abs() < 1e-14, "n={n} deg={deg}");
            }
        }
    }

    #[test]
    fn exp_is_within_an_ulp_or_two_of_std() {
        let mut worst = 0.0f64;
        let mut x = -745.0f64;
        while x < 709.0 {
            for y in [x, x + 1e-9, x + 0.123_456_789] {
                let (got, want) = (exp(y), y.exp());
                if want >= f64::MIN_POSITIVE {
                    worst = worst.max(((got - want) / want).abs());
                } else {
                    assert!((got - want).abs() <= 2.0 * 4.9e-324, "{y}: {got:e} vs {want:e}");
                }
            }
            x += 0.0137;
        }
        assert!(worst < 3.0 * f64::EPSILON, "relative error {worst:e}");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-1e6), 0.0);
        assert_eq!(exp(1e6), f64::INFINITY);
    }

    #[test]
    fn batched_values_equal_the_pointwise_ones() {
        let comps = [
            GaussianComponent { mean: Vec2::new(0.3, 0.2), sigma: 0.4, weight: 1.0 },
            GaussianComponent { mean: Vec2::new(-1.0, 0.5), sigma: 0.1, weight: 0.25 },
        ];
        let origin = Vec2::new(0.1, -0.2);
        let rx: Vec<f64> = (0..NODE_BLOCK).map(|k| (k as f64 * 0.37).sin()).collect();
        let ry: Vec<f64> = (0..NODE_BLOCK).map(|k| (k as f64 * 0.91).cos()).collect();
        let mut phi = vec![f64::NAN; 40];
        gaussian_values(&comps, origin, &rx, &ry, &mut phi);
        for k in 0..40 {
            assert_eq!(phi[k], gaussian_value(&comps, origin + Vec2::new(rx[k], ry[k])), "{k}");
        }
    }

    #[test]
    fn triangle_rule_integrates_monomials() {
        let r = QuadratureRules::new(5, 5);
        // Reference triangle (0,0),(1,0),(0,1): ∫ x^a y^b = a! b! / (a+b+2)!
        let fact = |n: u32| (1..=n).map(f64::from).product::<f64>();
        for a in 0..5 {
            for b in 0..(5 - a) {
                let approx: f64 =
                    r.triangle.iter().map(|&(bc, w)| 0.5 * w * bc[1].powi(a as i32) * bc[2].powi(b as i32)).sum();
                let exact = fact(a) * fact(b) / fact(a + b + 2);
                assert!((approx - exact).abs() < 1e-15, "{a} {b}");
            }
        }
    }
}
