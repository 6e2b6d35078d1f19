//! Obstacles: MATH.md §7's 1.5 m gate (two r = 0.6 m disks ±1.35 m off the path) is passed
//! with every leader farther than δ and every strain below e*; a gate that is too narrow
//! breaks the bound and the monitor reports it.

mod common;
use common::*;
use herd_core::World;
use herd_leaders::{LEMMA_STRAIN_BOUND, LeadersConfig};

struct Pass {
    min_distance: f64,
    peak_strain: f64,
    violation_steps: u64,
    non_convex_steps: u64,
    min_cross: f64,
    final_x: f64,
}

fn pass_gate(cfg: &LeadersConfig, world: &World) -> Pass {
    let traj = straight(20.0);
    let mut net = network_on(cfg, &traj);
    let dt = 1e-3;
    let mut min_d = f64::INFINITY;
    for i in 0..((traj.duration_s() + 3.0) / dt) as usize {
        net.step(&traj.sample(i as f64 * dt), world, dt).unwrap();
        // Independent check of the monitor with the exact world distance.
        for x in net.positions() {
            min_d = min_d.min(world.distance(*x));
        }
    }
    let m = net.monitor();
    assert!(
        (m.min_obstacle_distance_seen_m() - min_d).abs() < 1e-12,
        "monitor {} vs {}",
        m.min_obstacle_distance_seen_m(),
        min_d
    );
    let p = Pass {
        min_distance: min_d,
        peak_strain: m.peak_abs_strain(),
        violation_steps: m.strain_violation_steps(),
        non_convex_steps: m.non_convex_steps(),
        min_cross: m.min_corner_cross_seen(),
        final_x: net.positions().iter().map(|x| x.x).fold(f64::INFINITY, f64::min),
    };
    eprintln!(
        "min distance {:.4} m, peak strain {:.4}, violation steps {}, non-convex steps {}, min corner cross {:.3}, tail x {:.2}",
        p.min_distance, p.peak_strain, p.violation_steps, p.non_convex_steps, p.min_cross, p.final_x
    );
    p
}

#[test]
fn obstacles_gate_is_passed_beyond_safe_distance_with_strain_below_lemma_bound() {
    let cfg = LeadersConfig::default();
    let p = pass_gate(&cfg, &gate_world(8.0, 1.35));
    // No leader within δ = 0.2 m (it starts 0.25 m from each disk surface when level).
    assert!(p.min_distance > cfg.safe_distance_m, "{}", p.min_distance);
    assert!(p.peak_strain < LEMMA_STRAIN_BOUND && p.violation_steps == 0);
    assert!(p.non_convex_steps == 0 && p.min_cross > 0.5);
    // The whole ladder went through (tail beyond the gate at x = 8 + 0.6).
    assert!(p.final_x > 8.6, "{}", p.final_x);
}

#[test]
fn obstacles_too_narrow_gate_breaks_the_bound_and_the_monitor_reports_it() {
    // A 0.7 m gap (disks ±0.95 m off the path, narrower than the 1 m ladder) and a ten
    // times stronger sensing force: the body is held at the gate while the head is still
    // pulled towards the reference, and springs strain beyond e*.
    let cfg = LeadersConfig { max_sensing_force: 200.0, sensing_gain: 5.0, ..Default::default() };
    let p = pass_gate(&cfg, &gate_world(8.0, 0.95));
    assert!(p.peak_strain >= LEMMA_STRAIN_BOUND, "{}", p.peak_strain);
    assert!(p.violation_steps > 0, "the violation must be counted");
}

#[test]
fn obstacles_monitor_flags_a_stretched_state_at_construction() {
    let cfg = LeadersConfig { count: 4, ..Default::default() };
    // Rung (1, 2) stretched by 20 %.
    let x = [v(0.0, -0.6), v(0.0, 0.6), v(-1.0, -0.5), v(-1.0, 0.5)];
    let net = herd_leaders::LeaderNetwork::from_state(&cfg, &x, &[herd_core::Vec2::zeros(); 4]).unwrap();
    let m = net.monitor();
    assert!(m.strain_bound_exceeded());
    assert_eq!(m.strain_violation_edges(), 1);
    assert_eq!(m.strain_violation_steps(), 1);
    assert!((m.max_abs_strain() - 0.2).abs() < 1e-12);
    let e = net.ladder().edges()[m.max_strain_edge()];
    assert_eq!((e.a, e.b), (0, 1));
    assert!((m.strains()[m.max_strain_edge()] - 0.2).abs() < 1e-12);
}
