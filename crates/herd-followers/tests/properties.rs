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
        repaired_cells_equal_fresh_ones(&p0, &p1)?;
    }

    #[test]
    fn a_repaired_triangulation_of_followers_on_the_sides_gives_the_cells_of_a_fresh_one(
        pts in prop::collection::vec((0usize..5, 0.0f64..1.0, 0.0f64..1.0), 3..80),
        moves in prop::collection::vec((0usize..4, -1.0f64..1.0, -1.0f64..1.0), 80),
        size in prop::sample::select(vec![1e-6, 1e-4, 1e-2, 0.3]),
    ) {
        // As above, with most followers on the side x = 0 (many on the corner (0, 0), many
        // coincident) or the bottom y = 0, as followers pushed out of the domain are; they
        // slide along their side, jump off it, or stay.
        let p0: Vec<Vec2> = pts
            .iter()
            .map(|&(kind, x, y)| match kind {
                0 | 1 => Vec2::new(0.0, y),
                2 => Vec2::zeros(),
                3 => Vec2::new(3.0 * x, 0.0),
                _ => Vec2::new(3.0 * x, y),
            })
            .collect();
        let p1: Vec<Vec2> = p0
            .iter()
            .zip(&moves)
            .map(|(p, &(how, dx, dy))| {
                let d = match how {
                    0 => Vec2::new(0.0, dy),
                    1 => Vec2::new(dx, 0.0),
                    2 => Vec2::new(dx, dy),
                    _ => Vec2::zeros(),
                } * size;
                Vec2::new((p.x + d.x).clamp(0.0, 3.0), (p.y + d.y).clamp(0.0, 1.0))
            })
            .collect();
        repaired_cells_equal_fresh_ones(&p0, &p1)?;
    }
}

/// The rectangle of the repair tests.
const REPAIR_RECT: Rect = Rect { width: 3.0, height: 1.0 };

/// Computes `p0` then `p1` with one value (repairing its kept triangulation) and `p1` with a
/// fresh one, and checks that both give the same generators, cells and neighbours, and that
/// the kept value repaired rather than rebuilt when `p1` has no coincident points.
fn repaired_cells_equal_fresh_ones(p0: &[Vec2], p1: &[Vec2]) -> Result<(), TestCaseError> {
    let rect = REPAIR_RECT;
    let mut kept = VoronoiCells::new();
    kept.compute(p0, rect, &Density::Uniform, true).unwrap();
    kept.compute(p1, rect, &Density::Uniform, true).unwrap();
    let mut fresh = VoronoiCells::new();
    fresh.compute(p1, rect, &Density::Uniform, true).unwrap();
    prop_assert_eq!(kept.generators(), fresh.generators());
    for i in 0..p1.len() {
        // tolerance: 1e-12 of the rectangle (the same cell, vertices in another order)
        prop_assert!((kept.areas()[i] - fresh.areas()[i]).abs() <= 1e-12 * rect.area(), "area of {}", i);
        prop_assert!(
            (kept.centroids()[i] - fresh.centroids()[i]).norm() <= 1e-12 * rect.diagonal(),
            "centroid of {}",
            i
        );
        let mut a: Vec<usize> = kept.neighbours(i).map(|(j, _)| j).collect();
        let mut b: Vec<usize> = fresh.neighbours(i).map(|(j, _)| j).collect();
        a.sort_unstable();
        b.sort_unstable();
        prop_assert_eq!(a, b, "neighbours of {}", i);
    }
    let mut sorted: Vec<(u64, u64)> = p1.iter().map(|p| (p.x.to_bits(), p.y.to_bits())).collect();
    sorted.sort_unstable();
    sorted.dedup();
    if sorted.len() == p1.len() {
        // Only coincident generators (a clamp into a corner) need a rebuild.
        prop_assert!(!kept.triangulation_stats().rebuilt, "{:?}", kept.triangulation_stats());
    }
    Ok(())
}

/// The case proptest shrank to: 37 followers on the side x = 0 (13 of them on the corner
/// (0, 0)) and one on the bottom side; eleven of the corner ones then slide up the side by
/// less than 1e-4 and one along the bottom, so the moved set has no coincident points.
#[test]
fn a_repair_of_many_followers_on_one_side_and_in_its_corner_gives_fresh_cells() {
    let ys = [
        0.0,
        0.4845140200102037,
        0.0,
        0.0,
        0.4206686020177194,
        0.2623451403354881,
        0.0,
        0.5684538337018623,
        0.5143442104789611,
        0.6375013043910569,
        0.5718768799856833,
        0.534228513013261,
        0.023028573981416983,
        0.12102542883954324,
        0.0,
        0.4386122086607588,
        0.6292376239700949,
        0.2918321374078519,
        0.0,
        0.0,
        0.6406580012531072,
        0.7642185664093605,
        0.0,
        0.12876004289318055,
        0.35837772226985287,
        0.7152877088524587,
        0.5264470563278999,
        0.0,
        0.0,
        0.0,
        0.7789702670711814,
        0.12087988233719128,
        0.34160127707672755,
        0.0,
        0.0,
        0.40027339931451367,
        0.0,
        0.9105773244364275,
    ];
    let mut p0: Vec<Vec2> = ys.iter().map(|&y| Vec2::new(0.0, y)).collect();
    p0[22] = Vec2::new(3.0 * 0.9553628359841932, 0.0);
    // (follower, move) for the followers that move, in units of 1e-4.
    let moves = [
        (2, (0.0, 0.46804681975475165)),
        (3, (0.0, 0.05881180012409735)),
        (6, (0.0, 0.009024520249267037)),
        (14, (0.0, 0.9627950402191602)),
        (18, (0.0, 0.43337599643609687)),
        (19, (0.0, 0.03193316180122707)),
        (27, (0.0, 0.15372097910711305)),
        (28, (0.0, 0.3389661234708072)),
        (29, (0.0, 0.5182278731275815)),
        (33, (0.6582189647006138, 0.0)),
        (34, (0.0, 0.38220746127030436)),
        (36, (0.0, 0.8808147092725075)),
    ];
    let mut p1 = p0.clone();
    for (i, (dx, dy)) in moves {
        p1[i] = p0[i] + Vec2::new(dx, dy) * 1e-4;
    }
    repaired_cells_equal_fresh_ones(&p0, &p1).unwrap();
}

/// The case proptest shrank to with followers on the sides: three on the corner (0, 0), two
/// of which then slide up the side x = 0 by less than 5e-7. The triangle of the left ghost
/// and two of them is very thin, and its circumcentre computed from the ghost's corner was
/// off by 4e-7: the cells depended on the rotation in which a triangulation stored it.
#[test]
fn a_repair_of_followers_close_together_on_a_side_gives_fresh_cells() {
    let ys = [
        0.13124446478907942,
        0.9200566963550706,
        0.0,
        0.5166157062778209,
        0.0,
        0.6531304053869809,
        0.0,
        0.4335085239574459,
        0.0,
        0.8628088126955658,
        0.44671254954981826,
        0.0,
        0.5946152614054627,
        0.18029953898426448,
        0.7204328563956645,
        0.0,
        0.0,
    ];
    let mut p0: Vec<Vec2> = ys.iter().map(|&y| Vec2::new(0.0, y)).collect();
    // Four on the bottom side.
    for (i, x) in
        [(4, 0.8268523866411747), (6, 0.3219175304747066), (11, 0.7287539965671799), (15, 0.40392591083969287)]
    {
        p0[i] = Vec2::new(3.0 * x, 0.0);
    }
    let mut p1 = p0.clone();
    p1[8].y += 0.4748280638789208e-6;
    p1[16].y += 0.06173805612670781e-6;
    repaired_cells_equal_fresh_ones(&p0, &p1).unwrap();
}
