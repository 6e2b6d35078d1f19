//! Cell integrals: area and centroid (shoelace), Gaussian-mixture mass and centroid by fan
//! quadrature, and the ridge moments behind ∂C/∂p (exact for φ ≡ 1, Gauss–Legendre otherwise).

use crate::density::{GaussianComponent, LANES, NODE_BLOCK, QuadratureRules, gaussian_values};
use crate::homography::Mat2;
use crate::polygon::cross;
use herd_core::Vec2;

/// A Gaussian mixture and the quadrature rules used with it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Mixture<'a> {
    /// Components of φ.
    pub(crate) components: &'a [GaussianComponent],
    /// Triangle and edge rules.
    pub(crate) rules: &'a QuadratureRules,
}

/// Area and centroid of a CCW polygon (shoelace, relative to `origin`).
#[inline]
pub(crate) fn shoelace(poly: &[Vec2], origin: Vec2) -> (f64, Vec2) {
    let m = poly.len();
    let (mut a2, mut c) = (0.0, Vec2::zeros());
    for k in 0..m {
        let a = poly[k] - origin;
        let b = poly[if k + 1 == m { 0 } else { k + 1 }] - origin;
        let cr = cross(a, b);
        a2 += cr;
        c += (a + b) * cr;
    }
    if a2 > 0.0 { (0.5 * a2, origin + c / (3.0 * a2)) } else { (0.0, origin) }
}

/// Node buffers of the quadrature loops, kept by the caller (one per chunk of cells) so that
/// no call initialises them.
#[derive(Clone, Debug)]
pub(crate) struct NodeScratch {
    x: [f64; NODE_BLOCK],
    y: [f64; NODE_BLOCK],
    w: [f64; NODE_BLOCK],
    phi: [f64; NODE_BLOCK],
}

impl Default for NodeScratch {
    fn default() -> Self {
        Self { x: [0.0; NODE_BLOCK], y: [0.0; NODE_BLOCK], w: [0.0; NODE_BLOCK], phi: [0.0; NODE_BLOCK] }
    }
}

/// Sums of `w φ`, `w φ x` and `w φ y` over nodes, in [`LANES`] partial sums per quantity
/// (node k goes to lane k mod [`LANES`]; the lanes are added at the end, (0 + 1) + (2 + 3)).
#[derive(Clone, Copy, Debug, Default)]
struct LaneSums {
    m: [f64; LANES],
    x: [f64; LANES],
    y: [f64; LANES],
}

impl LaneSums {
    /// Adds the first `len` nodes of `s` (padded with zero weights to a multiple of LANES).
    #[inline(always)]
    fn add(&mut self, s: &mut NodeScratch, len: usize) {
        let padded = len.next_multiple_of(LANES).min(NODE_BLOCK);
        s.w[len..padded].fill(0.0);
        s.phi[len..padded].fill(0.0);
        for k in (0..padded).step_by(LANES) {
            for l in 0..LANES {
                let f = s.w[k + l] * s.phi[k + l];
                self.m[l] += f;
                self.x[l] += s.x[k + l] * f;
                self.y[l] += s.y[k + l] * f;
            }
        }
    }

    #[inline(always)]
    fn total(&self) -> (f64, Vec2) {
        let sum = |v: &[f64; LANES]| (v[0] + v[1]) + (v[2] + v[3]);
        (sum(&self.m), Vec2::new(sum(&self.x), sum(&self.y)))
    }
}

/// Mass and centroid over the fan triangulation (origin, v_k, v_{k+1}) of a convex polygon.
/// The density is evaluated a block of nodes at a time ([`gaussian_values`]) and the sums are
/// kept in [`LANES`] partial sums, so the loops vectorise.
#[inline(always)]
pub(crate) fn fan_quadrature(poly: &[Vec2], origin: Vec2, mixture: Mixture<'_>, s: &mut NodeScratch) -> (f64, Vec2) {
    let Mixture { components: comps, rules } = mixture;
    let m = poly.len();
    let mut sums = LaneSums::default();
    for k in 0..m {
        let a = poly[k] - origin;
        let b = poly[if k + 1 == m { 0 } else { k + 1 }] - origin;
        let area = 0.5 * cross(a, b);
        if area <= 0.0 {
            continue;
        }
        for block in rules.triangle.chunks(NODE_BLOCK) {
            let len = block.len();
            for (j, &(bc, wj)) in block.iter().enumerate() {
                s.x[j] = a.x * bc[1] + b.x * bc[2];
                s.y[j] = a.y * bc[1] + b.y * bc[2];
                s.w[j] = area * wj;
            }
            gaussian_values(comps, origin, &s.x[..len], &s.y[..len], &mut s.phi[..len]);
            sums.add(s, len);
        }
    }
    let (mass, first) = sums.total();
    (mass, origin + first / mass)
}

/// `∫_{[a,b]} (q − c)(q − r)ᵀ dq` exactly (uniform density).
#[inline]
pub(crate) fn segment_moment(a: Vec2, b: Vec2, len: f64, c: Vec2, r: Vec2) -> Mat2 {
    let (ac, bc, ar, br) = (a - c, b - c, a - r, b - r);
    (ac * ar.transpose() * 2.0 + ac * br.transpose() + bc * ar.transpose() + bc * br.transpose() * 2.0) * (len / 6.0)
}

/// `∫_{[a,b]} φ (q − c)(q − r)ᵀ dq` for r = `rj` and r = `ri`, by Gauss–Legendre.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn segment_moment_weighted(
    a: Vec2,
    b: Vec2,
    len: f64,
    c: Vec2,
    rj: Vec2,
    ri: Vec2,
    mixture: Mixture<'_>,
    s: &mut NodeScratch,
) -> (Mat2, Mat2) {
    let Mixture { components: comps, rules } = mixture;
    let (mut sj, mut si) = (Mat2::zeros(), Mat2::zeros());
    let ab = b - a;
    for block in rules.edge.chunks(NODE_BLOCK) {
        let n = block.len();
        for (k, &(t, _)) in block.iter().enumerate() {
            s.x[k] = a.x + ab.x * t;
            s.y[k] = a.y + ab.y * t;
        }
        gaussian_values(comps, Vec2::zeros(), &s.x[..n], &s.y[..n], &mut s.phi[..n]);
        for (k, &(_, w)) in block.iter().enumerate() {
            let q = Vec2::new(s.x[k], s.y[k]);
            let f = w * s.phi[k];
            let qc = (q - c) * f;
            sj += qc * (q - rj).transpose();
            si += qc * (q - ri).transpose();
        }
    }
    (sj * len, si * len)
}
