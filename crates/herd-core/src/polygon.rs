//! Simple polygons that need not be convex: the simplicity check that names crossing edges,
//! and the split into convex pieces (ear clipping, then Hertel–Mehlhorn merging) that the
//! distance queries and the safety filters run on (MATH.md §10.8).
//!
//! The pieces tile the polygon exactly: their union is the polygon and they meet only along
//! diagonals between its vertices, so the distance to the polygon from outside is the least
//! distance to a piece, and a point is inside the polygon exactly when it is inside a piece.

use crate::geom::{Vec2, cross, signed_area};

/// The most vertices a non-convex polygon may have (the split costs O(n²)).
pub const MAX_POLYGON_POINTS: usize = 4096;

/// Why a polygon is not simple.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum NotSimple {
    /// Two consecutive points coincide: `index` and the one after it.
    RepeatedPoint { index: usize },
    /// Edges `a` (points a → a+1) and `b` (points b → b+1) cross or touch at `at`.
    Crossing { a: usize, b: usize, at: Vec2 },
}

/// Checks that the closed polygon `points` (either orientation, as given) is simple: no two
/// consecutive points equal, no two non-adjacent edges that meet, and adjacent edges that
/// meet only at their shared point. O(n²); edge indices are those of the input.
pub(crate) fn check_simple(points: &[Vec2]) -> Result<(), NotSimple> {
    let n = points.len();
    for i in 0..n {
        if points[i] == points[(i + 1) % n] {
            return Err(NotSimple::RepeatedPoint { index: i });
        }
    }
    for a in 0..n {
        let (p, q) = (points[a], points[(a + 1) % n]);
        for b in a + 1..n {
            let (r, s) = (points[b], points[(b + 1) % n]);
            let adjacent_after = b == a + 1;
            let adjacent_before = a == 0 && b == n - 1;
            if adjacent_after || adjacent_before {
                // They share one point; they may not fold back over each other.
                let (shared, u, w) = if adjacent_after { (q, p, s) } else { (p, q, r) };
                if cross(u - shared, w - shared) == 0.0 && (u - shared).dot(&(w - shared)) > 0.0 {
                    return Err(NotSimple::Crossing { a, b, at: shared });
                }
                continue;
            }
            if let Some(at) = segments_meet(p, q, r, s) {
                return Err(NotSimple::Crossing { a, b, at });
            }
        }
    }
    Ok(())
}

/// A point where the closed segments [p, q] and [r, s] meet, if they do.
fn segments_meet(p: Vec2, q: Vec2, r: Vec2, s: Vec2) -> Option<Vec2> {
    let d1 = cross(q - p, r - p);
    let d2 = cross(q - p, s - p);
    let d3 = cross(s - r, p - r);
    let d4 = cross(s - r, q - r);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        let t = d3 / (d3 - d4);
        return Some(p + (q - p) * t);
    }
    let on = |a: Vec2, b: Vec2, c: Vec2, d: f64| {
        d == 0.0 && c.x >= a.x.min(b.x) && c.x <= a.x.max(b.x) && c.y >= a.y.min(b.y) && c.y <= a.y.max(b.y)
    };
    if on(p, q, r, d1) {
        Some(r)
    } else if on(p, q, s, d2) {
        Some(s)
    } else if on(r, s, p, d3) {
        Some(p)
    } else if on(r, s, q, d4) {
        Some(q)
    } else {
        None
    }
}

/// Splits the simple counter-clockwise polygon `points` into strictly convex
/// counter-clockwise pieces. Vertices where the boundary goes straight on (turn below
/// `1e-12` of the polygon's squared size) are dropped first; they change nothing of the
/// region. Deterministic: the same points give the same pieces.
pub(crate) fn convex_pieces(points: &[Vec2]) -> Vec<Vec<Vec2>> {
    debug_assert!(signed_area(points) > 0.0);
    let scale = bounding_scale(points);
    let ring = drop_straight(points, scale);
    let triangles = ear_clip(&ring, scale);
    merge(&ring, triangles, scale)
}

fn bounding_scale(points: &[Vec2]) -> f64 {
    let (mut lo, mut hi) = (points[0], points[0]);
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (hi - lo).norm_squared().max(f64::MIN_POSITIVE)
}

fn drop_straight(points: &[Vec2], scale: f64) -> Vec<Vec2> {
    let mut ring: Vec<Vec2> = points.to_vec();
    loop {
        let n = ring.len();
        let straight = (0..n).find(|&i| {
            let (a, b, c) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
            cross(b - a, c - b).abs() <= 1e-12 * scale && (b - a).dot(&(c - b)) > 0.0
        });
        match straight {
            Some(i) if n > 3 => {
                ring.remove(i);
            }
            _ => return ring,
        }
    }
}

/// Ear clipping of a simple CCW ring: triangles as index triples into `ring`, CCW.
fn ear_clip(ring: &[Vec2], scale: f64) -> Vec<[usize; 3]> {
    let mut live: Vec<usize> = (0..ring.len()).collect();
    let mut triangles = Vec::with_capacity(ring.len().saturating_sub(2));
    let mut i = 0;
    let mut misses = 0;
    while live.len() > 3 {
        let n = live.len();
        let (ia, ib, ic) = (live[(i + n - 1) % n], live[i % n], live[(i + 1) % n]);
        if is_ear(ring, &live, ia, ib, ic, scale) {
            triangles.push([ia, ib, ic]);
            live.remove(i % n);
            misses = 0;
            // Stay at the same place: the neighbours may have become ears.
            i = (i + n - 2) % (n - 1);
        } else {
            i = (i + 1) % n;
            misses += 1;
            if misses > n {
                // Only rounding can get here (a simple polygon always has two ears): clip the
                // flattest convex corner so the split still ends.
                let k = (0..n)
                    .max_by(|&x, &y| {
                        let turn = |j: usize| {
                            let (a, b, c) = (ring[live[(j + n - 1) % n]], ring[live[j]], ring[live[(j + 1) % n]]);
                            cross(b - a, c - b)
                        };
                        turn(x).total_cmp(&turn(y))
                    })
                    .unwrap_or(0);
                triangles.push([live[(k + n - 1) % n], live[k], live[(k + 1) % n]]);
                live.remove(k);
                misses = 0;
                i = 0;
            }
        }
    }
    triangles.push([live[0], live[1], live[2]]);
    triangles
}

fn is_ear(ring: &[Vec2], live: &[usize], ia: usize, ib: usize, ic: usize, scale: f64) -> bool {
    let (a, b, c) = (ring[ia], ring[ib], ring[ic]);
    if cross(b - a, c - b) <= 1e-12 * scale {
        return false;
    }
    // No other remaining vertex inside or on the triangle (a vertex equal to a corner is
    // another visit of the same point only in non-simple polygons, rejected before).
    live.iter().all(|&j| {
        if j == ia || j == ib || j == ic {
            return true;
        }
        let p = ring[j];
        !(cross(b - a, p - a) >= 0.0 && cross(c - b, p - b) >= 0.0 && cross(a - c, p - c) >= 0.0)
    })
}

/// Hertel–Mehlhorn: removes diagonals while both pieces they join stay strictly convex. The
/// result has at most four times the fewest convex pieces possible.
fn merge(ring: &[Vec2], triangles: Vec<[usize; 3]>, scale: f64) -> Vec<Vec<Vec2>> {
    let mut pieces: Vec<Vec<usize>> = triangles.into_iter().map(|t| t.to_vec()).collect();
    let mut merged_any = true;
    while merged_any {
        merged_any = false;
        'outer: for i in 0..pieces.len() {
            for j in i + 1..pieces.len() {
                if let Some(m) = try_merge(ring, &pieces[i], &pieces[j], scale) {
                    pieces[i] = m;
                    pieces.swap_remove(j);
                    merged_any = true;
                    break 'outer;
                }
            }
        }
    }
    pieces.into_iter().map(|p| p.into_iter().map(|k| ring[k]).collect()).collect()
}

/// The union of pieces `a` and `b` if they share an edge and the union is strictly convex.
fn try_merge(ring: &[Vec2], a: &[usize], b: &[usize], scale: f64) -> Option<Vec<usize>> {
    let (na, nb) = (a.len(), b.len());
    for s in 0..na {
        let (u, v) = (a[s], a[(s + 1) % na]);
        // In b the shared edge runs v → u.
        let Some(t) = (0..nb).find(|&t| b[t] == v && b[(t + 1) % nb] == u) else { continue };
        // a from v around to u, then b from u (exclusive) around to v (exclusive).
        let mut out: Vec<usize> = (0..na).map(|k| a[(s + 1 + k) % na]).collect();
        out.extend((1..nb - 1).map(|k| b[(t + 1 + k) % nb]));
        let m = out.len();
        let convex = (0..m).all(|k| {
            let (p, q, r) = (ring[out[(k + m - 1) % m]], ring[out[k]], ring[out[(k + 1) % m]]);
            cross(q - p, r - q) > 1e-12 * scale
        });
        return convex.then_some(out);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::v;
    use proptest::prelude::*;

    fn area(pieces: &[Vec<Vec2>]) -> f64 {
        pieces.iter().map(|p| signed_area(p)).sum()
    }

    #[test]
    fn an_l_splits_into_two_convex_pieces_of_the_same_area() {
        let l = [v(0.0, 0.0), v(4.0, 0.0), v(4.0, 1.0), v(1.0, 1.0), v(1.0, 3.0), v(0.0, 3.0)];
        let pieces = convex_pieces(&l);
        assert_eq!(pieces.len(), 2);
        assert!((area(&pieces) - signed_area(&l)).abs() < 1e-12);
        assert!(pieces.iter().all(|p| crate::geom::is_strictly_convex_ccw(p)));
    }

    #[test]
    fn straight_vertices_are_dropped_and_a_convex_polygon_stays_whole() {
        let square = [v(0.0, 0.0), v(1.0, 0.0), v(2.0, 0.0), v(2.0, 2.0), v(0.0, 2.0)];
        let pieces = convex_pieces(&square);
        assert_eq!(pieces.len(), 1);
        assert_eq!(pieces[0].len(), 4);
    }

    #[test]
    fn crossing_edges_are_named() {
        let bow = [v(0.0, 0.0), v(2.0, 2.0), v(2.0, 0.0), v(0.0, 2.0)];
        match check_simple(&bow) {
            Err(NotSimple::Crossing { a: 0, b: 2, at }) => assert!((at - v(1.0, 1.0)).norm() < 1e-12),
            other => panic!("{other:?}"),
        }
        let spike = [v(0.0, 0.0), v(2.0, 0.0), v(1.0, 0.0), v(1.0, 1.0)];
        assert!(matches!(check_simple(&spike), Err(NotSimple::Crossing { .. })), "{:?}", check_simple(&spike));
        let repeated = [v(0.0, 0.0), v(1.0, 0.0), v(1.0, 0.0), v(0.0, 1.0)];
        assert_eq!(check_simple(&repeated), Err(NotSimple::RepeatedPoint { index: 1 }));
        let touching = [v(0.0, 0.0), v(4.0, 0.0), v(4.0, 2.0), v(2.0, 0.0), v(0.0, 2.0)];
        assert!(matches!(check_simple(&touching), Err(NotSimple::Crossing { .. })));
    }

    /// A random simple polygon: a star-shaped one (radius varying with angle about a centre).
    fn star() -> impl Strategy<Value = Vec<Vec2>> {
        prop::collection::vec(0.3f64..3.0, 3..40).prop_map(|radii| {
            let n = radii.len();
            radii
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let a = std::f64::consts::TAU * i as f64 / n as f64;
                    v(r * a.cos(), r * a.sin())
                })
                .collect()
        })
    }

    proptest! {
        #[test]
        fn pieces_are_strictly_convex_and_tile_the_polygon(poly in star(), probes in prop::collection::vec((-3.5f64..3.5, -3.5f64..3.5), 50)) {
            prop_assume!(check_simple(&poly).is_ok());
            let pieces = convex_pieces(&poly);
            prop_assert!(pieces.len() <= poly.len() - 2);
            for p in &pieces {
                prop_assert!(crate::geom::is_strictly_convex_ccw(p), "{p:?}");
            }
            prop_assert!((area(&pieces) - signed_area(&poly)).abs() < 1e-9 * signed_area(&poly));
            // Same inside test as the polygon's winding number.
            for (x, y) in probes {
                let q = v(x, y);
                let in_piece = pieces.iter().any(|p| inside_convex(p, q));
                prop_assert_eq!(in_piece, winding(&poly, q) != 0, "{:?}", q);
            }
        }
    }

    fn inside_convex(p: &[Vec2], q: Vec2) -> bool {
        (0..p.len()).all(|k| cross(p[(k + 1) % p.len()] - p[k], q - p[k]) > 0.0)
    }

    use crate::test_util::winding_number as winding;
}
