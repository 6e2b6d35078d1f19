//! Proposition 1: the homogeneous network (no external force at all) is asymptotically
//! stable: V never increases, springs return to rest length, all leaders share a velocity.

mod common;
use common::*;
use herd_core::Pose2;
use herd_core::rng::{Stream, seeded_stream};
use herd_leaders::{LeaderNetwork, LeadersConfig};
use rand::Rng;

/// No friction, no tracking, orienting or sensing: only springs and (isotropic) dampers.
fn homogeneous(count: usize) -> LeadersConfig {
    LeadersConfig {
        count,
        friction: 0.0,
        tracking_servo: 0.0,
        tracking_gain: 0.0,
        orienting_gain: 0.0,
        sensing_gain: 0.0,
        max_sensing_force: 0.0,
        init_perturbation_m: 0.15,
        ..Default::default()
    }
}

fn run(seed: u64, count: usize) {
    let cfg = homogeneous(count);
    let mut rng = seeded_stream(seed, Stream::LeaderInit);
    let mut net = LeaderNetwork::new(&cfg, Pose2 { position: v(1.0, 2.0), heading_rad: 0.7 }, &mut rng).unwrap();
    // Random initial velocities too.
    for k in 0..count {
        let vel = v(rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5));
        net.set_leader_state(k, net.positions()[k], vel).unwrap();
    }
    let mean_v0 = net.velocities().iter().sum::<herd_core::Vec2>() / count as f64;
    let world = empty_world();
    let reference = still_reference(v(0.0, 0.0), v(1.0, 0.0)); // Γ̇ = Γ̈ = 0: feedforward is 0.
    let dt = 1e-3;
    let v0 = net.paper_lyapunov_v();
    assert!(v0 > 1e-2, "the perturbation must start with energy, V0 = {v0}");
    let mut prev = v0;
    let mut worst_rise: f64 = 0.0;
    for _ in 0..40_000 {
        net.step(&reference, &world, dt).unwrap();
        let now = net.paper_lyapunov_v();
        worst_rise = worst_rise.max(now - prev);
        prev = now;
    }
    // Semi-implicit Euler dissipates a modified energy, not V itself, so V could rise within
    // a step by O(dt²ω²)·V; with c = 4 the damping dominates and the measured rises are
    // round-off (≤ 1.2e-16 absolute). Tolerance: 1e-9·V0 per step.
    assert!(worst_rise <= 1e-9 * v0, "V rose by {worst_rise} in a step (V0 = {v0})");
    eprintln!(
        "seed {seed}: V0 = {v0:.4}, worst one-step rise {worst_rise:.3e}, final strain {:.2e}",
        net.monitor().max_abs_strain()
    );
    // Converged to rest lengths with a common velocity (40 s): tolerances 1e-6.
    let m = net.monitor();
    assert!(m.max_abs_strain() < 1e-6, "max strain {}", m.max_abs_strain());
    let mean_v = net.velocities().iter().sum::<herd_core::Vec2>() / count as f64;
    let spread = net.velocities().iter().map(|u| (u - mean_v).norm()).fold(0.0, f64::max);
    assert!(spread < 1e-6, "velocity spread {spread}");
    // Internal forces conserve momentum, so the common velocity is the initial mean.
    assert!((mean_v - mean_v0).norm() < 1e-9, "{mean_v} vs {mean_v0}");
    assert!(m.all_meshes_convex());
}

#[test]
fn proposition_1_energy_never_increases_and_springs_return_to_rest() {
    for seed in [1, 2, 3] {
        run(seed, 10);
    }
}

#[test]
fn proposition_1_holds_for_a_longer_ladder() {
    run(11, 20);
}
