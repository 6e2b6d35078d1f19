//! Issue 15, the follower layer: robot size and the robot–robot safety filter
//! (`safety.mode = "barrier"`): no two followers, no follower and leader, no follower and
//! obstacle ever come closer than the sum of radii plus the margin, for any commands.
mod common;

use common::{rest_domain, world_with};
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{ObstacleShape, SafetyConfig, SafetyMode, Vec2, World};
use herd_followers::{Coverage, FollowerError, FollowersConfig, InitKind, LeaderBodies};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const DT_S: f64 = 0.005;

fn barrier(margin_m: f64, gamma: f64) -> SafetyConfig {
    SafetyConfig { mode: SafetyMode::Barrier, margin_m, gamma }
}

/// Smallest follower-pair and follower–leader centre distances minus radii, by brute force.
fn brute_clearance(p: &[Vec2], r: f64, leaders: &[Vec2], r_l: f64) -> (f64, f64) {
    let mut ff = f64::INFINITY;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            ff = ff.min((p[i] - p[j]).norm() - 2.0 * r);
        }
    }
    let fl = p.iter().flat_map(|a| leaders.iter().map(move |b| (a - b).norm() - r - r_l)).fold(f64::INFINITY, f64::min);
    (ff, fl)
}

/// `n` centres at least `2 r` apart in a `side` × `side` square (rejection, seeded).
fn crowd(rng: &mut ChaCha8Rng, n: usize, r: f64, side: f64) -> Vec<Vec2> {
    let mut out: Vec<Vec2> = Vec::new();
    while out.len() < n {
        let p = Vec2::new(rng.random_range(0.0..side), rng.random_range(0.0..side));
        if out.iter().all(|q| (p - q).norm() >= 2.0 * r) {
            out.push(p);
        }
    }
    out
}

fn coverage(positions: Vec<Vec2>, r: f64, max_speed_mps: f64, safety: &SafetyConfig) -> Coverage {
    let domain = rest_domain(6, Vec2::new(1.0, 1.0), 0.0, 1.0);
    let cfg = FollowersConfig { radius_m: r, max_speed_mps, ..FollowersConfig::default() };
    let mut cov = Coverage::from_world_positions(&cfg, &domain, positions).expect("valid");
    cov.set_safety(safety).expect("valid safety");
    cov
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Random crowds, random commands up to the speed limit changed every step, static leaders
    /// and an obstacle: no pair ever gets closer than min(initial clearance, margin); the
    /// report's clearance is the brute-force one; every velocity is finite and within the limit.
    #[test]
    fn no_two_robots_ever_collide(
        seed in 0u64..1_000_000,
        n in 2usize..40,
        r in 0.01f64..0.08,
        margin_m in 0.0f64..0.03,
        gamma in 0.05f64..1.0,
        speed in 0.2f64..3.0,
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let side = (n as f64).sqrt() * 4.0 * r + 0.2;
        let positions = crowd(&mut rng, n, r, side);
        let leaders: Vec<Vec2> = (0..3).map(|_| Vec2::new(rng.random_range(-0.2..side + 0.2), rng.random_range(-0.2..side + 0.2))).collect();
        let r_l = 0.05;
        // Leaders placed where they overlap nobody (else move them out of the way).
        let leaders: Vec<Vec2> = leaders.into_iter().filter(|x| positions.iter().all(|p| (p - x).norm() > r + r_l)).collect();
        let still = vec![Vec2::zeros(); leaders.len()];
        let world = world_with(vec![ObstacleShape::Circle { center: Vec2::new(side + 0.6, side / 2.0), radius: 0.3 }]);
        let mut cov = coverage(positions.clone(), r, speed, &barrier(margin_m, gamma));
        let (ff0, fl0) = brute_clearance(&positions, r, &leaders, r_l);
        let bodies = LeaderBodies { positions_world: &leaders, velocities_world: &still, radius_m: r_l };
        let mut commands = vec![Vec2::zeros(); n];
        for step in 0..80 {
            // Half the time everyone heads for the centre (a squeeze), else random.
            let c = Vec2::new(side / 2.0, side / 2.0);
            for (k, u) in commands.iter_mut().enumerate() {
                let to_centre = c - cov.positions_world()[k];
                *u = if step % 20 < 10 { to_centre.normalize() * speed } else {
                    let a = rng.random_range(-3.2..3.2);
                    Vec2::new(f64::cos(a), f64::sin(a)) * rng.random_range(0.0..speed)
                };
            }
            cov.set_commands(&commands).unwrap();
            let report = cov.advance_among(DT_S, &world, bodies).unwrap();
            let p = cov.positions_world();
            let (ff, fl) = brute_clearance(p, r, &leaders, r_l);
            prop_assert!(ff >= ff0.min(margin_m) - 1e-9, "step {step}: follower clearance {ff} < min({ff0}, {margin_m})");
            prop_assert!(fl >= fl0.min(margin_m) - 1e-9, "step {step}: leader clearance {fl} < min({fl0}, {margin_m})");
            prop_assert!(ff >= -1e-6 && fl >= -1e-6);
            prop_assert_eq!(report.pair_clearance.followers_m, ff.max(f64::NEG_INFINITY));
            if leaders.is_empty() {
                prop_assert_eq!(report.pair_clearance.leaders_m, f64::INFINITY);
            } else {
                prop_assert!((report.pair_clearance.leaders_m - fl).abs() <= 1e-12, "{} vs {fl}", report.pair_clearance.leaders_m);
            }
            prop_assert!(report.infeasible <= n && report.safety_active <= n);
            for v in cov.applied_velocities_world() {
                prop_assert!(v.x.is_finite() && v.y.is_finite());
                prop_assert!(v.norm() <= speed * (1.0 + 1e-9));
            }
            // Obstacle: body at least margin (and min_clearance_m) from the disk.
            for q in p {
                prop_assert!((q - Vec2::new(side + 0.6, side / 2.0)).norm() - 0.3 - r >= margin_m.max(0.05) - 1e-9);
            }
        }
    }
}

/// Two followers driven head-on at each other stop at exactly the margin (the half split:
/// each closes the fraction γ/2 of h per step, so h → 0 from above, never below).
#[test]
fn a_head_on_pair_stops_at_the_margin() {
    let (r, margin_m) = (0.05, 0.02);
    let mut cov = coverage(vec![Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0)], r, 1.0, &barrier(margin_m, 0.5));
    cov.set_commands(&[Vec2::new(1.0, 0.0), Vec2::new(-1.0, 0.0)]).unwrap();
    let world = World::new(herd_core::Aabb2::new(Vec2::new(-9.0, -9.0), Vec2::new(9.0, 9.0)), vec![]).unwrap();
    let mut last = f64::INFINITY;
    for _ in 0..2000 {
        let rep = cov.advance(DT_S, &world).unwrap();
        let c = rep.pair_clearance.followers_m;
        assert!(c >= margin_m - 1e-12 && c <= last + 1e-15, "{c}");
        last = c;
    }
    assert!((last - margin_m).abs() < 1e-6, "{last}");
    // Symmetric: both moved the same distance.
    let p = cov.positions_world();
    assert!((p[0].x + p[1].x - 1.0).abs() < 1e-12, "{p:?}");
}

/// A leader driving through a follower's place: the follower steps aside (it carries all the
/// responsibility), and the leader–follower clearance never drops below the margin.
#[test]
fn a_follower_gets_out_of_a_leaders_way() {
    let (r, r_l, margin_m) = (0.05, 0.1, 0.02);
    let mut cov = coverage(vec![Vec2::new(0.0, 0.01)], r, 1.0, &barrier(margin_m, 0.5));
    let world = World::new(herd_core::Aabb2::new(Vec2::new(-9.0, -9.0), Vec2::new(9.0, 9.0)), vec![]).unwrap();
    let v_l = [Vec2::new(0.5, 0.0)];
    let mut x_l = [Vec2::new(-1.0, 0.0)];
    for _ in 0..1000 {
        let bodies = LeaderBodies { positions_world: &x_l, velocities_world: &v_l, radius_m: r_l };
        let rep = cov.advance_among(DT_S, &world, bodies).unwrap();
        x_l[0] += v_l[0] * DT_S;
        assert_eq!(rep.infeasible, 0);
        let c = (cov.positions_world()[0] - x_l[0]).norm() - r - r_l;
        assert!(c >= margin_m - 1e-9, "{c}");
        assert!((rep.pair_clearance.leaders_m - c).abs() < 1e-12);
    }
    assert!(x_l[0].x > 1.4, "the leader passed");
}

/// A follower squeezed between two leaders closing in on it from both sides has no safe
/// velocity: the QP is infeasible, counted, and the command is zero (finite).
#[test]
fn a_squeezed_follower_brakes_and_is_counted() {
    let mut cov = coverage(vec![Vec2::new(0.0, 0.0)], 0.05, 1.0, &barrier(0.0, 1.0));
    let world = World::new(herd_core::Aabb2::new(Vec2::new(-9.0, -9.0), Vec2::new(9.0, 9.0)), vec![]).unwrap();
    let x_l = [Vec2::new(-0.16, 0.0), Vec2::new(0.16, 0.0), Vec2::new(0.0, 0.16), Vec2::new(0.0, -0.16)];
    let v_l = [Vec2::new(5.0, 0.0), Vec2::new(-5.0, 0.0), Vec2::new(0.0, -5.0), Vec2::new(0.0, 5.0)];
    cov.set_commands(&[Vec2::new(0.3, 0.2)]).unwrap();
    let rep = cov
        .advance_among(DT_S, &world, LeaderBodies { positions_world: &x_l, velocities_world: &v_l, radius_m: 0.1 })
        .unwrap();
    assert_eq!((rep.infeasible, rep.safety_active), (1, 1));
    assert_eq!(cov.applied_velocities_world()[0], Vec2::zeros());
}

/// With N above the parallel threshold the filtered velocities are the same bit for bit on 1
/// and 2 threads.
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let n = herd_followers::PARALLEL_MIN_GENERATORS + 500;
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let positions = crowd_fast(&mut rng, n, 0.01, 3.0);
    let commands: Vec<Vec2> =
        (0..n).map(|_| Vec2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))).collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut cov = coverage(positions.clone(), 0.01, 1.0, &barrier(0.005, 0.5));
            cov.set_commands(&commands).unwrap();
            let world = World::new(herd_core::Aabb2::new(Vec2::new(-9.0, -9.0), Vec2::new(9.0, 9.0)), vec![]).unwrap();
            let mut reports = Vec::new();
            for _ in 0..5 {
                reports.push(cov.advance(DT_S, &world).unwrap());
            }
            (cov.positions_world().to_vec(), reports)
        })
    };
    let (a, ra) = run(1);
    let (b, rb) = run(2);
    assert_eq!(a, b);
    assert_eq!(ra, rb);
    assert!(ra[0].safety_active > 0, "the filter worked: {:?}", ra[0]);
}

/// `n` centres at least `2 r` apart, in a grid with jitter (fast for large n).
fn crowd_fast(rng: &mut ChaCha8Rng, n: usize, r: f64, side: f64) -> Vec<Vec2> {
    let k = (n as f64).sqrt().ceil() as usize;
    let pitch = side / k as f64;
    assert!(pitch > 2.0 * r);
    let jitter = (pitch - 2.0 * r) / 2.0 * 0.99;
    (0..n)
        .map(|i| {
            let (x, y) = ((i % k) as f64, (i / k) as f64);
            Vec2::new(x * pitch + rng.random_range(-jitter..jitter), y * pitch + rng.random_range(-jitter..jitter))
        })
        .collect()
}

/// Initial placement with a radius: random and grid keep bodies apart; too many is an error
/// naming `count`; an overlapping explicit list names `positions`; radius 0 is the old
/// placement bit for bit.
#[test]
fn placement_keeps_bodies_apart_or_says_why_not() {
    let domain = rest_domain(6, Vec2::new(0.0, 0.0), 0.4, 1.0);
    let r = 0.03;
    for init in [InitKind::RandomInDomain, InitKind::Grid] {
        let cfg = FollowersConfig { count: 200, radius_m: r, init, ..FollowersConfig::default() };
        let mut cov = Coverage::new(&cfg, &domain, &mut seeded_stream(3, Stream::FollowerInit)).unwrap();
        let (ff, _) = brute_clearance(cov.positions_world(), r, &[], 0.0);
        assert!(ff >= 0.0, "{init:?}: {ff}");
        assert_eq!(cov.pair_clearance(&[], 0.0).followers_m, ff);
    }
    // 2 m² of domain: disks of 0.1 m hold at most ~ (2 + 6·0.1 + 0.03)·0.9069/0.0314 ≈ 76.
    let cfg = FollowersConfig { count: 500, radius_m: 0.1, ..FollowersConfig::default() };
    let e = Coverage::new(&cfg, &domain, &mut seeded_stream(3, Stream::FollowerInit)).unwrap_err();
    let FollowerError::Config(k) = e else { panic!("{e}") };
    assert_eq!(k.key, "count");
    assert!(k.message.contains("500 followers of radius_m = 0.1 m do not fit"), "{k}");
    let grid = FollowersConfig { count: 60, radius_m: 0.1, init: InitKind::Grid, ..FollowersConfig::default() };
    let FollowerError::Config(k) =
        Coverage::new(&grid, &domain, &mut seeded_stream(3, Stream::FollowerInit)).unwrap_err()
    else {
        panic!()
    };
    assert_eq!(k.key, "count");
    assert!(k.message.contains("closer than 2 radius_m = 0.2 m"), "{k}");
    let explicit = FollowersConfig {
        count: 2,
        radius_m: 0.1,
        init: InitKind::Explicit,
        positions: Some(vec![[0.0, 0.0], [0.15, 0.0]]),
        ..FollowersConfig::default()
    };
    let FollowerError::Config(k) =
        Coverage::new(&explicit, &domain, &mut seeded_stream(3, Stream::FollowerInit)).unwrap_err()
    else {
        panic!()
    };
    assert_eq!(k.key, "positions");
    // radius 0: exactly the placement before the key existed (same draws, same maps).
    let a = Coverage::new(&FollowersConfig::default(), &domain, &mut seeded_stream(3, Stream::FollowerInit)).unwrap();
    let mut rng = seeded_stream(3, Stream::FollowerInit);
    let rect_w = 2.0;
    let first = Vec2::new(rng.random::<f64>() * rect_w, rng.random::<f64>());
    let b = Coverage::from_world_positions(&FollowersConfig::default(), &domain, a.positions_world().to_vec()).unwrap();
    assert_eq!(a.positions_world(), b.positions_world());
    assert!((a.locations()[0].p_virtual - first).norm() < 1e-9, "{:?} vs {first}", a.locations()[0].p_virtual);
}

/// `radius_m` and `[safety]` are validated with their keys.
#[test]
fn bad_radius_and_safety_values_are_named() {
    let domain = rest_domain(6, Vec2::new(0.0, 0.0), 0.0, 1.0);
    for (r, text) in [(-0.1, "must be >= 0"), (f64::NAN, "finite"), (0.96, "must be below sensing_range_m")] {
        let cfg = FollowersConfig { radius_m: r, ..FollowersConfig::default() };
        let e = cfg.validate().unwrap_err();
        assert_eq!(e.key, "radius_m");
        assert!(e.message.contains(text), "{e}");
    }
    let mut cov =
        Coverage::new(&FollowersConfig::default(), &domain, &mut seeded_stream(1, Stream::FollowerInit)).unwrap();
    let e = cov.set_safety(&SafetyConfig { gamma: 2.0, ..barrier(0.01, 0.5) }).unwrap_err();
    assert!(matches!(&e, FollowerError::Safety(k) if k.key == "gamma"), "{e}");
    assert!(e.to_string().starts_with("invalid [safety] configuration: key `gamma`"), "{e}");
    let world = World::new(herd_core::Aabb2::new(Vec2::new(-9.0, -9.0), Vec2::new(9.0, 9.0)), vec![]).unwrap();
    let bad = LeaderBodies { positions_world: &[Vec2::zeros()], velocities_world: &[], radius_m: 0.1 };
    assert!(matches!(cov.advance_among(DT_S, &world, bad), Err(FollowerError::VelocityCount { .. })));
    let bad = LeaderBodies { positions_world: &[Vec2::zeros()], velocities_world: &[Vec2::zeros()], radius_m: -1.0 };
    assert!(matches!(cov.advance_among(DT_S, &world, bad), Err(FollowerError::BadLeaderRadius(_))));
}

/// `safety.mode = "none"` and `radius_m = 0` leave every step exactly as before: same
/// velocities as `advance`, bit for bit, and the report's new fields empty.
#[test]
fn mode_none_changes_nothing() {
    let domain = rest_domain(6, Vec2::new(0.0, 0.0), 0.0, 1.0);
    let world = world_with(vec![ObstacleShape::Circle { center: Vec2::new(0.5, 0.0), radius: 0.2 }]);
    let cfg = FollowersConfig::default();
    let mut a = Coverage::new(&cfg, &domain, &mut seeded_stream(1, Stream::FollowerInit)).unwrap();
    let mut b = Coverage::new(&cfg, &domain, &mut seeded_stream(1, Stream::FollowerInit)).unwrap();
    b.set_safety(&SafetyConfig::default()).unwrap();
    let x = [Vec2::new(0.4, 0.1)];
    let leaders = LeaderBodies { positions_world: &x, velocities_world: &[Vec2::zeros()], radius_m: 0.3 };
    for _ in 0..50 {
        a.update(&domain).unwrap();
        b.update(&domain).unwrap();
        let ra = a.advance(DT_S, &world).unwrap();
        let rb = b.advance_among(DT_S, &world, leaders).unwrap();
        assert_eq!(ra, rb);
        assert_eq!((rb.safety_active, rb.infeasible), (0, 0));
        assert_eq!(a.positions_world(), b.positions_world());
    }
}
