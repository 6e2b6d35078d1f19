//! The coverage laws against dense linear algebra (MATH.md §5.3).
use herd_core::Vec2;
use herd_core::rng::{Stream, seeded_stream};
use herd_followers::density::{Density, GaussianComponent};
use herd_followers::{BlockJacobi, CoverageLaw, Lloyd, Rect, TvdC, TvdD1, VoronoiCells};
use nalgebra::{DMatrix, DVector};
use rand::Rng;

fn dense_i_minus_j(vc: &VoronoiCells) -> DMatrix<f64> {
    let n = vc.len();
    let mut a = DMatrix::<f64>::identity(2 * n, 2 * n);
    for i in 0..n {
        for j in 0..n {
            let b = vc.jacobian_block(i, j);
            for r in 0..2 {
                for c in 0..2 {
                    a[(2 * i + r, 2 * j + c)] -= b[(r, c)];
                }
            }
        }
    }
    a
}

#[test]
fn tvd_c_solves_i_minus_j_and_estimates_its_condition() {
    let mut rng = seeded_stream(41, Stream::Misc);
    let rect = Rect::new(4.0, 1.0);
    let gauss = Density::gaussian_mixture(
        vec![GaussianComponent { mean: Vec2::new(1.5, 0.5), sigma: 0.4, weight: 1.0 }],
        8,
        12,
    );
    let mut vc = VoronoiCells::new();
    let (mut tvd_c, mut tvd_d1) = (TvdC::new(), TvdD1::new());
    let mut solved = 0;
    let mut max_cond2: f64 = 0.0;
    for trial in 0..40 {
        let density = if trial % 2 == 0 { Density::Uniform } else { gauss.clone() };
        let n = 5 + trial % 20;
        let pts: Vec<Vec2> =
            (0..n).map(|_| Vec2::new(rng.random_range(0.0..4.0), rng.random_range(0.0..1.0))).collect();
        vc.compute(&pts, rect, &density, true).unwrap();
        let mut out = vec![Vec2::zeros(); n];
        let outcome = tvd_c.velocities(2.0, &vc, &mut out);
        let a = dense_i_minus_j(&vc);
        let sv = a.singular_values();
        let exact_cond2 = sv.max() / sv.min();
        let est = outcome.condition_estimate.unwrap();
        // The power-iteration estimate is a lower bound. tolerance: within [0.5, 1 + 1e-9] × cond₂
        assert!(est <= exact_cond2 * (1.0 + 1e-9) && est >= 0.5 * exact_cond2, "est {est}, exact {exact_cond2}");
        assert_eq!(outcome.fell_back, est > herd_followers::TVD_C_MAX_CONDITION);
        max_cond2 = max_cond2.max(exact_cond2);
        let ke = DVector::from_iterator(
            2 * n,
            vc.centroids().iter().zip(vc.generators()).flat_map(|(c, p)| {
                let e = (c - p) * 2.0;
                [e.x, e.y]
            }),
        );
        if !outcome.fell_back {
            let x = DVector::from_iterator(2 * n, out.iter().flat_map(|v| [v.x, v.y]));
            // tolerance: relative residual of (I − J) ṗ = K e below 1e-10 (MATH.md §9: 2.4e-8)
            let res = (&a * &x - &ke).norm() / ke.norm();
            assert!(res < 1e-10, "residual {res:e}");
            solved += 1;
        }
        // D1 = (I + J) K e, block-Jacobi = (I − J_ii)⁻¹ K e_i
        tvd_d1.velocities(2.0, &vc, &mut out);
        let two_i = DMatrix::<f64>::identity(2 * n, 2 * n) * 2.0;
        let d1 = (&two_i - &a) * &ke;
        for i in 0..n {
            assert!((out[i] - Vec2::new(d1[2 * i], d1[2 * i + 1])).norm() < 1e-12 * (1.0 + d1.norm()));
        }
        BlockJacobi.velocities(2.0, &vc, &mut out);
        for i in 0..n {
            let blk = a.fixed_view::<2, 2>(2 * i, 2 * i).into_owned();
            let want = blk.try_inverse().unwrap() * Vec2::new(ke[2 * i], ke[2 * i + 1]);
            assert!((out[i] - want).norm() < 1e-9 * (1.0 + want.norm()));
        }
        Lloyd.velocities(2.0, &vc, &mut out);
        assert!((out[0] - Vec2::new(ke[0], ke[1])).norm() < 1e-15);
    }
    assert!(solved > 5, "{solved}");
    println!("max cond2 seen {max_cond2:e}");
}
