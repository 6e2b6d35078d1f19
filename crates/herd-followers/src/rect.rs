//! The virtual rectangle Q̃ = [0, width] × [0, height] and pulling points into it.

use herd_core::Vec2;

/// The axis-aligned rectangle `[0, width] × [0, height]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Side along u, metres.
    pub width: f64,
    /// Side along v, metres.
    pub height: f64,
}

impl Rect {
    /// A rectangle; sides are checked by [`crate::VoronoiCells::compute`].
    pub fn new(width: f64, height: f64) -> Self {
        Self { width, height }
    }

    /// Width × height.
    pub fn area(&self) -> f64 {
        self.width * self.height
    }

    /// Length of the diagonal.
    pub fn diagonal(&self) -> f64 {
        self.width.hypot(self.height)
    }

    /// True when `p` lies in the closed rectangle.
    #[inline]
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= 0.0 && p.x <= self.width && p.y >= 0.0 && p.y <= self.height
    }

    /// `p` pulled into the rectangle: unchanged at least `margin` (capped at a quarter of each
    /// side) from the sides; closer or beyond, each coordinate is compressed into `(0, margin]`
    /// from its side, continuously and monotonically (a point `d` beyond a side lands at
    /// `m² / (2m + d)`). Unlike a plain clamp, this keeps distinct points distinct (up to
    /// rounding, for points absurdly far out), so followers outside the domain do not become
    /// exactly collinear generators (which would force a rebuild of the triangulation).
    #[inline]
    pub fn clip_open(&self, p: Vec2, margin: f64) -> Vec2 {
        let mx = margin.min(0.25 * self.width);
        let my = margin.min(0.25 * self.height);
        Vec2::new(pull_inside(p.x, self.width, mx), pull_inside(p.y, self.height, my))
    }
}

/// `x` compressed into `(0, side)` within `m` of each end: identity on `[m, side − m]`,
/// `m² / (2m − x)` below `m`, and the mirror image above `side − m`.
#[inline]
fn pull_inside(x: f64, side: f64, m: f64) -> f64 {
    if x < m {
        m * m / (2.0 * m - x)
    } else if x > side - m {
        side - m * m / (2.0 * m - (side - x))
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pulling_inside_is_continuous_monotone_and_strictly_inside() {
        let r = Rect::new(2.0, 1.0);
        let m = 1e-3;
        let xs = [-1e9, -5.0, -1e-3, 0.0, 5e-4, 1e-3, 0.5, 2.0 - 1e-3, 2.0 - 5e-4, 2.0, 2.0 + 1e-3, 7.0, 1e9];
        let us: Vec<f64> = xs.iter().map(|&x| r.clip_open(Vec2::new(x, 0.5), m).x).collect();
        assert!(us.windows(2).all(|w| w[0] < w[1]), "strictly increasing: {us:?}");
        assert!(us.iter().all(|&u| u > 0.0 && u < 2.0));
        assert_eq!(r.clip_open(Vec2::new(0.5, 0.25), m), Vec2::new(0.5, 0.25));
        for x in [m, 2.0 - m] {
            let (a, b) = (r.clip_open(Vec2::new(x - 1e-12, 0.5), m).x, r.clip_open(Vec2::new(x + 1e-12, 0.5), m).x);
            assert!((a - b).abs() < 1e-11, "continuous at {x}");
        }
    }
}
