//! Planar geometry: the project's vector type and small predicates.
//!
//! Points and vectors are both [`Vec2`] (nalgebra `Vector2<f64>`); names carry the frame
//! (`p_world`, `p_virtual`). Angles are radians inside the code.

use serde::{Deserialize, Serialize};

/// The project's 2-D vector and point type (metres unless a name says otherwise).
pub type Vec2 = nalgebra::Vector2<f64>;

/// The point of the segment from `inner` to `v` farthest along it whose norm is at most
/// `limit` (`inner` itself when `‖inner‖ ≥ limit`, scaled down to the limit; `v` when
/// `‖v‖ ≤ limit`). The safety filters slow a velocity down this way towards a velocity that
/// meets every constraint (`inner`): the segment between two points of a convex set stays in
/// it. With `inner = 0` this is plain scaling.
pub fn limit_norm_towards(inner: Vec2, v: Vec2, limit: f64) -> Vec2 {
    let speed_sq = v.norm_squared();
    if speed_sq <= limit * limit {
        return v;
    }
    if inner == Vec2::zeros() {
        return v * (limit / speed_sq.sqrt());
    }
    let inner_sq = inner.norm_squared();
    if inner_sq >= limit * limit {
        return inner * (limit / inner_sq.sqrt());
    }
    // ‖inner + s d‖ = limit for s in (0, 1): a s² + b s + c = 0 with c < 0.
    let d = v - inner;
    let (a, b, c) = (d.norm_squared(), 2.0 * inner.dot(&d), inner_sq - limit * limit);
    let s = ((-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)).clamp(0.0, 1.0);
    inner + d * s
}

/// 2-D cross product (z component of `a × b`).
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The right-hand normal of a direction: `n_R(τ) = (τ_y, −τ_x)` (MATH.md notation).
#[inline]
pub fn right_normal(tau: Vec2) -> Vec2 {
    Vec2::new(tau.y, -tau.x)
}

/// Unit vector at `angle_rad` from the x axis.
#[inline]
pub fn unit_from_angle(angle_rad: f64) -> Vec2 {
    Vec2::new(angle_rad.cos(), angle_rad.sin())
}

/// Signed area of a polygon by the shoelace formula (positive for counter-clockwise).
pub fn signed_area(points: &[Vec2]) -> f64 {
    let n = points.len();
    if n < 3 {
        return 0.0;
    }
    let mut twice = 0.0;
    for i in 0..n {
        twice += cross(points[i], points[(i + 1) % n]);
    }
    0.5 * twice
}

/// Smallest corner cross product `(p_{i} − p_{i−1}) × (p_{i+1} − p_i)` of a closed polygon.
///
/// Strictly positive exactly when the polygon is strictly convex and counter-clockwise
/// (for a simple polygon); it is the "four left turns" test of MATH.md §3.
pub fn min_corner_cross(points: &[Vec2]) -> f64 {
    let n = points.len();
    let mut min = f64::INFINITY;
    for i in 0..n {
        let prev = points[(i + n - 1) % n];
        let cur = points[i];
        let next = points[(i + 1) % n];
        min = min.min(cross(cur - prev, next - cur));
    }
    min
}

/// True when the closed polygon is strictly convex and counter-clockwise.
pub fn is_strictly_convex_ccw(points: &[Vec2]) -> bool {
    points.len() >= 3 && min_corner_cross(points) > 0.0 && signed_area(points) > 0.0
}

/// A position with a heading (radians, counter-clockwise from +x).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose2 {
    /// Position, world frame, metres.
    pub position: Vec2,
    /// Heading, radians.
    pub heading_rad: f64,
}

impl Pose2 {
    /// The unit direction of the heading.
    pub fn direction(&self) -> Vec2 {
        unit_from_angle(self.heading_rad)
    }
}

/// An axis-aligned box `[min, max]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb2 {
    /// Lower-left corner.
    pub min: Vec2,
    /// Upper-right corner.
    pub max: Vec2,
}

impl Aabb2 {
    /// A box from its corners (no ordering check: see [`crate::WorldConfig`] validation).
    pub fn new(min: Vec2, max: Vec2) -> Self {
        Self { min, max }
    }

    /// Width and height.
    pub fn extents(&self) -> Vec2 {
        self.max - self.min
    }

    /// Closed containment test.
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }

    /// Distance from an inside point to the nearest side (negative outside).
    pub fn inner_distance(&self, p: Vec2) -> f64 {
        (p.x - self.min.x).min(self.max.x - p.x).min(p.y - self.min.y).min(self.max.y - p.y)
    }

    /// The box grown by `margin` on every side.
    pub fn loosened(&self, margin: f64) -> Self {
        let m = Vec2::new(margin, margin);
        Self { min: self.min - m, max: self.max + m }
    }

    /// True when the two boxes overlap (closed).
    pub fn intersects(&self, other: &Aabb2) -> bool {
        self.min.x <= other.max.x && other.min.x <= self.max.x && self.min.y <= other.max.y && other.min.y <= self.max.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_square_is_ccw_convex_with_area_one() {
        let sq = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
        assert_eq!(signed_area(&sq), 1.0);
        assert!(is_strictly_convex_ccw(&sq));
        let mut cw = sq;
        cw.reverse();
        assert!(!is_strictly_convex_ccw(&cw));
        let dart = [Vec2::new(0.0, 0.0), Vec2::new(2.0, 0.0), Vec2::new(0.5, 0.5), Vec2::new(0.0, 2.0)];
        assert!(signed_area(&dart) > 0.0);
        assert!(!is_strictly_convex_ccw(&dart));
    }

    #[test]
    fn right_normal_is_clockwise_quarter_turn() {
        assert_eq!(right_normal(Vec2::new(1.0, 0.0)), Vec2::new(0.0, -1.0));
    }

    #[test]
    fn aabb_queries() {
        let b = Aabb2::new(Vec2::new(-1.0, -2.0), Vec2::new(3.0, 2.0));
        assert!(b.contains(Vec2::new(0.0, 0.0)));
        assert_eq!(b.inner_distance(Vec2::new(0.0, 0.0)), 1.0);
        assert!(b.inner_distance(Vec2::new(-2.0, 0.0)) < 0.0);
        assert!(b.intersects(&Aabb2::new(Vec2::new(2.5, 1.5), Vec2::new(4.0, 4.0))));
    }
}
