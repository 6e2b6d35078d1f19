//! Voronoi cells, centroids and ∂C/∂p in a rectangle (MATH.md §5.1–5.2).
#![allow(non_snake_case)]
mod common;

use herd_core::Vec2;
use herd_core::rng::{Stream, seeded_stream};
use herd_followers::density::{Density, GaussianComponent};
use herd_followers::{Mat2, Rect, VoronoiCells};
use rand::Rng;

fn random_points<R: Rng>(rng: &mut R, n: usize, rect: Rect) -> Vec<Vec2> {
    (0..n).map(|_| Vec2::new(rng.random_range(0.0..rect.width), rng.random_range(0.0..rect.height))).collect()
}

/// Cell i by brute force: the rectangle clipped by every bisector half-plane (O(N²)).
fn brute_cell(points: &[Vec2], i: usize, rect: Rect) -> Vec<Vec2> {
    let mut poly = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(rect.width, 0.0),
        Vec2::new(rect.width, rect.height),
        Vec2::new(0.0, rect.height),
    ];
    for (j, pj) in points.iter().enumerate() {
        if j == i {
            continue;
        }
        // keep q with (q − m)·(pj − pi) <= 0
        let nrm = pj - points[i];
        let m = (pj + points[i]) * 0.5;
        let f = |q: Vec2| (q - m).dot(&nrm);
        let mut out = Vec::new();
        for k in 0..poly.len() {
            let (a, b) = (poly[(k + poly.len() - 1) % poly.len()], poly[k]);
            let (fa, fb) = (f(a), f(b));
            if fb <= 0.0 {
                if fa > 0.0 {
                    out.push(a + (b - a) * (fa / (fa - fb)));
                }
                out.push(b);
            } else if fa <= 0.0 {
                out.push(a + (b - a) * (fa / (fa - fb)));
            }
        }
        poly = out;
    }
    poly
}

fn polygon_area_centroid(poly: &[Vec2]) -> (f64, Vec2) {
    let o = poly[0];
    let (mut a2, mut c) = (0.0, Vec2::zeros());
    for k in 0..poly.len() {
        let (a, b) = (poly[k] - o, poly[(k + 1) % poly.len()] - o);
        let cr = a.x * b.y - a.y * b.x;
        a2 += cr;
        c += (a + b) * cr;
    }
    (0.5 * a2, o + c / (3.0 * a2))
}

fn gaussian() -> Density {
    Density::gaussian_mixture(
        vec![
            GaussianComponent { mean: Vec2::new(1.0, 0.4), sigma: 0.3, weight: 1.0 },
            GaussianComponent { mean: Vec2::new(3.0, 0.7), sigma: 0.5, weight: 0.5 },
        ],
        10,
        16,
    )
}

#[test]
fn cells_partition_the_rectangle() {
    let mut rng = seeded_stream(11, Stream::Misc);
    let mut vc = VoronoiCells::new();
    for &n in &[1usize, 2, 3, 7, 20, 100, 1000] {
        let rect = Rect::new(4.0, 1.0);
        let pts = random_points(&mut rng, n, rect);
        vc.compute(&pts, rect, &Density::Uniform, true).unwrap();
        let total: f64 = vc.areas().iter().sum();
        // tolerance: 1e-12 relative
        assert!((total - rect.area()).abs() < 1e-12 * rect.area(), "n = {n}: {total}");
        assert!(vc.areas().iter().all(|&a| a > 0.0));
    }
}

#[test]
fn cells_and_centroids_match_brute_force_half_plane_clipping() {
    let mut rng = seeded_stream(12, Stream::Misc);
    let rect = Rect::new(4.0, 1.0);
    let mut vc = VoronoiCells::new();
    for _ in 0..20 {
        let pts = random_points(&mut rng, 30, rect);
        vc.compute(&pts, rect, &Density::Uniform, false).unwrap();
        for i in 0..pts.len() {
            let (a, c) = polygon_area_centroid(&brute_cell(&pts, i, rect));
            // tolerance: 1e-12 (areas, relative to the rectangle) and 1e-12 m (centroids)
            assert!((vc.areas()[i] - a).abs() < 1e-12 * rect.area());
            assert!((vc.centroids()[i] - c).norm() < 1e-12);
            assert!(vc.cell(i).len() >= 3);
        }
    }
}

#[test]
fn gaussian_centroids_match_brute_force_quadrature() {
    // Brute force: the half-plane cell, fan-triangulated, 40×40 collapsed Gauss rule per
    // triangle (independent of the crate's default order 6).
    let mut rng = seeded_stream(13, Stream::Misc);
    let rect = Rect::new(4.0, 1.0);
    let fine = Density::gaussian_mixture(
        match gaussian() {
            Density::GaussianMixture { components, .. } => components,
            Density::Uniform => unreachable!(),
        },
        40,
        40,
    );
    let default = Density::from_config(&herd_followers::DensityConfig {
        kind: herd_followers::DensityKind::GaussianMixture,
        components: vec![
            herd_followers::GaussianComponentConfig { mean: [1.0, 0.4], sigma: 0.3, weight: 1.0 },
            herd_followers::GaussianComponentConfig { mean: [3.0, 0.7], sigma: 0.5, weight: 0.5 },
        ],
    });
    let mut vc = VoronoiCells::new();
    let mut brute = VoronoiCells::new();
    for _ in 0..5 {
        let pts = random_points(&mut rng, 25, rect);
        vc.compute(&pts, rect, &default, false).unwrap();
        brute.compute(&pts, rect, &fine, false).unwrap();
        // Grid check of the fine rule itself: 2000×500 midpoints, nearest generator.
        let (nx, ny) = (2000, 500);
        let mut m = vec![0.0; pts.len()];
        let mut mq = vec![Vec2::zeros(); pts.len()];
        for a in 0..nx {
            for b in 0..ny {
                let q = Vec2::new((a as f64 + 0.5) * 4.0 / nx as f64, (b as f64 + 0.5) / ny as f64);
                let i = (0..pts.len())
                    .min_by(|&i, &j| (pts[i] - q).norm_squared().total_cmp(&(pts[j] - q).norm_squared()))
                    .unwrap();
                let f = fine.value(q);
                m[i] += f;
                mq[i] += q * f;
            }
        }
        let total_fine: f64 = brute.masses().iter().sum();
        let total_grid: f64 = m.iter().sum::<f64>() * 4.0 / (nx * ny) as f64;
        // tolerance: grid mass 1e-5 relative (midpoint rule, smooth density)
        assert!((total_fine - total_grid).abs() < 1e-5 * total_fine, "{total_fine} {total_grid}");
        for i in 0..pts.len() {
            let cg = mq[i] / m[i];
            // tolerance: grid centroid 2e-3 m (cells cut by the pixel boundaries)
            assert!((brute.centroids()[i] - cg).norm() < 2e-3, "grid {i}");
            // tolerance: default rule vs fine rule, 1e-6 relative mass, 1e-6 m centroid
            assert!((vc.masses()[i] - brute.masses()[i]).abs() < 1e-6 * brute.masses()[i].max(1e-12));
            assert!((vc.centroids()[i] - brute.centroids()[i]).norm() < 1e-6);
        }
    }
}

fn fd_jacobian_check(density: &Density, seed: u64, tol: f64) {
    let mut rng = seeded_stream(seed, Stream::Misc);
    let rect = Rect::new(4.0, 1.0);
    let mut vc = VoronoiCells::new();
    let mut vp = VoronoiCells::new();
    let mut vm = VoronoiCells::new();
    let mut worst: f64 = 0.0;
    let mut worst_nonneighbour: f64 = 0.0;
    for _ in 0..4 {
        let pts = random_points(&mut rng, 20, rect);
        vc.compute(&pts, rect, density, true).unwrap();
        let jmax = (0..pts.len())
            .flat_map(|i| {
                std::iter::once(vc.jacobian_diagonal(i).norm()).chain(vc.neighbours(i).map(|(_, b)| b.norm()))
            })
            .fold(0.0, f64::max);
        let h = 1e-6;
        for j in 0..pts.len() {
            for axis in 0..2 {
                let mut p = pts.clone();
                let mut m = pts.clone();
                p[j][axis] += h;
                m[j][axis] -= h;
                vp.compute(&p, rect, density, false).unwrap();
                vm.compute(&m, rect, density, false).unwrap();
                for i in 0..pts.len() {
                    let fd = (vp.centroids()[i] - vm.centroids()[i]) / (2.0 * h);
                    let an: Mat2 = vc.jacobian_block(i, j);
                    let col = an.column(axis).into_owned();
                    let err = (fd - col).norm() / jmax;
                    let neighbour = i == j || vc.neighbours(i).any(|(k, _)| k == j);
                    if neighbour {
                        worst = worst.max(err);
                    } else {
                        assert_eq!(col, Vec2::zeros(), "non-neighbour blocks are zero");
                        worst_nonneighbour = worst_nonneighbour.max(fd.norm() / jmax);
                    }
                }
            }
        }
    }
    assert!(worst < tol, "worst relative dC/dp error {worst:e}");
    assert!(worst_nonneighbour < tol, "FD of non-neighbour blocks {worst_nonneighbour:e}");
}

#[test]
fn dC_dp_uniform_matches_finite_differences() {
    // tolerance: 1e-6 relative to the largest block (MATH.md §9: 1.9e-9)
    fd_jacobian_check(&Density::Uniform, 14, 1e-6);
}

#[test]
fn dC_dp_gaussian_matches_finite_differences() {
    // tolerance: 1e-5 relative (quadrature orders 10 on triangles, 16 on edges)
    fd_jacobian_check(&gaussian(), 15, 1e-5);
}

#[test]
fn duplicate_and_coincident_generators_do_not_panic() {
    let rect = Rect::new(4.0, 1.0);
    let mut vc = VoronoiCells::new();
    let mut pts = vec![Vec2::new(1.0, 0.5); 5];
    pts.push(Vec2::new(3.0, 0.5));
    pts.push(Vec2::new(3.0, 0.5 + 1e-14));
    pts.push(Vec2::new(0.0, 0.0));
    pts.push(Vec2::new(0.0, 0.0));
    vc.compute(&pts, rect, &Density::Uniform, true).unwrap();
    assert!(vc.separated() > 0);
    let total: f64 = vc.areas().iter().sum();
    assert!((total - rect.area()).abs() < 1e-12 * rect.area());
    assert!(vc.areas().iter().all(|a| *a > 0.0));
    // all on one line, and on the boundary
    let line: Vec<Vec2> = (0..10).map(|k| Vec2::new(0.4 * k as f64, 0.0)).collect();
    vc.compute(&line, rect, &Density::Uniform, true).unwrap();
    let total: f64 = vc.areas().iter().sum();
    assert!((total - rect.area()).abs() < 1e-12 * rect.area());
    // bad input is an error, not a panic
    assert!(vc.compute(&[Vec2::new(5.0, 0.5)], rect, &Density::Uniform, true).is_err());
    assert!(vc.compute(&[Vec2::new(f64::NAN, 0.5)], rect, &Density::Uniform, true).is_err());
    assert!(vc.compute(&[], rect, &Density::Uniform, true).is_err());
    assert!(vc.compute(&[Vec2::new(0.5, 0.5)], Rect::new(-1.0, 1.0), &Density::Uniform, true).is_err());
}

#[test]
fn grid_generators_have_no_zero_length_ridge_neighbours() {
    // Cocircular quadruples: the diagonal Delaunay edge has a zero-length ridge.
    let rect = Rect::new(4.0, 1.0);
    let pts: Vec<Vec2> = common::grid_points(33, 4.0, 1.0).collect();
    let mut vc = VoronoiCells::new();
    vc.compute(&pts, rect, &Density::Uniform, true).unwrap();
    // grid_points picks 11 columns × 3 rows: a full grid.
    for i in 0..pts.len() {
        for (j, _) in vc.neighbours(i) {
            let d = pts[j] - pts[i];
            assert!(d.x.abs() < 1e-12 || d.y.abs() < 1e-12, "diagonal neighbour {i}-{j} on a grid");
        }
    }
    // Centroids of a grid are the generators (CVT).
    for (c, p) in vc.centroids().iter().zip(&pts) {
        // tolerance: 1e-12 m
        assert!((c - p).norm() < 1e-12);
    }
}

#[test]
fn a_failed_computation_leaves_no_stale_cells() {
    let rect = Rect::new(2.0, 1.0);
    let pts: Vec<Vec2> = (0..50).map(|k| Vec2::new(0.04 * k as f64 + 0.01, 0.3 + 0.01 * (k % 7) as f64)).collect();
    let mut vc = VoronoiCells::new();
    vc.compute(&pts, rect, &Density::Uniform, true).unwrap();
    assert_eq!(vc.len(), 50);
    let mut more = pts.clone();
    more.extend(pts.iter().map(|p| Vec2::new(p.x, p.y + 0.5)));
    more.push(Vec2::new(3.0, 0.5)); // outside: the computation fails
    assert!(vc.compute(&more, rect, &Density::Uniform, true).is_err());
    assert_eq!(vc.len(), 0);
    for i in [0, 49, 60, 100] {
        assert!(vc.cell(i).is_empty());
        assert_eq!(vc.neighbours(i).count(), 0);
    }
    assert!(vc.storage_order().is_empty());
    // and it recovers
    more.pop();
    vc.compute(&more, rect, &Density::Uniform, true).unwrap();
    assert_eq!(vc.len(), 100);
    let total: f64 = vc.areas().iter().sum();
    assert!((total - rect.area()).abs() < 1e-12 * rect.area());
}
