//! Perspective and bilinear maps, point location, rung jumps (MATH.md §4).
#![allow(non_snake_case)]
mod common;

use common::{OwnedDomain, boundary_distance, point_in_polygon, random_convex_ladder};
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{LeaderDomain, Vec2};
use herd_followers::{Bilinear, DomainMaps, Homography, MeshMap, TransformKind};
use rand::Rng;

fn virt(h: usize, ell: f64) -> [Vec2; 4] {
    let a = h as f64 * ell;
    [Vec2::new(a, ell), Vec2::new(a, 0.0), Vec2::new(a + ell, 0.0), Vec2::new(a + ell, ell)]
}

/// Domain at t + s with positions advanced linearly by the velocities (exact for the
/// linear-in-time corner motion used by the FD checks).
fn shifted(d: &OwnedDomain, s: f64) -> OwnedDomain {
    let mut e = d.clone();
    for (p, v) in e.positions.iter_mut().zip(&d.velocities) {
        *p += v * s;
    }
    e
}

fn mesh_homography(d: &OwnedDomain, h: usize) -> Homography {
    let m = d.meshes[h];
    Homography::from_corners(
        &m.corners.map(|k| d.positions[k]),
        &m.corners.map(|k| d.velocities[k]),
        &virt(h, d.spacing),
        m.number,
    )
    .unwrap()
}

fn interior_point<R: Rng>(rng: &mut R, corners: &[Vec2; 4]) -> Vec2 {
    // Random convex combination (inside a convex quad).
    let w: [f64; 4] = std::array::from_fn(|_| rng.random_range(0.05..1.0));
    let s: f64 = w.iter().sum();
    (0..4).fold(Vec2::zeros(), |acc, k| acc + corners[k] * (w[k] / s))
}

fn rel(a: Vec2, b: Vec2) -> f64 {
    (a - b).norm() / b.norm().max(1e-3)
}

#[test]
fn homography_maps_corners_exactly_and_inverts() {
    let mut rng = seeded_stream(1, Stream::Misc);
    for _ in 0..200 {
        let d = random_convex_ladder(&mut rng, 10, 0.15);
        for h in 0..d.meshes.len() {
            let t = mesh_homography(&d, h);
            let c = d.meshes[h].corners.map(|k| d.positions[k]);
            let v = virt(h, d.spacing);
            for k in 0..4 {
                // tolerance: 1e-12 of the spacing / the world coordinate scale
                assert!((t.to_virtual(c[k]) - v[k]).norm() < 1e-12 * d.spacing.max(1.0) * 10.0);
                assert!((t.to_world(v[k]) - c[k]).norm() < 1e-12 * 100.0);
                assert!(t.weight(c[k]) > 0.0, "w > 0 at the corners");
            }
            for _ in 0..10 {
                let p = interior_point(&mut rng, &c);
                assert!((t.to_world(t.to_virtual(p)) - p).norm() < 1e-11, "T⁻¹(T(p)) = p");
            }
        }
    }
}

#[test]
fn dT_dp_and_dT_dt_match_central_finite_differences() {
    let mut rng = seeded_stream(2, Stream::Misc);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        let d = random_convex_ladder(&mut rng, 8, 0.15);
        for h in 0..d.meshes.len() {
            let t = mesh_homography(&d, h);
            let c = d.meshes[h].corners.map(|k| d.positions[k]);
            let p = interior_point(&mut rng, &c);
            let eps = 1e-6 * d.spacing;
            let j = t.d_virtual_d_world(p);
            for (col, e) in [Vec2::new(eps, 0.0), Vec2::new(0.0, eps)].into_iter().enumerate() {
                let fd = (t.to_virtual(p + e) - t.to_virtual(p - e)) / (2.0 * eps);
                let an = j.column(col).into_owned();
                worst = worst.max((fd - an).norm() / j.norm());
            }
            // J_G = J_T⁻¹ and det J_T = det H / w³
            let jg = t.d_world_d_virtual(t.to_virtual(p));
            assert!((jg * j - herd_followers::Mat2::identity()).norm() < 1e-10);
            let w = t.weight(p);
            let det_h = t.virtual_from_world().determinant();
            assert!((j.determinant() - det_h / w.powi(3)).abs() < 1e-10 * j.determinant().abs());
            // ∂T/∂t by FD in time: rebuild the map at t ± s.
            let s = 1e-6;
            let tp = mesh_homography(&shifted(&d, s), h);
            let tm = mesh_homography(&shifted(&d, -s), h);
            let fd_t = (tp.to_virtual(p) - tm.to_virtual(p)) / (2.0 * s);
            let an_t = t.d_virtual_dt(p);
            worst = worst.max((fd_t - an_t).norm() / an_t.norm().max(1.0));
        }
    }
    // tolerance: relative error < 1e-6
    assert!(worst < 1e-6, "worst relative FD disagreement {worst:e}");
}

#[test]
fn chain_rule_d_dt_of_T_equals_commanded_virtual_velocity() {
    let mut rng = seeded_stream(3, Stream::Misc);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        let d = random_convex_ladder(&mut rng, 6, 0.15);
        for h in 0..d.meshes.len() {
            let t = mesh_homography(&d, h);
            let c = d.meshes[h].corners.map(|k| d.positions[k]);
            let p = interior_point(&mut rng, &c);
            let pv = t.to_virtual(p);
            let cmd = Vec2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let pdot = t.world_velocity(pv, cmd);
            let s = 1e-6;
            let tp = mesh_homography(&shifted(&d, s), h).to_virtual(p + pdot * s);
            let tm = mesh_homography(&shifted(&d, -s), h).to_virtual(p - pdot * s);
            worst = worst.max(rel((tp - tm) / (2.0 * s), cmd));
        }
    }
    // tolerance: relative error < 1e-6
    assert!(worst < 1e-6, "chain rule residual {worst:e}");
}

#[test]
fn closed_form_matches_a_centred_dlt() {
    // Independent construction: 8×8 DLT on centred coordinates (MATH.md §4.2(b)).
    let mut rng = seeded_stream(4, Stream::Misc);
    for _ in 0..50 {
        let d = random_convex_ladder(&mut rng, 4, 0.2);
        let t = mesh_homography(&d, 0);
        let src = d.meshes[0].corners.map(|k| d.positions[k]);
        let dst = virt(0, d.spacing);
        let cs = src.iter().sum::<Vec2>() / 4.0;
        let cd = dst.iter().sum::<Vec2>() / 4.0;
        let mut a = nalgebra::SMatrix::<f64, 8, 8>::zeros();
        let mut b = nalgebra::SVector::<f64, 8>::zeros();
        for k in 0..4 {
            let (x, y) = ((src[k] - cs).x, (src[k] - cs).y);
            let (u, v) = ((dst[k] - cd).x, (dst[k] - cd).y);
            a.set_row(
                2 * k,
                &nalgebra::RowSVector::<f64, 8>::from_row_slice(&[x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y]),
            );
            a.set_row(
                2 * k + 1,
                &nalgebra::RowSVector::<f64, 8>::from_row_slice(&[0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y]),
            );
            b[2 * k] = u;
            b[2 * k + 1] = v;
        }
        let hv = a.lu().solve(&b).unwrap();
        let dlt = |p: Vec2| {
            let q = p - cs;
            let w = hv[6] * q.x + hv[7] * q.y + 1.0;
            Vec2::new((hv[0] * q.x + hv[1] * q.y + hv[2]) / w, (hv[3] * q.x + hv[4] * q.y + hv[5]) / w) + cd
        };
        for _ in 0..10 {
            let p = interior_point(&mut rng, &src);
            // tolerance: 1e-12 (MATH.md §9: 8.4e-15)
            assert!((dlt(p) - t.to_virtual(p)).norm() < 1e-12);
        }
    }
}

#[test]
fn bilinear_is_continuous_inverts_and_its_velocity_matches_fd() {
    let mut rng = seeded_stream(5, Stream::Misc);
    for _ in 0..100 {
        let d = random_convex_ladder(&mut rng, 10, 0.15);
        let mut maps = DomainMaps::new(TransformKind::Bilinear);
        maps.rebuild(&d).unwrap();
        let bil = |dd: &OwnedDomain, h: usize| {
            let m = dd.meshes[h];
            Bilinear::new(
                m.corners.map(|k| dd.positions[k]),
                m.corners.map(|k| dd.velocities[k]),
                h as f64 * dd.spacing,
                dd.spacing,
                dd.spacing,
            )
        };
        for h in 0..d.meshes.len() {
            let b = bil(&d, h);
            if h + 1 < d.meshes.len() {
                let b2 = bil(&d, h + 1);
                for k in 0..=10 {
                    let q = Vec2::new((h + 1) as f64 * d.spacing, d.spacing * k as f64 / 10.0);
                    // tolerance: continuity 1e-12 (MATH.md §9: 2e-15)
                    assert!((b.to_world(q) - b2.to_world(q)).norm() < 1e-12 * 100.0);
                }
            }
            let c = d.meshes[h].corners.map(|k| d.positions[k]);
            let p = interior_point(&mut rng, &c);
            let pv = b.to_virtual(p).expect("Newton converges inside a convex mesh");
            assert!((b.to_world(pv) - p).norm() < 1e-10, "inverse");
            assert!(matches!(maps.locate(p, None), l if l.inside));
            // V vs FD in time (tolerance: relative 1e-6)
            let s = 1e-6;
            let fd = (bil(&shifted(&d, s), h).to_world(pv) - bil(&shifted(&d, -s), h).to_world(pv)) / (2.0 * s);
            assert!(rel(fd, b.material_velocity(pv)) < 1e-6);
            // J_G vs FD in space
            let e = 1e-6;
            let jg = b.d_world_d_virtual(pv);
            let fdu = (b.to_world(pv + Vec2::new(e, 0.0)) - b.to_world(pv - Vec2::new(e, 0.0))) / (2.0 * e);
            assert!(rel(fdu, jg.column(0).into_owned()) < 1e-6);
        }
    }
}

#[test]
fn rung_jump_formula_matches_dense_sampling() {
    let mut rng = seeded_stream(6, Stream::Misc);
    let mut max_seen: f64 = 0.0;
    for _ in 0..100 {
        let d = random_convex_ladder(&mut rng, 6, 0.12);
        let mut maps = DomainMaps::new(TransformKind::Perspective);
        maps.rebuild(&d).unwrap();
        let mut sampled: f64 = 0.0;
        for h in 0..d.meshes.len() - 1 {
            let (a, b) = (mesh_homography(&d, h), mesh_homography(&d, h + 1));
            let (xo, xe) = (d.positions[2 * h + 2], d.positions[2 * h + 3]);
            for k in 0..=20_000 {
                let s = k as f64 / 20_000.0;
                let q = xo * (1.0 - s) + xe * s;
                sampled = sampled.max((a.to_virtual(q) - b.to_virtual(q)).norm());
            }
        }
        max_seen = max_seen.max(sampled);
        // tolerance: 1e-7 W absolute (dense sampling resolution; MATH.md §9: 1.7e-10)
        assert!((maps.max_rung_jump() - sampled).abs() < 1e-7 * d.spacing, "{} vs {sampled}", maps.max_rung_jump());
    }
    assert!(max_seen > 1e-3, "the test ladders must produce visible jumps");
}

#[test]
fn point_location_agrees_with_brute_force_point_in_polygon() {
    let mut rng = seeded_stream(7, Stream::Misc);
    let mut counts = [0usize; 2];
    for _ in 0..200 {
        let d = random_convex_ladder(&mut rng, 12, 0.15);
        let mut maps = DomainMaps::new(TransformKind::Perspective);
        maps.rebuild(&d).unwrap();
        let all: Vec<Vec2> = d.positions.clone();
        let (min, max) = all.iter().fold((all[0], all[0]), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
        for _ in 0..200 {
            let p = Vec2::new(rng.random_range(min.x - 0.5..max.x + 0.5), rng.random_range(min.y - 0.5..max.y + 0.5));
            let polys: Vec<[Vec2; 4]> = d.meshes.iter().map(|m| m.corners.map(|k| d.positions[k])).collect();
            // Skip points within 1e-9 of any edge (the ray test is ambiguous there).
            if polys.iter().any(|q| boundary_distance(q, p) < 1e-9) {
                continue;
            }
            let brute = polys.iter().position(|q| point_in_polygon(q, p));
            let loc = maps.locate(p, None);
            match brute {
                Some(h) => {
                    assert!(loc.inside && loc.mesh == h, "p = {p:?}: brute mesh {h}, got {loc:?}");
                    // and the virtual point lies in that mesh's square
                    let a = h as f64 * d.spacing;
                    assert!(loc.p_virtual.x >= a - 1e-9 && loc.p_virtual.x <= a + d.spacing + 1e-9);
                    counts[0] += 1;
                }
                None => {
                    assert!(!loc.inside, "p = {p:?} outside by brute force, got {loc:?}");
                    counts[1] += 1;
                }
            }
        }
    }
    assert!(counts[0] > 1000 && counts[1] > 1000, "{counts:?}");
}

#[test]
fn shared_rung_points_are_located_without_gaps_and_with_hysteresis() {
    let mut rng = seeded_stream(8, Stream::Misc);
    let d = random_convex_ladder(&mut rng, 6, 0.1);
    let mut maps = DomainMaps::new(TransformKind::Perspective);
    maps.rebuild(&d).unwrap();
    let (xo, xe) = (d.positions[2], d.positions[3]);
    for k in 0..=100 {
        let q = xo + (xe - xo) * (k as f64 / 100.0);
        let loc = maps.locate(q, None);
        assert!(loc.inside, "rung point {k} must be inside");
        assert!(loc.mesh <= 1);
        // Keeping the previous mesh on the shared rung.
        assert_eq!(maps.locate(q, Some(1)).mesh, 1);
        assert_eq!(maps.locate(q, Some(0)).mesh, 0);
    }
    // Just across the rung, the previous mesh is kept inside the hysteresis band...
    let mid = (xo + xe) * 0.5;
    let into_mesh1 = (d.positions[4] + d.positions[5]) * 0.5 - mid;
    let p = mid + into_mesh1 * 0.005;
    let l = maps.locate(p, Some(0));
    assert!(l.inside && l.mesh == 0, "{l:?}");
    // ...and dropped well beyond it.
    let l = maps.locate(mid + into_mesh1 * 0.2, Some(0));
    assert!(l.inside && l.mesh == 1, "{l:?}");
}

#[test]
fn outside_points_use_the_nearest_mesh_extension() {
    let d = common::rest_domain(6, Vec2::new(0.0, 0.0), 0.0, 1.0);
    let mut maps = DomainMaps::new(TransformKind::Perspective);
    maps.rebuild(&d).unwrap();
    // Rest ladder heading +x: mesh 1 spans x in [-1, 0]; a point beside the right rail.
    let p = Vec2::new(-0.5, -0.8);
    let l = maps.locate(p, None);
    assert!(!l.inside);
    assert_eq!(l.mesh, 0);
    // At rest T is a rigid motion: u = -x, v = 0.5 - y (right rail at v = W = 1 ... ) so the
    // extension gives v outside [0, 1].
    assert!(l.p_virtual.y > 1.0 || l.p_virtual.y < 0.0, "{l:?}");
    let Some(MeshMap::Perspective(h)) = maps.map(0) else { panic!() };
    assert!((h.to_world(l.p_virtual) - p).norm() < 1e-12);
    assert!(d.positions_world().len() == 6);
}
