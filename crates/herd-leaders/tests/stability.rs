//! The time-step limit: its value against the exact spectral limit of the linearised
//! amplification matrix and against independent references (dense eigen-solves, a converged
//! Lanczos process) from 4 to 10⁵ leaders, random configurations, rejection of larger steps,
//! and RK4 against semi-implicit Euler.

mod common;
#[path = "stability/reference.rs"]
mod reference;
use common::*;
use herd_core::Vec2;
use herd_leaders::{
    DamperKind, IntegratorKind, Ladder, LeaderError, LeadersConfig, LinearisedOperators, StabilityLimits,
};
use nalgebra::DMatrix;
use proptest::prelude::*;
use reference::{dense, dense_limits, lanczos_limits};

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

fn limits(cfg: &LeadersConfig) -> StabilityLimits {
    StabilityLimits::compute(&Ladder::new(cfg.count, cfg.spacing_m).unwrap(), cfg)
}

fn operators(cfg: &LeadersConfig) -> LinearisedOperators {
    LinearisedOperators::at_rest(&Ladder::new(cfg.count, cfg.spacing_m).unwrap(), cfg)
}

/// The bounds are certified: λ_K and λ_C never below the dense eigen-solver's, the limit never
/// above the dense solution of λ_max(h²K + 2hC) = 4, and each within 1e-12 of it.
#[test]
fn stability_limit_is_certified_and_within_1e_12_of_the_dense_one_up_to_64_leaders() {
    let mut worst: f64 = 0.0;
    for count in [4, 6, 8, 10, 12, 16, 20, 32, 48, 64] {
        for (damper, stiffness, tracking_servo) in
            [(DamperKind::Isotropic, 200.0, 5.0), (DamperKind::Axial, 200.0, 5.0), (DamperKind::Isotropic, 3e4, 80.0)]
        {
            let cfg = LeadersConfig { count, damper, stiffness, tracking_servo, ..Default::default() };
            let (k, c) = dense(&operators(&cfg));
            let (lk, lc, h) = dense_limits(&k, &c);
            let s = limits(&cfg);
            let case = format!("M = {count}, {damper:?}, κ = {stiffness}, k_v = {tracking_servo}: {s:?}");
            assert!(s.lambda_stiffness >= lk && s.lambda_stiffness <= lk * (1.0 + 1e-12), "{case}, dense λ_K {lk}");
            assert!(s.lambda_damping >= lc && s.lambda_damping <= lc * (1.0 + 1e-12), "{case}, dense λ_C {lc}");
            let semi = s.semi_implicit_euler_s;
            assert!(semi <= h && semi >= h * (1.0 - 1e-12), "{case}, dense limit {h}");
            assert!(s.rk4_s <= 2.6 / lk.sqrt().max(lc), "{case}");
            worst = worst.max(1.0 - semi / h);
        }
    }
    eprintln!("largest relative shortfall of the semi-implicit limit: {worst:.2e}");
}

/// The same against the crate's former method (Lanczos, converged; regula falsi in h), from
/// 100 to 2000 leaders.
#[test]
fn stability_limit_agrees_with_a_converged_lanczos_process_up_to_2000_leaders() {
    for (count, damper) in [(100, DamperKind::Isotropic), (400, DamperKind::Axial), (2000, DamperKind::Isotropic)] {
        let cfg = LeadersConfig { count, damper, ..Default::default() };
        let (lk, lc, h) = lanczos_limits(&operators(&cfg));
        let s = limits(&cfg);
        let case = format!("M = {count}, {damper:?}: {s:?} vs Lanczos ({lk}, {lc}, {h})");
        // Ritz values are lower bounds, so the certified λ are above them, and the Lanczos
        // limit is slightly above the true one (which ours is below).
        assert!(s.lambda_stiffness >= lk && s.lambda_stiffness <= lk * (1.0 + 1e-11), "{case}");
        assert!(s.lambda_damping >= lc && s.lambda_damping <= lc * (1.0 + 1e-11), "{case}");
        assert!(s.semi_implicit_euler_s <= h && s.semi_implicit_euler_s >= h * (1.0 - 1e-11), "{case}");
    }
}

/// Longer ladders: the root grows with M (interlacing), so each limit is at most the
/// 2000-leader one; and it is within 1e-4 of it, hence of the exact one. 10⁵ leaders compute
/// (in about 40 ms in release) and agree with 2·10⁴.
#[test]
fn stability_limit_of_long_ladders_is_within_1e_4_of_the_2000_leader_one() {
    for base in [
        LeadersConfig::default(),
        LeadersConfig { damper: DamperKind::Axial, stiffness: 900.0, ..Default::default() },
        // A head servo strong enough that λ_C is a head mode above the bulk.
        LeadersConfig { tracking_servo: 200.0, orienting_gain: 2000.0, ..Default::default() },
    ] {
        let exact = limits(&LeadersConfig { count: 2000, ..base });
        let mut previous = exact;
        for count in [2002, 4000, 20_000, 100_000] {
            let s = limits(&LeadersConfig { count, ..base });
            let case = format!("M = {count}: {s:?}, M = 2000: {exact:?}");
            for (long, short, larger_is_safe) in [
                (s.lambda_stiffness, exact.lambda_stiffness, true),
                (s.lambda_damping, exact.lambda_damping, true),
                (s.semi_implicit_euler_s, exact.semi_implicit_euler_s, false),
                (s.rk4_s, exact.rk4_s, false),
            ] {
                assert!(long.is_finite() && long > 0.0, "{case}");
                if larger_is_safe {
                    assert!(long >= short && long <= short * (1.0 + 1e-4), "{case}");
                } else {
                    assert!(long <= short && long >= short * (1.0 - 1e-4), "{case}");
                }
            }
            assert!((s.semi_implicit_euler_s / previous.semi_implicit_euler_s - 1.0).abs() < 1e-4, "{case}");
            previous = s;
        }
    }
}

/// A valid configuration with the keys that enter the limit drawn over (most of) their
/// accepted ranges, log-uniformly.
fn random_config() -> impl Strategy<Value = LeadersConfig> {
    let log = |lo: f64, hi: f64| (lo.log10()..hi.log10()).prop_map(|e| 10f64.powf(e));
    let gain = move |lo: f64, hi: f64| prop_oneof![1 => Just(0.0), 4 => log(lo, hi)];
    (
        (2usize..=20).prop_map(|r| 2 * r),
        log(1e-3, 1e3),
        log(1e-2, 1e8),
        gain(1e-3, 1e6),
        gain(1e-3, 1e3),
        gain(1e-3, 1e3),
        gain(1e-3, 1e2),
        gain(1e-2, 1e5),
        prop_oneof![Just(DamperKind::Isotropic), Just(DamperKind::Axial)],
    )
        .prop_map(
            |(count, mass_kg, stiffness, damping, friction, tracking_servo, tracking_gain, orienting_gain, damper)| {
                LeadersConfig {
                    count,
                    mass_kg,
                    stiffness,
                    damping,
                    friction,
                    tracking_servo,
                    tracking_gain,
                    orienting_gain,
                    damper,
                    ..Default::default()
                }
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Over random valid configurations both limits are finite, positive, and never above the
    /// dense ones (and within 1e-12 of the semi-implicit one).
    #[test]
    fn stability_limit_is_finite_positive_and_safe_for_random_configs(cfg in random_config()) {
        prop_assert!(cfg.validate().is_ok());
        let s = limits(&cfg);
        let (k, c) = dense(&operators(&cfg));
        let (lk, lc, h) = dense_limits(&k, &c);
        for limit in [s.semi_implicit_euler_s, s.rk4_s] {
            prop_assert!(limit.is_finite() && limit > 0.0, "{s:?}");
        }
        prop_assert!(s.semi_implicit_euler_s <= h * (1.0 + 1e-14), "{s:?} vs dense {h}");
        prop_assert!(s.semi_implicit_euler_s >= h * (1.0 - 1e-12), "{s:?} vs dense {h}");
        prop_assert!(s.rk4_s <= 2.6 / lk.sqrt().max(lc) * (1.0 + 1e-14), "{s:?} vs dense ({lk}, {lc})");
    }
}
