//! Tracking without obstacles: the head's error E_Γ goes to zero and the head rung becomes
//! perpendicular to the path (the paper's Section 2.2, MATH.md §2.4–§2.5).

mod common;
use common::*;
use herd_core::ReferenceTrajectory;
use herd_leaders::LeadersConfig;

struct Outcome {
    max_e_gamma_cruise: f64,
    final_e_gamma: f64,
    final_distance_to_reference: f64,
    final_rung_cosine: f64,
    max_rung_cosine_cruise: f64,
    peak_strain: f64,
}

/// Runs the default network over `traj` for its duration plus `settle_s`, at dt = 1 ms.
fn run(traj: &ReferenceTrajectory, settle_s: f64, cruise_from_s: f64) -> Outcome {
    let cfg = LeadersConfig::default();
    let mut net = network_on(&cfg, traj);
    let world = empty_world();
    let dt = 1e-3;
    let steps = ((traj.duration_s() + settle_s) / dt).round() as usize;
    let (mut max_e, mut max_cos) = (0.0f64, 0.0f64);
    let mut last = traj.sample(0.0);
    for i in 0..steps {
        let t = i as f64 * dt;
        last = traj.sample(t);
        net.step(&last, &world, dt).unwrap();
        if t > cruise_from_s && t < traj.duration_s() {
            max_e = max_e.max(traj.path().nearest(net.head_center()).1);
            max_cos = max_cos.max(rung_cosine(&net, traj.sample(t + dt).tangent));
        }
    }
    let end = traj.sample(steps as f64 * dt);
    let out = Outcome {
        max_e_gamma_cruise: max_e,
        final_e_gamma: traj.path().nearest(net.head_center()).1,
        final_distance_to_reference: (end.position - net.head_center()).norm(),
        final_rung_cosine: rung_cosine(&net, last.tangent),
        max_rung_cosine_cruise: max_cos,
        peak_strain: net.monitor().peak_abs_strain(),
    };
    eprintln!(
        "E_Γ cruise max {:.3e}, final {:.3e}, ‖Γ − c_x‖ final {:.3e}, rung cos final {:.3e} (cruise max {:.3e}), peak strain {:.4}",
        out.max_e_gamma_cruise,
        out.final_e_gamma,
        out.final_distance_to_reference,
        out.final_rung_cosine,
        out.max_rung_cosine_cruise,
        out.peak_strain
    );
    out
}

#[test]
fn tracking_straight_reference_error_goes_to_zero_and_rung_is_perpendicular() {
    let o = run(&straight(30.0), 5.0, 5.0);
    // Feedforward makes the straight-line steady state exact: E_Γ ≤ 1e-6 m during cruise
    // and at the end, the head ≤ 1e-3 m from the (stopped) reference point.
    assert!(o.max_e_gamma_cruise < 1e-6, "{}", o.max_e_gamma_cruise);
    assert!(o.final_e_gamma < 1e-6);
    assert!(o.final_distance_to_reference < 1e-3);
    // x1 − x2 ⊥ τ: |cos| ≤ 1e-6.
    assert!(o.final_rung_cosine < 1e-6 && o.max_rung_cosine_cruise < 1e-6);
    // The start-up ramp compresses the ladder slightly (measured 1.5 %).
    assert!(o.peak_strain < 0.05);
}

#[test]
fn tracking_curved_reference_error_goes_to_zero_and_rung_is_perpendicular() {
    let traj = curved();
    let o = run(&traj, 30.0, 3.0);
    // On curves the error is bounded but not zero while moving (measured 0.100 m and a
    // rung 9.8° off the normal; tolerances 0.15 m and |cos| ≤ 0.25, 14.5°). After the
    // reference stops it goes to zero, slowly, because the bent tail relaxes through the
    // friction: after 30 s E_Γ ≤ 1e-3 m, ‖Γ − c_x‖ ≤ 1e-2 m, rung |cos| ≤ 1e-3.
    assert!(o.max_e_gamma_cruise < 0.15, "{}", o.max_e_gamma_cruise);
    assert!(o.max_rung_cosine_cruise < 0.25, "{}", o.max_rung_cosine_cruise);
    assert!(o.final_e_gamma < 1e-3, "{}", o.final_e_gamma);
    assert!(o.final_distance_to_reference < 1e-2, "{}", o.final_distance_to_reference);
    assert!(o.final_rung_cosine < 1e-3, "{}", o.final_rung_cosine);
    assert!(o.peak_strain < herd_leaders::LEMMA_STRAIN_BOUND);
}
