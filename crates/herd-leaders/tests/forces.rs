//! The forces of MATH.md §2: internal forces cancel, the sensing force is continuous at the
//! range and points away, the spring force is the negative gradient of the spring energy,
//! and the linearised operators used for the stability limit are the force Jacobians.

mod common;
use common::*;
use herd_core::Vec2;
use herd_core::rng::{Stream, seeded_stream};
use herd_leaders::forces::{sense_obstacles, spring_force};
use herd_leaders::{DamperKind, LeaderNetwork, LeadersConfig, LinearisedOperators};
use rand::Rng;

fn random_state(seed: u64, cfg: &LeadersConfig) -> LeaderNetwork {
    let mut rng = seeded_stream(seed, Stream::Misc);
    let mut net =
        LeaderNetwork::new(cfg, herd_core::Pose2 { position: v(0.5, 0.5), heading_rad: 1.1 }, &mut rng).unwrap();
    for k in 0..cfg.count {
        let vel = v(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        net.set_leader_state(k, net.positions()[k], vel).unwrap();
    }
    net
}

#[test]
fn internal_spring_and_damper_forces_sum_to_zero() {
    for damper in [DamperKind::Isotropic, DamperKind::Axial] {
        // Only springs and dampers: every external gain off, a still reference, no obstacles.
        let cfg = LeadersConfig {
            damper,
            friction: 0.0,
            tracking_servo: 0.0,
            tracking_gain: 0.0,
            orienting_gain: 0.0,
            init_perturbation_m: 0.2,
            ..Default::default()
        };
        let mut net = random_state(5, &cfg);
        let f = net.compute_forces(&still_reference(v(0.0, 0.0), v(1.0, 0.0)), &empty_world()).to_vec();
        let total: Vec2 = f.iter().sum();
        let scale: f64 = f.iter().map(|x| x.norm()).sum();
        assert!(scale > 1.0, "the random state must load the springs");
        // Tolerance: 1e-12 relative to Σ‖f_k‖ (round-off).
        assert!(total.norm() < 1e-12 * scale, "{damper:?}: Σ f = {total}");
        // And the total torque about the origin vanishes too (central pair forces), for
        // the springs alone (isotropic dampers are not central).
        let cfg0 = LeadersConfig { damping: 0.0, ..cfg };
        let mut net0 = LeaderNetwork::from_state(&cfg0, net.positions(), net.velocities()).unwrap();
        let f0 = net0.compute_forces(&still_reference(v(0.0, 0.0), v(1.0, 0.0)), &empty_world()).to_vec();
        let torque: f64 = net0.positions().iter().zip(&f0).map(|(x, f)| x.x * f.y - x.y * f.x).sum();
        assert!(torque.abs() < 1e-11 * scale, "torque {torque}");
    }
}

#[test]
fn sensing_force_is_continuous_at_range_and_points_away() {
    let p = LeadersConfig::default();
    let world = gate_world(0.0, 3.0); // disks at (0, ±3), r = 0.6
    let mut prev: Option<Vec2> = None;
    // Walk from the surface (d = 0) of the upper disk out to d = 1.5 m, below it.
    for i in 0..=1500 {
        let d = i as f64 * 1e-3;
        let x = v(0.0, 3.0 - (0.6 + d));
        let s = sense_obstacles(x, &world, &p);
        if d < 1.0 - 1e-9 {
            assert_eq!(s.contacts, 1);
            // Points away from the obstacle (−y here), magnitude ≤ F_max.
            assert!(s.force.y < 0.0 || s.force.norm() < 1e-9, "d = {d}: {}", s.force);
            assert!(s.force.x.abs() < 1e-9 && s.force.norm() <= p.max_sensing_force + 1e-12);
        } else {
            assert_eq!(s.force, Vec2::zeros(), "d = {d}");
        }
        if let Some(q) = prev {
            // Continuous: over a 1 mm step the force changes by at most 0.5 N anywhere
            // (the steepest unsaturated slope is 2k1/(d−δ)³ ≈ 268 N/m at saturation onset).
            assert!((s.force - q).norm() < 0.5, "jump at d = {d}: {} → {}", q, s.force);
        }
        prev = Some(s.force);
    }
    // Just inside the range the force is tiny; at the range it is exactly zero.
    let near = sense_obstacles(v(0.0, 3.0 - 0.6 - (1.0 - 1e-7)), &world, &p);
    assert!(near.force.norm() < 1e-5 && near.force.norm() > 0.0);
    // Inside the obstacle: saturated along the outward normal.
    let inside = sense_obstacles(v(0.0, 2.7), &world, &p);
    assert!((inside.force - v(0.0, -p.max_sensing_force)).norm() < 1e-9, "{}", inside.force);
    assert_eq!(inside.min_distance_m, 0.0);
    // Two obstacles in range: the forces add, each along its own normal.
    let both = sense_obstacles(v(0.0, 0.0), &gate_world(0.0, 1.35), &p);
    assert_eq!(both.contacts, 2);
    assert!(both.force.norm() < 1e-12, "symmetric gate: {}", both.force);
}

fn spring_energy(x: &[Vec2], edges: &[herd_leaders::topology::EdgeEntry], kappa: f64) -> f64 {
    edges.iter().map(|e| 0.5 * kappa * ((x[e.a] - x[e.b]).norm() - e.spring.rest_length_m).powi(2)).sum()
}

#[test]
fn spring_force_is_negative_gradient_of_spring_energy() {
    let cfg = LeadersConfig { init_perturbation_m: 0.2, ..Default::default() };
    let net = random_state(9, &cfg);
    let x = net.positions().to_vec();
    let edges = net.ladder().edges();
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for k in 0..x.len() {
        let mut f = Vec2::zeros();
        for a in net.ladder().neighbours(k) {
            f += spring_force(x[k], x[a.leader], a.rest_length_m, cfg.stiffness);
        }
        for dim in 0..2 {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[k][dim] += h;
            xm[k][dim] -= h;
            let grad =
                (spring_energy(&xp, edges, cfg.stiffness) - spring_energy(&xm, edges, cfg.stiffness)) / (2.0 * h);
            worst = worst.max((f[dim] + grad).abs());
        }
    }
    // Central differences, h = 1e-6: tolerance 1e-6 N (measured ~1e-8).
    assert!(worst < 1e-6, "max |f + ∇U| = {worst}");
    // And the energy method agrees with this energy.
    assert!((net.spring_energy_j() - spring_energy(&x, edges, cfg.stiffness)).abs() < 1e-12);
}

#[test]
fn linearised_operators_are_the_force_jacobians() {
    // At rest on a still reference at the head centre, heading +x: −m K = ∂F/∂x and
    // −m C = ∂F/∂ẋ, checked by central differences along random directions.
    for damper in [DamperKind::Isotropic, DamperKind::Axial] {
        let cfg = LeadersConfig { damper, ..Default::default() };
        let mut rng = seeded_stream(1, Stream::Misc);
        let start = herd_core::Pose2 { position: v(0.0, 0.0), heading_rad: 0.0 };
        let base = LeaderNetwork::new(&cfg, start, &mut rng).unwrap();
        let ops = LinearisedOperators::at_rest(base.ladder(), base.config());
        let reference = still_reference(v(0.0, 0.0), v(1.0, 0.0));
        let world = empty_world();
        let m = cfg.count;
        for trial in 0..4 {
            let u: Vec<Vec2> = (0..m).map(|_| v(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))).collect();
            let h = 1e-6;
            let forces = |dx: f64, dv: f64| {
                let x: Vec<Vec2> = base.positions().iter().zip(&u).map(|(x, u)| x + dx * u).collect();
                let vel: Vec<Vec2> = u.iter().map(|u| dv * u).collect();
                let mut n = LeaderNetwork::from_state(&cfg, &x, &vel).unwrap();
                n.compute_forces(&reference, &world).to_vec()
            };
            let (fp, fm) = (forces(h, 0.0), forces(-h, 0.0));
            let (gp, gm) = (forces(0.0, h), forces(0.0, -h));
            let mut ku = vec![Vec2::zeros(); m];
            let mut cu = vec![Vec2::zeros(); m];
            ops.apply_stiffness(&u, &mut ku);
            ops.apply_damping(&u, &mut cu);
            for k in 0..m {
                let dfdx = (fp[k] - fm[k]) / (2.0 * h);
                let dfdv = (gp[k] - gm[k]) / (2.0 * h);
                // Tolerance 1e-5 N per unit displacement (central differences, h = 1e-6).
                assert!(
                    (dfdx + cfg.mass_kg * ku[k]).norm() < 1e-5,
                    "{damper:?} trial {trial} leader {k}: {dfdx} vs {}",
                    -ku[k]
                );
                assert!(
                    (dfdv + cfg.mass_kg * cu[k]).norm() < 1e-5,
                    "{damper:?} trial {trial} leader {k}: {dfdv} vs {}",
                    -cu[k]
                );
            }
        }
    }
}

#[test]
fn axial_damper_ignores_rigid_rotation_isotropic_resists_it() {
    // A rigid rotation ẋ_k = ω × (x_k − c): no edge changes length, so the axial dashpots
    // are silent while the paper's isotropic damper opposes the turn (MATH.md §2.1).
    let rest = herd_core::domain::ladder_rest_positions(10, v(0.0, 0.0), 0.3, 1.0);
    let c: Vec2 = rest.iter().sum::<Vec2>() / 10.0;
    let omega = 0.7;
    let vel: Vec<Vec2> = rest.iter().map(|x| omega * v(-(x.y - c.y), x.x - c.x)).collect();
    let torque = |damper| {
        let cfg = LeadersConfig {
            damper,
            friction: 0.0,
            tracking_servo: 0.0,
            tracking_gain: 0.0,
            orienting_gain: 0.0,
            ..Default::default()
        };
        let mut net = LeaderNetwork::from_state(&cfg, &rest, &vel).unwrap();
        let f = net.compute_forces(&still_reference(v(0.0, 0.0), v(1.0, 0.0)), &empty_world()).to_vec();
        let max = f.iter().map(|x| x.norm()).fold(0.0, f64::max);
        let t: f64 = rest.iter().zip(&f).map(|(x, f)| (x.x - c.x) * f.y - (x.y - c.y) * f.x).sum();
        (max, t)
    };
    let (axial_max, _) = torque(DamperKind::Axial);
    let (iso_max, iso_torque) = torque(DamperKind::Isotropic);
    assert!(axial_max < 1e-12, "{axial_max}");
    assert!(iso_max > 0.1 && iso_torque < -0.1, "isotropic damper must brake the turn: {iso_torque}");
}
