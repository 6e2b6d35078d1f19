//! Cell integrals: area and centroid (shoelace), Gaussian-mixture mass and centroid by fan
//! quadrature, and the ridge moments behind ∂C/∂p (exact for φ ≡ 1, Gauss–Legendre otherwise).

use crate::density::{GaussianComponent, NODE_BLOCK, QuadratureRules, gaussian_values};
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

/// Mass and centroid over the fan triangulation (origin, v_k, v_{k+1}) of a convex polygon.
/// The density is evaluated a block of nodes at a time ([`gaussian_values`]); the sums run
/// over the nodes in the rule's order.
#[inline]
pub(crate) fn fan_quadrature(poly: &[Vec2], origin: Vec2, mixture: Mixture<'_>) -> (f64, Vec2) {
    let Mixture { components: comps, rules } = mixture;
    let m = poly.len();
    let (mut mass, mut first) = (0.0, Vec2::zeros());
    let ([mut rx, mut ry, mut phi], mut w) = ([[0.0; NODE_BLOCK]; 3], [0.0; NODE_BLOCK]);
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
                rx[j] = a.x * bc[1] + b.x * bc[2];
                ry[j] = a.y * bc[1] + b.y * bc[2];
                w[j] = area * wj;
            }
            gaussian_values(comps, origin, &rx[..len], &ry[..len], &mut phi[..len]);
            for (((&wj, &pj), &x), &y) in w[..len].iter().zip(&phi[..len]).zip(&rx[..len]).zip(&ry[..len]) {
                let f = wj * pj;
                mass += f;
                first += Vec2::new(x, y) * f;
            }
        }
    }
    (mass, origin + first / mass)
}

/// `∫_{[a,b]} (q − c)(q − r)ᵀ dq` exactly (uniform density).
#[inline]
pub(crate) fn segment_moment(a: Vec2, b: Vec2, len: f64, c: Vec2, r: Vec2) -> Mat2 {
    let (ac, bc, ar, br) = (a - c, b - c, a - r, b - r);
    (ac * ar.transpose() * 2.0 + ac * br.transpose() + bc * ar.transpose() + bc * br.transpose() * 2.0) * (len / 6.0)
}

/// `∫_{[a,b]} φ (q − c)(q − r)ᵀ dq` for r = `rj` and r = `ri`, by Gauss–Legendre.
#[inline]
pub(crate) fn segment_moment_weighted(
    a: Vec2,
    b: Vec2,
    len: f64,
    c: Vec2,
    rj: Vec2,
    ri: Vec2,
    mixture: Mixture<'_>,
) -> (Mat2, Mat2) {
    let Mixture { components: comps, rules } = mixture;
    let (mut sj, mut si) = (Mat2::zeros(), Mat2::zeros());
    let [mut qx, mut qy, mut phi] = [[0.0; NODE_BLOCK]; 3];
    let ab = b - a;
    for block in rules.edge.chunks(NODE_BLOCK) {
        let n = block.len();
        for (k, &(t, _)) in block.iter().enumerate() {
            qx[k] = a.x + ab.x * t;
            qy[k] = a.y + ab.y * t;
        }
        gaussian_values(comps, Vec2::zeros(), &qx[..n], &qy[..n], &mut phi[..n]);
        for (k, &(_, w)) in block.iter().enumerate() {
            let q = Vec2::new(qx[k], qy[k]);
            let f = w * phi[k];
            let qc = (q - c) * f;
            sj += qc * (q - rj).transpose();
            si += qc * (q - ri).transpose();
        }
    }
    (sj * len, si * len)
}
