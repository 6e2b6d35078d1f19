//! Helpers shared by the unit tests of this crate.

use crate::geom::{Vec2, cross};

/// `Vec2::new(x, y)`.
pub(crate) fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

/// The winding number of the closed polygon `p` about `q` (0 outside a simple polygon).
pub(crate) fn winding_number(p: &[Vec2], q: Vec2) -> i32 {
    let mut w = 0;
    for k in 0..p.len() {
        let (a, b) = (p[k], p[(k + 1) % p.len()]);
        if a.y <= q.y {
            if b.y > q.y && cross(b - a, q - a) > 0.0 {
                w += 1;
            }
        } else if b.y <= q.y && cross(b - a, q - a) < 0.0 {
            w -= 1;
        }
    }
    w
}
