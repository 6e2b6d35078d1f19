//! Issue 15, the follower layer: the unicycle motion model (`followers.model = "unicycle"`),
//! steered through its projection point.
mod common;

use common::rest_domain;
use herd_core::geom::cross;
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{Aabb2, SafetyConfig, SafetyMode, Vec2, World};
use herd_followers::{Coverage, FollowerModel, FollowersConfig, ModelKind, Unicycle, UnicycleConfig, built_in_model};
use proptest::prelude::*;

const DT_S: f64 = 0.005;

fn e(theta: f64) -> Vec2 {
    Vec2::new(theta.cos(), theta.sin())
}

proptest! {
    /// Any commands: the centre moves along its heading (the chord of each step along the
    /// mid-step heading, and its length v dt sinc(ω dt/2)), p = c + l e(θ) throughout, and
    /// |v| ≤ v_max, |ω| ≤ ω_max.
    #[test]
    fn the_centre_moves_along_its_heading_within_the_limits(
        heading in -3.2f64..3.2,
        commands in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 50),
        l in 0.02f64..0.2,
    ) {
        let cfg = UnicycleConfig { projection_distance_m: l, ..UnicycleConfig::default() };
        let mut m = Unicycle::new(&cfg, heading);
        let mut p = vec![Vec2::new(0.3, -0.2), Vec2::new(-1.0, 2.0)];
        m.init(&p).unwrap();
        let mut held = vec![Vec2::zeros(); 2];
        for (k, (ux, uy)) in commands.iter().enumerate() {
            let desired = [Vec2::new(*ux, *uy), Vec2::new(-uy * 0.1, ux * 0.1)];
            m.command(&p, &desired, &mut held);
            let (c0, th0) = (m.body_centres_world().unwrap().to_vec(), m.headings_rad().unwrap().to_vec());
            let mut v = held.clone();
            m.advance(&mut p, &mut v, DT_S);
            let (c1, th1) = (m.body_centres_world().unwrap(), m.headings_rad().unwrap());
            for i in 0..2 {
                let w = m.angular_velocities_radps().unwrap()[i];
                let lin = m.linear_velocities_mps()[i];
                prop_assert!(lin.abs() <= cfg.max_linear_mps * (1.0 + 1e-12), "{k}: v = {lin}");
                prop_assert!(w.abs() <= cfg.max_angular_radps * (1.0 + 1e-12), "{k}: ω = {w}");
                let chord = c1[i] - c0[i];
                let mid = th0[i] + 0.5 * w * DT_S;
                // Along the heading to 1e-9 (relative to the step), and as long as the arc.
                prop_assert!(cross(e(mid), chord).abs() <= 1e-9 * (DT_S * cfg.max_linear_mps), "{k}: {chord}");
                let sinc = if w == 0.0 { 1.0 } else { (0.5 * w * DT_S).sin() / (0.5 * w * DT_S) };
                prop_assert!((e(mid).dot(&chord) - lin * DT_S * sinc).abs() <= 1e-15);
                prop_assert!((p[i] - c1[i] - e(th1[i]) * l).norm() <= 1e-12);
                prop_assert!(th1[i] > -std::f64::consts::PI && th1[i] <= std::f64::consts::PI);
                // The reported velocity is the controlled point's displacement.
                prop_assert!((p[i] - (c0[i] + e(th0[i]) * l) - v[i] * DT_S).norm() <= 1e-12);
                prop_assert!(v[i].norm() <= held[i].norm() * (1.0 + 1e-9) + 1e-12);
            }
        }
    }
}

/// A command within the limits is met exactly by the near-identity map: the projection
/// point's velocity at the start of the step is u (to first order over the step).
#[test]
fn within_the_limits_the_projection_point_follows_the_command() {
    let cfg = UnicycleConfig::default();
    let m = Unicycle::new(&cfg, 0.7);
    let u = Vec2::new(0.05, -0.08);
    let (v, w) = m.wheel_command(0.7, u);
    let p_dot = e(0.7) * v + Vec2::new(-(0.7f64).sin(), (0.7f64).cos()) * (cfg.projection_distance_m * w);
    assert!((p_dot - u).norm() < 1e-15, "{p_dot} vs {u}");
    // Above a limit both are scaled by one factor: the direction of ṗ is kept.
    let (v, w) = m.wheel_command(0.7, u * 100.0);
    assert!(v.abs() <= cfg.max_linear_mps && w.abs() <= cfg.max_angular_radps * (1.0 + 1e-15));
    let p_dot = e(0.7) * v + Vec2::new(-(0.7f64).sin(), (0.7f64).cos()) * (cfg.projection_distance_m * w);
    assert!(cross(p_dot, u).abs() < 1e-12 * p_dot.norm() * u.norm() && p_dot.dot(&u) > 0.0);
}

/// Coverage with unicycles converges on a still domain: E_c falls to under 3 % of its
/// initial value; headings start along the given start heading.
#[test]
fn coverage_with_unicycles_converges() {
    let domain = rest_domain(6, Vec2::new(0.0, 0.0), 0.3, 1.0);
    let cfg =
        FollowersConfig { count: 10, model: ModelKind::Unicycle, law: "lloyd".into(), ..FollowersConfig::default() };
    cfg.validate().unwrap();
    let law = herd_followers::LawRegistry::default().build(&cfg).unwrap();
    let model = built_in_model(&cfg, 0.3);
    let mut cov = Coverage::with_parts(&cfg, &domain, &mut seeded_stream(2, Stream::FollowerInit), law, model).unwrap();
    assert_eq!(cov.model_name(), "unicycle");
    assert!(cov.headings_rad().unwrap().iter().all(|&t| t == 0.3));
    let world = World::new(Aabb2::new(Vec2::new(-9.0, -9.0), Vec2::new(9.0, 9.0)), vec![]).unwrap();
    let e0 = cov.update(&domain).unwrap().metrics.e_c;
    for _ in 0..6000 {
        cov.advance(DT_S, &world).unwrap();
        cov.update(&domain).unwrap();
    }
    let e1 = cov.evaluate(&domain).unwrap().e_c;
    assert!(e1 < 0.03 * e0, "E_c {e0} → {e1}");
    let omega = cov.angular_velocities_radps().unwrap();
    assert!(omega.iter().all(|w| w.abs() <= UnicycleConfig::DEFAULT_MAX_ANGULAR_RADPS * (1.0 + 1e-12)));
}

/// With the pair barrier on, unicycles' bodies (radius r around the centres) stay apart:
/// the filter keeps the projection points 2 (r + l) + margin apart, up to the arc's O(dt²).
#[test]
fn unicycle_bodies_stay_apart_with_the_barrier() {
    let domain = rest_domain(6, Vec2::new(0.0, 0.0), 0.0, 1.0);
    let r = 0.03;
    let cfg = FollowersConfig { count: 6, model: ModelKind::Unicycle, radius_m: r, ..FollowersConfig::default() };
    let positions: Vec<Vec2> = (0..6).map(|k| Vec2::new(0.25 * k as f64, 0.5 + 0.05 * (k % 2) as f64)).collect();
    let law = herd_followers::LawRegistry::default().build(&cfg).unwrap();
    let mut cov =
        Coverage::from_world_positions_with_parts(&cfg, &domain, positions, law, built_in_model(&cfg, 0.0)).unwrap();
    let margin_m = 0.01;
    cov.set_safety(&SafetyConfig { mode: SafetyMode::Barrier, margin_m, gamma: 0.5 }).unwrap();
    let world = World::new(Aabb2::new(Vec2::new(-9.0, -9.0), Vec2::new(9.0, 9.0)), vec![]).unwrap();
    let c = Vec2::new(0.6, 0.5);
    for step in 0..1500 {
        // Everyone heads for one point.
        let cmds: Vec<Vec2> = cov.positions_world().iter().map(|p| (c - p) * 3.0).collect();
        cov.set_commands(&cmds).unwrap();
        let rep = cov.advance(DT_S, &world).unwrap();
        let centres = cov.body_centres_world().unwrap();
        for i in 0..6 {
            for j in i + 1..6 {
                let gap = (centres[i] - centres[j]).norm() - 2.0 * r;
                assert!(gap >= margin_m - 1e-4, "step {step}: bodies {i}, {j} {gap} apart");
            }
        }
        assert!(rep.pair_clearance.followers_m >= margin_m - 1e-4, "{:?}", rep.pair_clearance);
    }
}
