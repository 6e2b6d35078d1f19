//! The decentralised structure: a leader's force depends on its own state, its sensor, its
//! graph neighbours and (leaders 1 and 2 only) the reference; nothing else.

mod common;
use common::*;
use herd_core::Vec2;
use herd_leaders::forces::{HeadReference, LocalView, NeighbourState, leader_force};
use herd_leaders::{LeaderNetwork, LeadersConfig};

fn moving_reference() -> herd_core::ReferenceSample {
    herd_core::ReferenceSample {
        t_s: 1.0,
        s_m: 0.5,
        position: v(0.3, 0.1),
        velocity: v(1.0, 0.2),
        acceleration: v(0.1, -0.3),
        tangent: v(1.0, 0.2).normalize(),
    }
}

#[test]
fn decentralised_non_neighbour_state_does_not_change_a_leaders_force() {
    let cfg = LeadersConfig { init_perturbation_m: 0.1, ..Default::default() };
    let traj = straight(10.0);
    let mut net = network_on(&cfg, &traj);
    let world = gate_world(0.5, 1.2); // obstacles within range of the head
    let reference = moving_reference();
    let before = net.compute_forces(&reference, &world).to_vec();
    let m = net.leader_count();
    for k in 0..m {
        for j in 0..m {
            if j == k {
                continue;
            }
            let mut probe = net.clone();
            let (xj, vj) = (probe.positions()[j], probe.velocities()[j]);
            probe.set_leader_state(j, xj + v(0.13, -0.07), vj + v(0.5, 0.25)).unwrap();
            let after = probe.compute_forces(&reference, &world).to_vec();
            if net.ladder().are_neighbours(k, j) {
                // A neighbour's change must show (so this test can fail).
                assert_ne!(after[k], before[k], "leader {k} ignores neighbour {j}");
            } else {
                // Bit-for-bit equal: no information from non-neighbours.
                assert_eq!(after[k], before[k], "leader {k} depends on non-neighbour {j}");
            }
        }
    }
}

#[test]
fn decentralised_reference_reaches_only_the_head() {
    let cfg = LeadersConfig::default();
    let mut net = network_on(&cfg, &straight(10.0));
    let world = empty_world();
    let a = net.compute_forces(&moving_reference(), &world).to_vec();
    let mut other = moving_reference();
    other.position += v(1.0, -2.0);
    other.velocity += v(0.5, 0.5);
    other.tangent = v(0.0, 1.0);
    let b = net.compute_forces(&other, &world).to_vec();
    assert_ne!(a[0], b[0]);
    assert_ne!(a[1], b[1]);
    for k in 2..net.leader_count() {
        assert_eq!(a[k], b[k], "leader {k} sees the reference");
    }
}

#[test]
fn leader_force_uses_the_partner_only_through_the_neighbour_list() {
    let p = LeadersConfig::default();
    let head = HeadReference {
        partner: 1,
        position: v(0.0, 0.0),
        velocity: v(1.0, 0.0),
        acceleration: Vec2::zeros(),
        tangent: v(1.0, 0.0),
    };
    let partner = NeighbourState { index: 1, position: v(0.2, 0.5), velocity: Vec2::zeros(), rest_length_m: 1.0 };
    let view = |neighbours: &[NeighbourState]| {
        leader_force(&LocalView {
            index: 0,
            position: v(0.0, -0.5),
            velocity: Vec2::zeros(),
            neighbours,
            sensing_force: Vec2::zeros(),
            head: Some(head),
            params: &p,
        })
    };
    let with = view(&[partner]);
    // Expected by hand: spring (rest, 0), damper 0, tracking m k_v (Γ̇ + k2(Γ − c_x)) +
    // (M/2) k3 Γ̇ with c_x = (0.1, 0), orienting −k4 ((x1 − x2)·τ) τ with x1 − x2 = (−0.2, −1):
    // the paper's couple, as the misalignment (11°) is below 30° (MATH §2.5).
    let spring = herd_leaders::forces::spring_force(v(0.0, -0.5), partner.position, 1.0, p.stiffness);
    let tracking = 5.0 * (v(1.0, 0.0) + (v(0.0, 0.0) - v(0.1, 0.0))) + 5.0 * 0.5 * v(1.0, 0.0);
    let orienting = 10.0 * v(1.0, 0.0);
    assert!((with - (spring + tracking + orienting)).norm() < 1e-12, "{with}");
    // Without the partner among the neighbours the head terms are left out.
    let lone = view(&[]);
    assert_eq!(lone, Vec2::zeros());
}

#[test]
fn decentralised_force_matches_network_evaluation() {
    // The network's force on each leader equals leader_force on a hand-built local view.
    let cfg = LeadersConfig { init_perturbation_m: 0.1, ..Default::default() };
    let mut net = network_on(&cfg, &straight(10.0));
    let world = gate_world(0.5, 1.2);
    let r = moving_reference();
    let f = net.compute_forces(&r, &world).to_vec();
    let net = LeaderNetwork::from_state(&cfg, net.positions(), net.velocities()).unwrap();
    for k in 0..net.leader_count() {
        let neighbours: Vec<NeighbourState> = net
            .ladder()
            .neighbours(k)
            .iter()
            .map(|a| NeighbourState {
                index: a.leader,
                position: net.positions()[a.leader],
                velocity: net.velocities()[a.leader],
                rest_length_m: a.rest_length_m,
            })
            .collect();
        let head = (k < 2).then(|| HeadReference {
            partner: 1 - k,
            position: r.position,
            velocity: r.velocity,
            acceleration: r.acceleration,
            tangent: r.tangent,
        });
        let view = LocalView {
            index: k,
            position: net.positions()[k],
            velocity: net.velocities()[k],
            neighbours: &neighbours,
            sensing_force: herd_leaders::forces::sense_obstacles(net.positions()[k], &world, net.config()).force,
            head,
            params: net.config(),
        };
        assert_eq!(leader_force(&view), f[k]);
    }
}
