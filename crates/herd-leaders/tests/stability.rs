//! The time-step limit: its value against the exact spectral limit of the linearised
//! amplification matrix, rejection of larger steps, and RK4 against semi-implicit Euler.

mod common;
use common::*;
use herd_core::Vec2;
use herd_leaders::{DamperKind, IntegratorKind, LeaderError, LeadersConfig, LinearisedOperators};
use nalgebra::DMatrix;

/// Dense K and C (2M × 2M) from the sparse operators.
fn dense(ops: &LinearisedOperators) -> (DMatrix<f64>, DMatrix<f64>) {
    let m = ops.leader_count();
    let n = 2 * m;
    let (mut k, mut c) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let mut u = vec![Vec2::zeros(); m];
    let (mut ku, mut cu) = (vec![Vec2::zeros(); m], vec![Vec2::zeros(); m]);
    for j in 0..n {
        u.iter_mut().for_each(|x| *x = Vec2::zeros());
        u[j / 2][j % 2] = 1.0;
        ops.apply_stiffness(&u, &mut ku);
        ops.apply_damping(&u, &mut cu);
        for i in 0..n {
            k[(i, j)] = ku[i / 2][i % 2];
            c[(i, j)] = cu[i / 2][i % 2];
        }
    }
    (k, c)
}

/// Spectral radius of the semi-implicit Euler amplification matrix for ẍ = −Kx − Cẋ:
/// x' = (I − h²K) x + h (I − hC) v,  v' = −hK x + (I − hC) v.
fn spectral_radius(k: &DMatrix<f64>, c: &DMatrix<f64>, h: f64) -> f64 {
    let n = k.nrows();
    let i = DMatrix::<f64>::identity(n, n);
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, 0), (n, n)).copy_from(&(&i - k * (h * h)));
    a.view_mut((0, n), (n, n)).copy_from(&((&i - c * h) * h));
    a.view_mut((n, 0), (n, n)).copy_from(&(k * (-h)));
    a.view_mut((n, n), (n, n)).copy_from(&(&i - c * h));
    a.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// The exact linear stability limit, by bisection on the dense spectral radius.
fn exact_limit(k: &DMatrix<f64>, c: &DMatrix<f64>) -> f64 {
    let (mut lo, mut hi) = (1e-4, 0.2);
    for _ in 0..40 {
        let h = 0.5 * (lo + hi);
        if spectral_radius(k, c, h) <= 1.0 + 1e-12 { lo = h } else { hi = h }
    }
    lo
}

#[test]
fn stability_limit_is_below_and_close_to_the_exact_spectral_limit() {
    for (count, damper, stiffness) in
        [(10, DamperKind::Isotropic, 200.0), (10, DamperKind::Axial, 200.0), (20, DamperKind::Isotropic, 500.0)]
    {
        let cfg = LeadersConfig { count, damper, stiffness, ..Default::default() };
        let net = network_on(&cfg, &straight(10.0));
        let ops = LinearisedOperators::at_rest(net.ladder(), net.config());
        let (k, c) = dense(&ops);
        // λ_max from power iteration agrees with the dense symmetric eigen-solver to 1e-9.
        let lk = k.clone().symmetric_eigenvalues().max();
        let lc = c.clone().symmetric_eigenvalues().max();
        let s = net.stability_limits();
        assert!((s.lambda_stiffness - lk).abs() < 1e-9 * lk, "{} vs {lk}", s.lambda_stiffness);
        assert!((s.lambda_damping - lc).abs() < 1e-9 * lc, "{} vs {lc}", s.lambda_damping);
        let exact = exact_limit(&k, &c);
        let ours = net.stability_limit_s();
        eprintln!("M = {count}, {damper:?}, κ = {stiffness}: limit {ours:.5} s, exact spectral {exact:.5} s");
        // Sufficient (never above the exact limit, up to the bisection tolerance) and
        // within 5 % of it.
        assert!(ours <= exact * (1.0 + 1e-6), "{ours} > exact {exact}");
        assert!(ours >= 0.95 * exact, "{ours} is far below exact {exact}");
        // Just above the exact limit the linear scheme is unstable.
        assert!(spectral_radius(&k, &c, 1.02 * exact) > 1.0);
    }
}

#[test]
fn stability_default_limit_is_0_039_s_and_larger_steps_are_rejected() {
    let cfg = LeadersConfig::default();
    let mut net = network_on(&cfg, &straight(10.0));
    let limit = net.stability_limit_s();
    assert!((limit - 0.039).abs() < 5e-4, "{limit}");
    assert!(net.check_time_step(1e-3).is_ok());
    assert!(net.check_time_step(limit).is_ok());
    let err = net.check_time_step(0.05).unwrap_err();
    assert_eq!(err, LeaderError::TimeStepTooLarge { dt_s: 0.05, limit_s: limit });
    assert_eq!(
        err.to_string(),
        format!(
            "0.05 s is above the stability limit {limit:.4} s of this leader network and integrator \
             (see leaders.stiffness, leaders.damping, leaders.mass_kg, leaders.integrator)"
        )
    );
    for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert!(matches!(net.check_time_step(bad), Err(LeaderError::InvalidTimeStep { .. })));
    }
    // step refuses too, and leaves the state untouched.
    let before = net.positions().to_vec();
    let r = straight(10.0).sample(0.5);
    assert!(matches!(net.step(&r, &empty_world(), 0.05), Err(LeaderError::TimeStepTooLarge { .. })));
    assert_eq!(net.positions(), &before[..]);
    assert_eq!(net.monitor().steps(), 0);
    // A stiffer network has a smaller limit.
    let stiff = network_on(&LeadersConfig { stiffness: 2000.0, ..Default::default() }, &straight(10.0));
    assert!(stiff.stability_limit_s() < 0.5 * limit);
    assert!(stiff.check_time_step(0.03).is_err());
    // RK4 has its own, larger limit.
    let rk = network_on(&LeadersConfig { integrator: IntegratorKind::Rk4, ..Default::default() }, &straight(10.0));
    assert!(rk.stability_limit_s() > 0.07 && rk.check_time_step(0.05).is_ok());
}

#[test]
fn stability_steps_near_the_limit_stay_bounded() {
    // At 0.95 of the limit the homogeneous-plus-friction network, kicked, decays.
    let cfg = LeadersConfig { init_perturbation_m: 0.1, ..Default::default() };
    let mut net = network_on(&cfg, &straight(10.0));
    let dt = 0.95 * net.stability_limit_s();
    let r = still_reference(net.head_center(), v(1.0, 0.0));
    let e0 = net.energy_j();
    for _ in 0..2000 {
        net.step(&r, &empty_world(), dt).unwrap();
    }
    assert!(net.energy_j() < 1e-3 * e0, "{} vs {e0}", net.energy_j());
}

#[test]
fn rk4_and_semi_implicit_euler_agree_on_a_short_run() {
    let traj = curved();
    let world = gate_world(6.0, 1.6);
    let run = |integrator, dt: f64| {
        let cfg = LeadersConfig { integrator, init_perturbation_m: 0.05, ..Default::default() };
        let mut net = network_on(&cfg, &traj);
        for i in 0..(4.0 / dt).round() as usize {
            net.step(&traj.sample(i as f64 * dt), &world, dt).unwrap();
        }
        net.positions().to_vec()
    };
    let euler = run(IntegratorKind::SemiImplicitEuler, 1e-3);
    let rk4 = run(IntegratorKind::Rk4, 1e-3);
    let rk4_fine = run(IntegratorKind::Rk4, 2.5e-4);
    let diff = |a: &[Vec2], b: &[Vec2]| a.iter().zip(b).map(|(p, q)| (p - q).norm()).fold(0.0, f64::max);
    let d_euler = diff(&euler, &rk4_fine);
    let d_rk4 = diff(&rk4, &rk4_fine);
    eprintln!("4 s: |Euler − RK4(0.25 ms)| = {d_euler:.2e} m, |RK4(1 ms) − RK4(0.25 ms)| = {d_rk4:.2e} m");
    // MATH.md §7: semi-implicit Euler at 1 ms is within ~3e-4 m of the fine RK4 over 20 s;
    // tolerance 1e-3 m over 4 s (measured 5.4e-5 m). RK4 at 1 ms is closer still
    // (measured 2.5e-5 m, MATH.md: 2.7e-5 m; tolerance 1e-4 m): its order is eroded by the
    // non-smooth sensing saturation and the once-per-step reference sample.
    assert!(d_euler < 1e-3 && d_euler > 0.0, "{d_euler}");
    assert!(d_rk4 < 1e-4 && d_rk4 < d_euler, "{d_rk4}");
}
