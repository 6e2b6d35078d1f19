//! Property tests of the geometric invariants.
use herd_core::Vec2;
use herd_core::geom::is_strictly_convex_ccw;
use herd_followers::density::Density;
use herd_followers::{Homography, Rect, VoronoiCells};
use proptest::prelude::*;

fn quad() -> impl Strategy<Value = [Vec2; 4]> {
    // A perturbed square with random scale, rotation and offset; filtered to strictly convex.
    (prop::array::uniform8(-0.3f64..0.3), 0.2f64..5.0, -3.2f64..3.2, -100.0f64..100.0, -100.0f64..100.0)
        .prop_map(|(d, s, th, ox, oy)| {
            let base = [(1.0, 1.0), (1.0, 0.0), (0.0, 0.0), (0.0, 1.0)];
            let (sn, cs) = th.sin_cos();
            std::array::from_fn(|k| {
                let (x, y) = (base[k].0 + d[2 * k], base[k].1 + d[2 * k + 1]);
                Vec2::new(ox + s * (cs * x - sn * y), oy + s * (sn * x + cs * y))
            })
        })
        .prop_filter("strictly convex", |q| {
            // the corner order (x_{2h−1}, x_{2h}, x_{2h+2}, x_{2h+1}) is clockwise in this base; use reversed check
            let mut r = *q;
            r.reverse();
            is_strictly_convex_ccw(q) || is_strictly_convex_ccw(&r)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn inverse_after_forward_is_identity_on_random_convex_quads(q in quad(), a in 0.05f64..0.95, b in 0.05f64..0.95) {
        let virt = [Vec2::new(0.0, 1.0), Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0)];
        let h = Homography::from_corners(&q, &[Vec2::zeros(); 4], &virt, 1).unwrap();
        // a point inside: bilinear blend of the corners
        let p = q[0] * ((1.0 - a) * b) + q[1] * ((1.0 - a) * (1.0 - b)) + q[2] * (a * (1.0 - b)) + q[3] * (a * b);
        let scale = (q[2] - q[0]).norm();
        // tolerance: 1e-11 of the quad size (coordinates up to 100 m)
        prop_assert!((h.to_world(h.to_virtual(p)) - p).norm() < 1e-11 * scale.max(1.0) * 100.0);
        for k in 0..4 {
            prop_assert!((h.to_virtual(q[k]) - virt[k]).norm() < 1e-9);
        }
    }

    #[test]
    fn cells_partition_any_point_set(
        pts in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0), 1..60),
        w in 0.5f64..20.0,
        hgt in 0.5f64..5.0,
        dup in 0usize..4,
    ) {
        let rect = Rect::new(w, hgt);
        let mut p: Vec<Vec2> = pts.iter().map(|&(x, y)| Vec2::new(x * w, y * hgt)).collect();
        for k in 0..dup.min(p.len()) {
            let q = p[k];
            p.push(q); // exact duplicates
        }
        let mut vc = VoronoiCells::new();
        vc.compute(&p, rect, &Density::Uniform, true).unwrap();
        let total: f64 = vc.areas().iter().sum();
        // tolerance: 1e-12 relative
        prop_assert!((total - rect.area()).abs() <= 1e-12 * rect.area());
        for i in 0..p.len() {
            prop_assert!(vc.areas()[i] > 0.0);
            let c = vc.centroids()[i];
            prop_assert!(rect.contains(c));
            // neighbour relation is symmetric
            for (j, _) in vc.neighbours(i) {
                prop_assert!(vc.neighbours(j).any(|(k, _)| k == i));
            }
        }
    }

    #[test]
    fn a_repaired_triangulation_gives_the_cells_of_a_fresh_one(
        pts in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0), 3..80),
        moves in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, 0.0f64..1.0), 80),
        size in prop::sample::select(vec![1e-4, 1e-2, 0.3]),
    ) {
        // One value computes the first point set, then the moved one (repairing its kept
        // triangulation); a fresh value computes the moved set from scratch.
        let rect = Rect::new(3.0, 1.0);
        let p0: Vec<Vec2> = pts.iter().map(|&(x, y)| Vec2::new(3.0 * x, y)).collect();
        let p1: Vec<Vec2> = p0
            .iter()
            .zip(&moves)
            .map(|(p, &(dx, dy, which))| {
                // about a third of the points move; the rest stay put
                let d = if which < 0.35 { Vec2::new(dx, dy) * size } else { Vec2::zeros() };
                Vec2::new((p.x + d.x).clamp(0.0, 3.0), (p.y + d.y).clamp(0.0, 1.0))
            })
            .collect();
        let mut kept = VoronoiCells::new();
        kept.compute(&p0, rect, &Density::Uniform, true).unwrap();
        kept.compute(&p1, rect, &Density::Uniform, true).unwrap();
        let mut sorted: Vec<(u64, u64)> = p1.iter().map(|p| (p.x.to_bits(), p.y.to_bits())).collect();
        sorted.sort_unstable();
        sorted.dedup();
        if sorted.len() == p1.len() {
            // Only coincident generators (a clamp into a corner) need a rebuild.
            prop_assert!(!kept.triangulation_stats().rebuilt, "{:?}", kept.triangulation_stats());
        }
        let mut fresh = VoronoiCells::new();
        fresh.compute(&p1, rect, &Density::Uniform, true).unwrap();
        prop_assert_eq!(kept.generators(), fresh.generators());
        for i in 0..p1.len() {
            // tolerance: 1e-12 of the rectangle (the same cell, vertices in another order)
            prop_assert!((kept.areas()[i] - fresh.areas()[i]).abs() <= 1e-12 * rect.area());
            prop_assert!((kept.centroids()[i] - fresh.centroids()[i]).norm() <= 1e-12 * rect.diagonal());
            let mut a: Vec<usize> = kept.neighbours(i).map(|(j, _)| j).collect();
            let mut b: Vec<usize> = fresh.neighbours(i).map(|(j, _)| j).collect();
            a.sort_unstable();
            b.sort_unstable();
            prop_assert_eq!(a, b);
        }
    }
}
