//! The Lemma (MATH.md §3): every |strain| below e* = 3 − 2√2 keeps every mesh strictly
//! convex; the exact threshold with both diagonals is 2 − √3.

mod common;
use common::*;
use herd_core::Vec2;
use herd_core::domain::ladder_rest_positions;
use herd_core::geom::is_strictly_convex_ccw;
use herd_core::rng::{Stream, seeded_stream};
use herd_leaders::{EXACT_CONVEXITY_STRAIN, LEMMA_STRAIN_BOUND, Ladder, LeaderError, LeaderNetwork, LeadersConfig};
use proptest::prelude::*;
use rand::Rng;

fn max_strain(ladder: &Ladder, x: &[Vec2]) -> f64 {
    ladder.edges().iter().map(|e| ((x[e.a] - x[e.b]).norm() / e.spring.rest_length_m - 1.0).abs()).fold(0.0, f64::max)
}

fn all_convex(ladder: &Ladder, x: &[Vec2]) -> bool {
    ladder.meshes().iter().all(|m| is_strictly_convex_ccw(&m.corners.map(|k| x[k])))
}

#[test]
fn lemma_constants_are_exact() {
    assert!((LEMMA_STRAIN_BOUND - (2.0 - 2f64.sqrt()) / (2.0 + 2f64.sqrt())).abs() < 1e-15);
    assert!((LEMMA_STRAIN_BOUND - 0.171_572_875_253_809_9).abs() < 1e-15);
    assert!((EXACT_CONVEXITY_STRAIN - (2.0 - 3f64.sqrt())).abs() < 1e-15);
}

#[test]
fn lemma_strain_bound_keeps_meshes_convex_many_seeded_samples() {
    // One mesh, corners displaced uniformly in [−a, a]². With a = 0.2 l0 no spring triangle
    // can flip orientation (heights ≥ 0.7 l0), so every sample is reachable from rest
    // without passing a degenerate triangle; those below e* must all be convex
    // (0 exceptions). With a = 0.5 l0, strains reach far beyond the bound and non-convex
    // meshes appear, so the test discriminates; every non-convex sample has a strain
    // ≥ 2 − √3, the exact threshold (as in MATH.md §3's numerical check).
    let ladder = Ladder::new(4, 1.0).unwrap();
    let rest = ladder_rest_positions(4, v(0.0, 0.0), 0.3, 1.0);
    let mut rng = seeded_stream(42, Stream::Misc);
    let (mut below, mut above_nonconvex) = (0usize, 0usize);
    for i in 0..200_000 {
        let a = if i % 2 == 0 { 0.2 } else { 0.5 };
        let x: Vec<Vec2> = rest.iter().map(|p| p + v(rng.random_range(-a..a), rng.random_range(-a..a))).collect();
        let e = max_strain(&ladder, &x);
        let convex = all_convex(&ladder, &x);
        if a == 0.2 && e < LEMMA_STRAIN_BOUND {
            below += 1;
            assert!(convex, "strain {e} < e* but non-convex: {x:?}");
        }
        if !convex && e > LEMMA_STRAIN_BOUND {
            above_nonconvex += 1;
        }
        if !convex {
            assert!(e >= EXACT_CONVEXITY_STRAIN, "non-convex at strain {e} < 2 − √3: {x:?}");
        }
    }
    assert!(below > 10_000, "only {below} samples below e*");
    assert!(above_nonconvex > 100, "only {above_nonconvex} non-convex samples above the bound");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]
    /// A whole 10-leader ladder, every leader displaced by at most 0.06 l0 per coordinate:
    /// then every |strain| ≤ 2·√2·0.06 < e*, and every mesh must be strictly convex.
    #[test]
    fn lemma_small_deformations_of_a_ladder_stay_convex(
        d in proptest::collection::vec((-0.06f64..0.06, -0.06f64..0.06), 10),
        heading in -3.2f64..3.2,
    ) {
        let ladder = Ladder::new(10, 1.0).unwrap();
        let x: Vec<Vec2> = ladder_rest_positions(10, v(2.0, -1.0), heading, 1.0)
            .iter().zip(&d).map(|(p, (dx, dy))| p + v(*dx, *dy)).collect();
        let e = max_strain(&ladder, &x);
        prop_assert!(e < LEMMA_STRAIN_BOUND);
        prop_assert!(all_convex(&ladder, &x));
        // The network accepts it and its monitor agrees.
        let net = LeaderNetwork::from_state(&LeadersConfig::default(), &x, &[Vec2::zeros(); 10]).unwrap();
        prop_assert!(net.monitor().all_meshes_convex());
        prop_assert!(!net.monitor().strain_bound_exceeded());
        prop_assert!((net.monitor().max_abs_strain() - e).abs() < 1e-12);
    }
}

/// MATH.md §3's extremal mesh for strain `e`, pushed `lift` beyond flat at B:
/// A = (−a, 0), B = (0, lift), C = (a, 0), D = (0, d) (CCW order A, B, C, D; diagonals AC
/// and BD), with AB = BC = 1 − e and AD = CD = 1 + e.
fn extremal(e: f64, lift: f64) -> [Vec2; 4] {
    let a = ((1.0 - e).powi(2) - lift * lift).sqrt();
    let d = ((1.0 + e).powi(2) - a * a).sqrt();
    [v(-a, 0.0), v(0.0, lift), v(a, 0.0), v(0.0, d)]
}

fn quad_strains(q: &[Vec2; 4]) -> f64 {
    let s = |i: usize, j: usize, rest: f64| ((q[i] - q[j]).norm() / rest - 1.0).abs();
    let r2 = 2f64.sqrt();
    [s(0, 1, 1.0), s(1, 2, 1.0), s(2, 3, 1.0), s(3, 0, 1.0), s(0, 2, r2), s(1, 3, r2)].into_iter().fold(0.0, f64::max)
}

#[test]
fn lemma_extremal_mesh_just_above_exact_threshold_is_not_convex() {
    // At exactly 2 − √3 with B on AC: every strain ≤ e (BD exactly −e), and the corner at B
    // is flat.
    let e0 = EXACT_CONVEXITY_STRAIN;
    let q0 = extremal(e0, 0.0);
    assert!((quad_strains(&q0) - e0).abs() < 1e-12);
    assert!(((q0[1] - q0[3]).norm() / 2f64.sqrt() - (1.0 - e0)).abs() < 1e-12);
    // Just above: e = (2 − √3) + 1e-4; lift B towards D by half the slack BD has gained.
    let e = e0 + 1e-4;
    let d_flat = extremal(e, 0.0)[3].y;
    let slack = d_flat - 2f64.sqrt() * (1.0 - e);
    assert!(slack > 0.0);
    let q = extremal(e, 0.5 * slack);
    let worst = quad_strains(&q);
    assert!(worst <= e + 1e-12 && worst > LEMMA_STRAIN_BOUND, "max strain {worst}");
    assert!(!is_strictly_convex_ccw(&q), "{q:?} should be reflex at B");
    // The network refuses it as an initial state and names the mesh.
    let cfg = LeadersConfig { count: 4, ..Default::default() };
    // Ladder order: leaders (1, 2, 4, 3) are the mesh corners (A, B, C, D).
    let x = [q[0], q[1], q[3], q[2]];
    let err = LeaderNetwork::from_state(&cfg, &x, &[Vec2::zeros(); 4]).unwrap_err();
    assert!(matches!(err, LeaderError::NonConvexMesh { mesh: 1, .. }), "{err}");
    // Slightly below the exact threshold the same construction (B not lifted) is convex.
    let below = extremal(e0 - 1e-4, -1e-3);
    assert!(quad_strains(&below) < e0 && is_strictly_convex_ccw(&below));
}
