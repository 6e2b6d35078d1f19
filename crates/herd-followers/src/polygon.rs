//! Plane geometry of the cell pass: circumcentres (the Voronoi vertices), Sutherland–Hodgman
//! clipping of a cell to the rectangle and Liang–Barsky clipping of a ridge.

use crate::rect::Rect;
use herd_core::Vec2;

/// The z component of the cross product.
#[inline]
pub(crate) fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Circumcentre of a triangle, in coordinates relative to the corner between its two shorter
/// sides (the most accurate choice). The corner is picked from the side lengths alone, so the
/// result is bit for bit the same in whichever rotation the corners are given: a repaired
/// triangulation, which may hold a triangle in another rotation than a fresh one, gives the
/// same Voronoi vertices. That matters for thin triangles, such as a far ghost and two
/// generators close together on a side of the rectangle: relative to the ghost, the same
/// circumcentre would be off by a millionth of the ghost's distance.
#[inline]
pub(crate) fn circumcenter(a: Vec2, b: Vec2, c: Vec2) -> Vec2 {
    // Squared lengths of the sides opposite a, b and c (the same whatever the rotation).
    let (la, lb, lc) = ((c - b).norm_squared(), (a - c).norm_squared(), (b - a).norm_squared());
    // The corner opposite the longest side; a tie goes to the corner first in (x, y) order.
    let first = |p: Vec2, q: Vec2| (p.x, p.y) < (q.x, q.y);
    let beats = |l: f64, p: Vec2, m: f64, q: Vec2| l > m || (l == m && first(p, q));
    let (a, b, c) = if beats(la, a, lb, b) && beats(la, a, lc, c) {
        (a, b, c)
    } else if beats(lb, b, lc, c) {
        (b, c, a)
    } else {
        (c, a, b)
    };
    circumcenter_from(a, b, c)
}

/// Circumcentre of a triangle, in coordinates relative to `a`.
#[inline]
fn circumcenter_from(a: Vec2, b: Vec2, c: Vec2) -> Vec2 {
    let (b, c) = (b - a, c - a);
    let d = 2.0 * cross(b, c);
    if d == 0.0 {
        return a + (b + c) / 3.0;
    }
    let (b2, c2) = (b.norm_squared(), c.norm_squared());
    a + Vec2::new(c.y * b2 - b.y * c2, b.x * c2 - c.x * b2) / d
}

/// Sutherland–Hodgman clip of a convex CCW polygon to the rectangle, in place.
#[inline]
pub(crate) fn clip_to_rect(poly: &mut Vec<Vec2>, tmp: &mut Vec<Vec2>, rect: Rect) {
    if poly.iter().all(|p| rect.contains(*p)) {
        return;
    }
    let planes: [(Vec2, f64); 4] = [
        (Vec2::new(1.0, 0.0), 0.0),
        (Vec2::new(-1.0, 0.0), rect.width),
        (Vec2::new(0.0, 1.0), 0.0),
        (Vec2::new(0.0, -1.0), rect.height),
    ];
    for (nrm, off) in planes {
        // inside: nrm · p + off >= 0
        tmp.clear();
        let m = poly.len();
        if m == 0 {
            return;
        }
        for k in 0..m {
            let cur = poly[k];
            let prev = poly[if k == 0 { m - 1 } else { k - 1 }];
            let dc = nrm.dot(&cur) + off;
            let dp = nrm.dot(&prev) + off;
            if dc >= 0.0 {
                if dp < 0.0 {
                    tmp.push(intersect(prev, cur, dp, dc, nrm, off));
                }
                tmp.push(cur);
            } else if dp >= 0.0 {
                tmp.push(intersect(prev, cur, dp, dc, nrm, off));
            }
        }
        std::mem::swap(poly, tmp);
    }
}

#[inline]
fn intersect(prev: Vec2, cur: Vec2, dp: f64, dc: f64, nrm: Vec2, off: f64) -> Vec2 {
    let mut q = prev + (cur - prev) * (dp / (dp - dc));
    // Snap exactly onto the clipping line.
    if nrm.x != 0.0 {
        q.x = off.abs() * (if nrm.x < 0.0 { 1.0 } else { 0.0 });
    } else {
        q.y = off.abs() * (if nrm.y < 0.0 { 1.0 } else { 0.0 });
    }
    q
}

/// Liang–Barsky clip of the segment `[p, q]` to the rectangle.
#[inline]
pub(crate) fn clip_segment(p: Vec2, q: Vec2, rect: Rect) -> Option<(Vec2, Vec2)> {
    if rect.contains(p) && rect.contains(q) {
        return Some((p, q));
    }
    let d = q - p;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (den, num) in [(-d.x, p.x), (d.x, rect.width - p.x), (-d.y, p.y), (d.y, rect.height - p.y)] {
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let a = p + d * t0;
    let b = p + d * t1;
    let clamp = |v: Vec2| Vec2::new(v.x.clamp(0.0, rect.width), v.y.clamp(0.0, rect.height));
    Some((clamp(a), clamp(b)))
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::integrals::shoelace;

    #[test]
    fn a_circumcentre_does_not_depend_on_the_rotation_of_the_corners() {
        // A far ghost and two generators 6e-8 apart on the side x = 0: the centre lies on
        // their bisector y = 3e-8 (to rounding), from any corner first.
        let (g, p, q) = (Vec2::new(-38.5, 0.5), Vec2::new(0.0, 0.0), Vec2::new(0.0, 6e-8));
        let c = circumcenter(g, p, q);
        assert_eq!(c, circumcenter(p, q, g));
        assert_eq!(c, circumcenter(q, g, p));
        assert!((c.y - 3e-8).abs() < 1e-20, "{c:?}");
        // Ties of side lengths too (an equilateral and a right isosceles triangle).
        let [a, b, c] = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(0.5, 0.75f64.sqrt())];
        assert_eq!(circumcenter(a, b, c), circumcenter(b, c, a));
        assert_eq!(circumcenter(a, b, c), circumcenter(c, a, b));
        let [a, b, c] = [Vec2::new(0.1, 0.3), Vec2::new(0.4, 0.3), Vec2::new(0.1, 0.6)];
        assert_eq!(circumcenter(a, b, c), circumcenter(b, c, a));
        assert_eq!(circumcenter(a, b, c), circumcenter(c, a, b));
    }

    #[test]
    fn segment_clip_and_polygon_clip_agree_on_a_simple_case() {
        let r = Rect::new(2.0, 1.0);
        let (a, b) = clip_segment(Vec2::new(-1.0, 0.5), Vec2::new(3.0, 0.5), r).unwrap();
        assert_eq!((a, b), (Vec2::new(0.0, 0.5), Vec2::new(2.0, 0.5)));
        assert!(clip_segment(Vec2::new(-1.0, 2.0), Vec2::new(3.0, 2.0), r).is_none());
        let mut poly = vec![Vec2::new(-1.0, -1.0), Vec2::new(3.0, -1.0), Vec2::new(3.0, 2.0), Vec2::new(-1.0, 2.0)];
        clip_to_rect(&mut poly, &mut Vec::new(), r);
        let (area, c) = shoelace(&poly, Vec2::new(0.3, 0.3));
        assert!((area - 2.0).abs() < 1e-15);
        assert!((c - Vec2::new(1.0, 0.5)).norm() < 1e-15);
    }

    #[test]
    fn circumcenter_is_equidistant() {
        let (a, b, c) = (Vec2::new(0.1, 0.2), Vec2::new(1.3, 0.1), Vec2::new(0.4, 0.9));
        let o = circumcenter(a, b, c);
        let (ra, rb, rc) = ((o - a).norm(), (o - b).norm(), (o - c).norm());
        assert!((ra - rb).abs() < 1e-14 && (ra - rc).abs() < 1e-14);
    }
}
