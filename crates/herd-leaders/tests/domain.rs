//! Construction and the LeaderDomain seam.

mod common;
use common::*;
use herd_core::domain::ladder_rest_positions;
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{LeaderDomain, Pose2, Vec2};
use herd_leaders::{LeaderError, LeaderNetwork, LeadersConfig};

#[test]
fn network_starts_at_rest_around_the_start_pose_and_exposes_its_domain() {
    let cfg = LeadersConfig::default();
    let start = Pose2 { position: v(3.0, -2.0), heading_rad: 0.8 };
    let mut rng = seeded_stream(1, Stream::LeaderInit);
    let net = LeaderNetwork::new(&cfg, start, &mut rng).unwrap();
    assert_eq!(net.positions_world(), &ladder_rest_positions(10, v(3.0, -2.0), 0.8, 1.0)[..]);
    assert!(net.velocities_world().iter().all(|u| *u == Vec2::zeros()));
    assert_eq!(net.meshes(), &herd_core::ladder_meshes(10)[..]);
    assert_eq!(LeaderDomain::spacing_m(&net), 1.0);
    assert!((net.head_center() - v(3.0, -2.0)).norm() < 1e-12);
    let m = net.monitor();
    assert!(m.max_abs_strain() < 1e-12 && m.all_meshes_convex() && !m.strain_bound_exceeded());
    assert!(m.mesh_signed_areas().iter().all(|a| (a - 1.0).abs() < 1e-12));
    assert!(m.mesh_min_corner_cross().iter().all(|c| (c - 1.0).abs() < 1e-12));
    assert_eq!(net.energy_j(), net.spring_energy_j());
    assert!(net.energy_j() < 1e-20);
    // Usable as a trait object by layer 3.
    let dyn_domain: &dyn LeaderDomain = &net;
    assert_eq!(dyn_domain.positions_world().len(), 10);
}

#[test]
fn initial_perturbation_is_seeded_and_bounded() {
    let cfg = LeadersConfig { init_perturbation_m: 0.1, ..Default::default() };
    let start = Pose2 { position: v(0.0, 0.0), heading_rad: 0.0 };
    let a = LeaderNetwork::new(&cfg, start, &mut seeded_stream(5, Stream::LeaderInit)).unwrap();
    let b = LeaderNetwork::new(&cfg, start, &mut seeded_stream(5, Stream::LeaderInit)).unwrap();
    let c = LeaderNetwork::new(&cfg, start, &mut seeded_stream(6, Stream::LeaderInit)).unwrap();
    assert_eq!(a.positions(), b.positions());
    assert_ne!(a.positions(), c.positions());
    let rest = ladder_rest_positions(10, start.position, 0.0, 1.0);
    let offsets: Vec<f64> = a.positions().iter().zip(&rest).map(|(p, q)| (p - q).norm()).collect();
    assert!(offsets.iter().all(|d| *d <= 0.1 && *d > 0.0), "{offsets:?}");
}

#[test]
fn bad_initial_states_are_rejected_with_clear_errors() {
    let cfg = LeadersConfig::default();
    // Mirror image (odd leaders on the left): every mesh clockwise.
    let mut x = ladder_rest_positions(10, v(0.0, 0.0), 0.0, 1.0);
    for p in &mut x {
        p.y = -p.y;
    }
    let err = LeaderNetwork::from_state(&cfg, &x, &[Vec2::zeros(); 10]).unwrap_err();
    match &err {
        LeaderError::NonConvexMesh { mesh, corners, signed_area, .. } => {
            assert_eq!((*mesh, *corners), (1, [1, 2, 4, 3]));
            assert!(*signed_area < 0.0);
        }
        other => panic!("{other:?}"),
    }
    assert!(err.to_string().contains("mesh 1"), "{err}");
    // A huge perturbation folds some mesh.
    let wild = LeadersConfig { init_perturbation_m: 2.0, ..Default::default() };
    let start = Pose2 { position: v(0.0, 0.0), heading_rad: 0.0 };
    let rejected = (0..20)
        .filter(|s| LeaderNetwork::new(&wild, start, &mut seeded_stream(*s, Stream::LeaderInit)).is_err())
        .count();
    assert!(rejected > 0);
    // Wrong lengths, non-finite values, bad start pose, bad index.
    assert!(matches!(
        LeaderNetwork::from_state(&cfg, &x[..8], &[Vec2::zeros(); 8]),
        Err(LeaderError::WrongLength { .. })
    ));
    let mut nan = ladder_rest_positions(10, v(0.0, 0.0), 0.0, 1.0);
    nan[4].x = f64::NAN;
    assert!(matches!(
        LeaderNetwork::from_state(&cfg, &nan, &[Vec2::zeros(); 10]),
        Err(LeaderError::NonFiniteState { leader: 4, what: "position", .. })
    ));
    let bad_start = Pose2 { position: v(f64::INFINITY, 0.0), heading_rad: 0.0 };
    assert!(matches!(
        LeaderNetwork::new(&cfg, bad_start, &mut seeded_stream(0, Stream::LeaderInit)),
        Err(LeaderError::NonFiniteStart { .. })
    ));
    let mut net = LeaderNetwork::new(&cfg, start, &mut seeded_stream(0, Stream::LeaderInit)).unwrap();
    assert!(matches!(
        net.set_leader_state(10, Vec2::zeros(), Vec2::zeros()),
        Err(LeaderError::LeaderIndex { index: 10, count: 10 })
    ));
}

#[test]
fn non_finite_reference_and_state_are_reported_not_propagated_silently() {
    let cfg = LeadersConfig::default();
    let start = Pose2 { position: v(0.0, 0.0), heading_rad: 0.0 };
    let mut net = LeaderNetwork::new(&cfg, start, &mut seeded_stream(0, Stream::LeaderInit)).unwrap();
    let world = empty_world();
    let mut r = still_reference(v(0.0, 0.0), v(1.0, 0.0));
    r.velocity.x = f64::NAN;
    assert!(matches!(net.step(&r, &world, 1e-3), Err(LeaderError::NonFiniteReference { what: "velocity", .. })));
    assert_eq!(net.monitor().steps(), 0);
    // A NaN velocity injected into the state: the step reports it, and so does the monitor.
    net.set_leader_state(7, net.positions()[7], v(f64::NAN, 0.0)).unwrap();
    let ok = still_reference(v(0.0, 0.0), v(1.0, 0.0));
    let err = net.step(&ok, &world, 1e-3).unwrap_err();
    assert!(matches!(err, LeaderError::NonFiniteState { .. }), "{err}");
    assert!(net.monitor().non_finite().is_some());
    assert!(net.monitor().strain_bound_exceeded());
    // Further steps refuse.
    assert!(matches!(net.step(&ok, &world, 1e-3), Err(LeaderError::NonFiniteState { .. })));
}

#[test]
fn determinism_same_seed_same_run_bit_for_bit() {
    let cfg = LeadersConfig { init_perturbation_m: 0.05, ..Default::default() };
    let traj = curved();
    let world = gate_world(6.0, 1.6);
    let run = || {
        let mut net = LeaderNetwork::new(
            &cfg,
            Pose2 { position: v(0.0, 0.0), heading_rad: 0.0 },
            &mut seeded_stream(3, Stream::LeaderInit),
        )
        .unwrap();
        for i in 0..3000 {
            net.step(&traj.sample(i as f64 * 1e-3), &world, 1e-3).unwrap();
        }
        (net.positions().to_vec(), net.velocities().to_vec(), net.monitor().clone())
    };
    assert_eq!(run(), run());
}
