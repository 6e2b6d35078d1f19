//! Mesh maps between a physical quadrilateral and its virtual rectangle (MATH.md §4).
//!
//! [`Homography`] is the paper's perspective map T_h, built in closed form from projective
//! bases (§4.2(a)) on centred coordinates, with its inverse, both Jacobians and the time
//! derivative from the corner velocities (§4.4 route A). [`Bilinear`] is the C⁰ alternative of
//! §4.6. Both are plain `Copy` values; nothing here allocates.

use crate::error::FollowerError;
use herd_core::Vec2;
use nalgebra::{Matrix2, Matrix3, Vector3};

/// 2×2 matrix (Jacobians, ∂C/∂p blocks).
pub type Mat2 = Matrix2<f64>;
/// 3×3 matrix (homographies).
pub type Mat3 = Matrix3<f64>;

fn hom(p: Vec2) -> Vector3<f64> {
    Vector3::new(p.x, p.y, 1.0)
}

fn mean4(p: &[Vec2; 4]) -> Vec2 {
    (p[0] + p[1] + p[2] + p[3]) * 0.25
}

/// Projective basis of four points: `B` with `B e_k ∝ P̂_k` and `B (1,1,1) ∝ P̂_3`, and λ.
fn projective_basis(p: &[Vec2; 4]) -> Option<(Mat3, Vector3<f64>, Mat3)> {
    let pm = Mat3::from_columns(&[hom(p[0]), hom(p[1]), hom(p[2])]);
    let pinv = pm.try_inverse()?;
    let lambda = pinv * hom(p[3]);
    Some((pm * Mat3::from_diagonal(&lambda), lambda, pinv))
}

/// Smallest |λ_k| relative to the largest: 0 when three points are collinear.
fn basis_measure(lambda: &Vector3<f64>) -> f64 {
    let max = lambda.amax();
    if max > 0.0 && max.is_finite() { lambda.iter().fold(f64::INFINITY, |m, l| m.min(l.abs())) / max } else { 0.0 }
}

/// Below this relative projective-basis coefficient a quadrilateral counts as degenerate.
pub const DEGENERACY_TOLERANCE: f64 = 1e-9;

/// A perspective map from a physical quadrilateral (world frame) to a virtual one, with its
/// time derivative induced by the physical corners' velocities.
///
/// `H` (virtual from world) and `G = H⁻¹` (world from virtual) are sign-normalised so that the
/// homogeneous weights are positive at the corners, hence on the whole (convex) quadrilateral.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Homography {
    virtual_from_world: Mat3,
    world_from_virtual: Mat3,
    d_world_from_virtual_dt: Mat3,
}

impl Homography {
    /// The map taking `world[k]` to `virt[k]` (k = 0..4, no three collinear on either side),
    /// with `world_velocity[k]` the velocity of `world[k]` (the virtual corners are fixed).
    /// `mesh` only labels the error.
    pub fn from_corners(
        world: &[Vec2; 4],
        world_velocity: &[Vec2; 4],
        virt: &[Vec2; 4],
        mesh: usize,
    ) -> Result<Self, FollowerError> {
        let non_finite = world.iter().chain(world_velocity).chain(virt).any(|p| !(p.x.is_finite() && p.y.is_finite()));
        if non_finite {
            return Err(FollowerError::DegenerateMesh { mesh, measure: f64::NAN });
        }
        // Centre both sides (MATH.md §4.2 pitfall): G = S_w⁻¹ G' S_v.
        let c_w = mean4(world);
        let cdot_w = mean4(world_velocity);
        let c_v = mean4(virt);
        let w_c: [Vec2; 4] = std::array::from_fn(|k| world[k] - c_w);
        let wd_c: [Vec2; 4] = std::array::from_fn(|k| world_velocity[k] - cdot_w);
        let v_c: [Vec2; 4] = std::array::from_fn(|k| virt[k] - c_v);
        let degenerate = |measure: f64| FollowerError::DegenerateMesh { mesh, measure };
        let (b_w, lambda, pinv) = projective_basis(&w_c).ok_or(degenerate(0.0))?;
        let (b_v, lambda_v, _) = projective_basis(&v_c).ok_or(degenerate(0.0))?;
        let measure = basis_measure(&lambda).min(basis_measure(&lambda_v));
        if measure.is_nan() || measure < DEGENERACY_TOLERANCE {
            return Err(degenerate(measure));
        }
        let b_v_inv = b_v.try_inverse().ok_or(degenerate(0.0))?;
        // Route A: λ̇ = P⁻¹ (Ẋ̂_3 − Ṗ λ), Ḃ = Ṗ diag λ + P diag λ̇.
        let vel = |v: Vec2| Vector3::new(v.x, v.y, 0.0);
        let pdot = Mat3::from_columns(&[vel(wd_c[0]), vel(wd_c[1]), vel(wd_c[2])]);
        let lambda_dot = pinv * (vel(wd_c[3]) - pdot * lambda);
        let pm = Mat3::from_columns(&[hom(w_c[0]), hom(w_c[1]), hom(w_c[2])]);
        let b_dot = pdot * Mat3::from_diagonal(&lambda) + pm * Mat3::from_diagonal(&lambda_dot);
        let g_c = b_w * b_v_inv;
        let gdot_c = b_dot * b_v_inv;
        let s_w_inv = Mat3::new(1.0, 0.0, c_w.x, 0.0, 1.0, c_w.y, 0.0, 0.0, 1.0);
        let s_w_inv_dot = Mat3::new(0.0, 0.0, cdot_w.x, 0.0, 0.0, cdot_w.y, 0.0, 0.0, 0.0);
        let s_v = Mat3::new(1.0, 0.0, -c_v.x, 0.0, 1.0, -c_v.y, 0.0, 0.0, 1.0);
        let mut g = s_w_inv * g_c * s_v;
        let mut gdot = (s_w_inv_dot * g_c + s_w_inv * gdot_c) * s_v;
        // Normalise scale and sign of G (and Ġ with the same factor): y3 > 0 at the corners.
        let y3 = (g.row(2) * hom(virt[0]))[0];
        let norm = g.norm();
        if !(norm.is_finite() && norm > 0.0 && y3 != 0.0) {
            return Err(degenerate(measure));
        }
        let f = y3.signum() / norm;
        g *= f;
        gdot *= f;
        let mut h = g.try_inverse().ok_or(degenerate(measure))?;
        let w0 = (h.row(2) * hom(world[0]))[0];
        let hn = h.norm();
        if !(hn.is_finite() && w0 != 0.0) {
            return Err(degenerate(measure));
        }
        h *= w0.signum() / hn;
        Ok(Self { virtual_from_world: h, world_from_virtual: g, d_world_from_virtual_dt: gdot })
    }

    /// `H`: virtual from world (homogeneous), sign-normalised.
    pub fn virtual_from_world(&self) -> &Mat3 {
        &self.virtual_from_world
    }

    /// `G = H⁻¹` up to a positive scale: world from virtual.
    pub fn world_from_virtual(&self) -> &Mat3 {
        &self.world_from_virtual
    }

    /// `Ġ`, consistent with the scale of [`Self::world_from_virtual`].
    pub fn d_world_from_virtual_dt(&self) -> &Mat3 {
        &self.d_world_from_virtual_dt
    }

    /// The homogeneous weight `w(p) = h_3 · p̂` (positive on the mesh).
    #[inline]
    pub fn weight(&self, p_world: Vec2) -> f64 {
        let h = &self.virtual_from_world;
        h[(2, 0)] * p_world.x + h[(2, 1)] * p_world.y + h[(2, 2)]
    }

    /// `T(p)` and `w(p)`. The map is meaningful where `w > 0`.
    #[inline]
    pub fn to_virtual_with_weight(&self, p_world: Vec2) -> (Vec2, f64) {
        let y = self.virtual_from_world * hom(p_world);
        (Vec2::new(y.x / y.z, y.y / y.z), y.z)
    }

    /// `T(p)`.
    #[inline]
    pub fn to_virtual(&self, p_world: Vec2) -> Vec2 {
        self.to_virtual_with_weight(p_world).0
    }

    /// `T⁻¹(p̃)`.
    #[inline]
    pub fn to_world(&self, p_virtual: Vec2) -> Vec2 {
        let y = self.world_from_virtual * hom(p_virtual);
        Vec2::new(y.x / y.z, y.y / y.z)
    }

    /// `J_T = ∂T/∂p = (1/w) [I | −T(p)] H[:, 0..2]`.
    pub fn d_virtual_d_world(&self, p_world: Vec2) -> Mat2 {
        let (t, w) = self.to_virtual_with_weight(p_world);
        jac_of(&self.virtual_from_world, t, w)
    }

    /// `J_G = ∂T⁻¹/∂p̃ = J_T⁻¹` at corresponding points.
    pub fn d_world_d_virtual(&self, p_virtual: Vec2) -> Mat2 {
        let y = self.world_from_virtual * hom(p_virtual);
        let p = Vec2::new(y.x / y.z, y.y / y.z);
        jac_of(&self.world_from_virtual, p, y.z)
    }

    /// Material velocity `V(p̃)`: world velocity of the physical point attached to the fixed
    /// virtual point `p̃`.
    #[inline]
    pub fn material_velocity(&self, p_virtual: Vec2) -> Vec2 {
        let ph = hom(p_virtual);
        let y = self.world_from_virtual * ph;
        let yd = self.d_world_from_virtual_dt * ph;
        let p = Vec2::new(y.x / y.z, y.y / y.z);
        (Vec2::new(yd.x, yd.y) - p * yd.z) / y.z
    }

    /// `∂T/∂t (p) = −J_T(p) V(T(p))`.
    pub fn d_virtual_dt(&self, p_world: Vec2) -> Vec2 {
        let t = self.to_virtual(p_world);
        -(self.d_virtual_d_world(p_world) * self.material_velocity(t))
    }

    /// Map back (MATH.md §4.5): `ṗ = J_G(p̃) p̃̇ + V(p̃)`.
    #[inline]
    pub fn world_velocity(&self, p_virtual: Vec2, v_virtual: Vec2) -> Vec2 {
        let ph = hom(p_virtual);
        let y = self.world_from_virtual * ph;
        let yd = self.d_world_from_virtual_dt * ph;
        let p = Vec2::new(y.x / y.z, y.y / y.z);
        let jg = jac_of(&self.world_from_virtual, p, y.z);
        jg * v_virtual + (Vec2::new(yd.x, yd.y) - p * yd.z) / y.z
    }
}

/// `(1/w) [I | −x] M[:, 0..2]` for a homography M, the image x and its weight w.
#[inline]
fn jac_of(m: &Mat3, x: Vec2, w: f64) -> Mat2 {
    Mat2::new(
        m[(0, 0)] - x.x * m[(2, 0)],
        m[(0, 1)] - x.x * m[(2, 1)],
        m[(1, 0)] - x.y * m[(2, 0)],
        m[(1, 1)] - x.y * m[(2, 1)],
    ) / w
}

/// The bilinear map of MATH.md §4.6 from the virtual square `[a, a + ℓ] × [0, W]` onto a
/// physical quadrilateral with corners `(x_{2h−1}, x_{2h}, x_{2h+2}, x_{2h+1})`, which sit at
/// the virtual corners `(a, W), (a, 0), (a + ℓ, 0), (a + ℓ, W)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bilinear {
    corners: [Vec2; 4],
    velocities: [Vec2; 4],
    u0: f64,
    length: f64,
    width: f64,
}

impl Bilinear {
    /// A bilinear map; `corners` and `velocities` in the mesh's CCW corner order.
    pub fn new(corners: [Vec2; 4], velocities: [Vec2; 4], u0: f64, length: f64, width: f64) -> Self {
        Self { corners, velocities, u0, length, width }
    }

    #[inline]
    fn local(&self, p_virtual: Vec2) -> (f64, f64) {
        ((p_virtual.x - self.u0) / self.length, p_virtual.y / self.width)
    }

    #[inline]
    fn shape(s: f64, r: f64) -> [f64; 4] {
        [(1.0 - s) * r, (1.0 - s) * (1.0 - r), s * (1.0 - r), s * r]
    }

    /// `x(p̃)`: virtual to world.
    #[inline]
    pub fn to_world(&self, p_virtual: Vec2) -> Vec2 {
        let (s, r) = self.local(p_virtual);
        let n = Self::shape(s, r);
        self.corners.iter().zip(n).fold(Vec2::zeros(), |acc, (c, w)| acc + c * w)
    }

    /// `J_G = ∂x/∂p̃`.
    #[inline]
    pub fn d_world_d_virtual(&self, p_virtual: Vec2) -> Mat2 {
        let (s, r) = self.local(p_virtual);
        let [x0, x1, x2, x3] = self.corners;
        let du = ((1.0 - r) * (x2 - x1) + r * (x3 - x0)) / self.length;
        let dv = ((1.0 - s) * (x0 - x1) + s * (x3 - x2)) / self.width;
        Mat2::from_columns(&[du, dv])
    }

    /// Material velocity `V(p̃) = Σ N_a(s, r) ẋ_a`.
    #[inline]
    pub fn material_velocity(&self, p_virtual: Vec2) -> Vec2 {
        let (s, r) = self.local(p_virtual);
        let n = Self::shape(s, r);
        self.velocities.iter().zip(n).fold(Vec2::zeros(), |acc, (c, w)| acc + c * w)
    }

    /// Map back: `ṗ = J_G p̃̇ + V`.
    #[inline]
    pub fn world_velocity(&self, p_virtual: Vec2, v_virtual: Vec2) -> Vec2 {
        self.d_world_d_virtual(p_virtual) * v_virtual + self.material_velocity(p_virtual)
    }

    /// Inverse by Newton's method from the virtual centre; `None` when it does not converge
    /// (far outside the quadrilateral or a degenerate Jacobian).
    pub fn to_virtual(&self, p_world: Vec2) -> Option<Vec2> {
        let mut q = Vec2::new(self.u0 + 0.5 * self.length, 0.5 * self.width);
        let scale = self.length.max(self.width);
        for _ in 0..30 {
            let r = self.to_world(q) - p_world;
            let j = self.d_world_d_virtual(q);
            let step = j.try_inverse()? * r;
            q -= step;
            if !(q.x.is_finite() && q.y.is_finite()) {
                return None;
            }
            if step.norm() <= 1e-15 * scale {
                break;
            }
        }
        let residual = (self.to_world(q) - p_world).norm();
        let world_scale = (self.corners[2] - self.corners[0]).norm().max((self.corners[3] - self.corners[1]).norm());
        (residual <= 1e-9 * world_scale.max(f64::MIN_POSITIVE)).then_some(q)
    }
}

/// Largest tangential jump of the piecewise homography along a shared rung (MATH.md §4.6):
/// `W |√ρ_a − √ρ_b| / (√ρ_a + √ρ_b)`, with `ρ = w(x_{2h+2}) / w(x_{2h+1})` for each of the two
/// meshes sharing the rung `(x_{2h+1}, x_{2h+2})`.
pub fn rung_jump(before: &Homography, after: &Homography, rung_odd: Vec2, rung_even: Vec2, width: f64) -> f64 {
    let rho = |h: &Homography| h.weight(rung_even) / h.weight(rung_odd);
    let (a, b) = (rho(before), rho(after));
    if !(a > 0.0 && b > 0.0 && a.is_finite() && b.is_finite()) {
        return f64::NAN;
    }
    let (sa, sb) = (a.sqrt(), b.sqrt());
    width * (sa - sb).abs() / (sa + sb)
}
