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
}
