//! Helpers shared by the unit tests of this crate.

use crate::geom::Vec2;

/// `Vec2::new(x, y)`.
pub(crate) fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}
