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
        s += c.weight * inv / std::f64::consts::TAU * (-0.5 * d2 * inv).exp();
    }
    s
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
