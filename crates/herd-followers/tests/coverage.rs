//! The controller: convergence in a static rectangle, moving domains, recording calls.
mod common;

use common::{Motion, moving_domain, open_world, rest_domain};
use herd_core::Vec2;
use herd_core::rng::{Stream, seeded_stream};
use herd_followers::{Coverage, FollowersConfig, InitKind, TransformKind};

fn cfg(law: &str, count: usize) -> FollowersConfig {
    FollowersConfig { law: law.into(), count, max_speed_mps: f64::INFINITY, ..FollowersConfig::default() }
}

/// Runs `seconds` with coverage updates every `period` and Euler steps of `dt`.
fn run_static(cov: &mut Coverage, d: &common::OwnedDomain, seconds: f64, dt: f64) -> Vec<f64> {
    let steps = (seconds / dt).round() as usize;
    let mut e = Vec::with_capacity(steps + 1);
    for _ in 0..steps {
        e.push(cov.update(d).unwrap().metrics.e_c);
        cov.advance(dt, open_world()).unwrap();
    }
    e.push(cov.evaluate(d).unwrap().e_c);
    e
}

#[test]
fn lloyd_tvd_d1_and_tvd_c_drive_e_c_towards_zero_in_a_static_rectangle() {
    // Rotated, translated rest ladder (T is a rigid motion): Q̃ = [0, 4] × [0, 1].
    let d = rest_domain(10, Vec2::new(5.0, -2.0), 0.7, 1.0);
    // tolerance: after 10 s (K = 2) E_c is below 10 % (Lloyd) / 3 % (TVD-D1) of its initial
    // value (both have slow shear modes in the 4 × 1 rectangle), and it never rises by more
    // than 1 % of E_c(0) over one update period. TVD-C from random states: see
    // `tvd_c_decays_like_exp_minus_k_t`.
    for (law, fraction) in [("lloyd", 0.10), ("tvd-d1", 0.03)] {
        for seed in [21, 22, 23] {
            let mut rng = seeded_stream(seed, Stream::FollowerInit);
            let mut cov = Coverage::new(&cfg(law, 20), &d, &mut rng).unwrap();
            let e = run_static(&mut cov, &d, 10.0, 0.005);
            let (e0, e_end) = (e[0], *e.last().unwrap());
            assert!(e_end < fraction * e0, "{law:?} seed {seed}: E_c {e0} -> {e_end}");
            let worst_rise = e.windows(2).map(|w| w[1] - w[0]).fold(f64::NEG_INFINITY, f64::max);
            assert!(worst_rise < 0.01 * e0, "{law:?} seed {seed}: E_c rose by {worst_rise}");
            assert_eq!(cov.last_report().metrics.outside, 0);
        }
    }
}

#[test]
fn tvd_c_decays_like_exp_minus_k_t() {
    let d = rest_domain(10, Vec2::new(0.0, 0.0), 0.0, 1.0);
    let k = 2.0;
    let dt: f64 = 1e-3;
    let mut checked = 0;
    for seed in 0..6 {
        // Start from a well-mixed state (6 s of TVD-D1), as the MATH.md §9 reference does
        // ("well conditioned"): from raw random states I − J often passes near singularity.
        let mut rng = seeded_stream(100 + seed, Stream::FollowerInit);
        let mut warm = Coverage::new(&cfg("tvd-d1", 20), &d, &mut rng).unwrap();
        run_static(&mut warm, &d, 6.0, 0.005);
        let c = FollowersConfig { gain: k, ..cfg("tvd-c", 20) };
        let mut cov = Coverage::from_world_positions(&c, &d, warm.positions_world().to_vec()).unwrap();
        let mut fell_back = false;
        let steps = (1.0 / dt).round() as usize;
        let mut e0 = 0.0;
        for s in 0..steps {
            let r = *cov.update(&d).unwrap();
            fell_back |= r.law.fell_back;
            if s == 0 {
                e0 = r.metrics.e_c;
            }
            cov.advance(dt, open_world()).unwrap();
        }
        let e1 = cov.evaluate(&d).unwrap().e_c;
        if fell_back {
            // The safeguard fired: near a singular I − J the decay is not exponential (see
            // the README); only well-conditioned runs are compared with e^(−Kt).
            continue;
        }
        let ratio = e1 / e0;
        // Explicit Euler with ZOH dt: exact discrete decay (1 − K dt)^(1/dt) = 0.13506 vs
        // e^(−K) = 0.13534. tolerance: |ratio / (1 − K dt)^(1/dt) − 1| < 1e-3.
        let expected = (1.0 - k * dt).powf(1.0 / dt);
        assert!((ratio / expected - 1.0).abs() < 1e-3, "seed {seed}: e(1)/e(0) = {ratio}, expected {expected}");
        assert!((ratio / (-k).exp() - 1.0).abs() < 5e-3);
        checked += 1;
    }
    assert!(checked >= 3, "too few well-conditioned runs ({checked})");
}

#[test]
fn moving_domain_followers_stay_inside_and_converge() {
    for (transform, law) in [
        (TransformKind::Perspective, "tvd-d1"),
        (TransformKind::Perspective, "tvd-c"),
        (TransformKind::Bilinear, "tvd-d1"),
        (TransformKind::Perspective, "lloyd"),
    ] {
        // Rigid motion first, then rigid + deformation.
        for motion in [
            Motion { omega: 0.3, velocity: Vec2::new(1.0, 0.4), deform: 0.0, freq: 0.0 },
            Motion { omega: 0.2, velocity: Vec2::new(0.8, -0.3), deform: 0.08, freq: 1.5 },
        ] {
            let mut rng = seeded_stream(31, Stream::FollowerInit);
            let c = FollowersConfig { transform, ..cfg(law, 20) };
            // TVD-C starts after 3 s of TVD-D1 (from random states it can stall at a
            // singular I − J, see the crate README).
            let first = if law == "tvd-c" { "tvd-d1" } else { law };
            let mut cov = Coverage::new(
                &FollowersConfig { law: first.into(), ..c.clone() },
                &moving_domain(10, motion, 0.0),
                &mut rng,
            )
            .unwrap();
            let (dt, period, t_end) = (0.001, 5, 6.0);
            let steps = (t_end / dt) as usize;
            let e0 = cov.evaluate(&moving_domain(10, motion, 0.0)).unwrap().e_c;
            let mut max_outside = 0;
            for k in 0..steps {
                let d = moving_domain(10, motion, k as f64 * dt);
                if k == steps / 2 && law == "tvd-c" {
                    cov = Coverage::from_world_positions(&c, &d, cov.positions_world().to_vec()).unwrap();
                }
                if k % period == 0 {
                    let r = cov.update(&d).unwrap();
                    max_outside = max_outside.max(r.metrics.outside);
                }
                cov.advance(dt, open_world()).unwrap();
            }
            let d_end = moving_domain(10, motion, t_end);
            let m = *cov.evaluate(&d_end).unwrap();
            // tolerance: nobody leaves S(t); after 6 s E_c is below 3 % (10 % for Lloyd) of
            // its start value
            let fraction = if law == "lloyd" { 0.1 } else { 0.03 };
            assert_eq!(max_outside, 0, "{transform:?} {law:?} {motion:?}");
            assert_eq!(m.outside, 0);
            assert!(m.e_c < fraction * e0, "{transform:?} {law:?} {motion:?}: E_c {e0} -> {}", m.e_c);
        }
    }
}

#[test]
fn recording_calls_change_neither_commands_nor_trajectories() {
    let motion = Motion { omega: 0.2, velocity: Vec2::new(0.8, -0.3), deform: 0.08, freq: 1.5 };
    let c = cfg("tvd-d1", 30);
    let mut a =
        Coverage::new(&c, &moving_domain(10, motion, 0.0), &mut seeded_stream(5, Stream::FollowerInit)).unwrap();
    let mut b =
        Coverage::new(&c, &moving_domain(10, motion, 0.0), &mut seeded_stream(5, Stream::FollowerInit)).unwrap();
    for k in 0..400 {
        let d = moving_domain(10, motion, k as f64 * 0.001);
        if k % 5 == 0 {
            a.update(&d).unwrap();
            b.update(&d).unwrap();
        }
        let v = b.velocities_world().to_vec();
        let locs = b.locate_all(&d).unwrap().to_vec();
        assert!(locs.iter().all(|l| l.mesh >= 1 && l.mesh <= 4));
        let m = *b.evaluate(&d).unwrap();
        assert!(m.e_c.is_finite());
        let cell_area: f64 = (0..30).map(|i| shoelace(b.cell_virtual(i))).sum();
        // tolerance: recorded cells partition Q̃ to 1e-12 relative
        assert!((cell_area - 4.0).abs() < 4e-12);
        assert_eq!(b.velocities_world(), &v[..]);
        a.advance(0.001, open_world()).unwrap();
        b.advance(0.001, open_world()).unwrap();
    }
    // bit-for-bit identical
    assert_eq!(a.positions_world(), b.positions_world());
}

fn shoelace(p: &[Vec2]) -> f64 {
    (0..p.len()).map(|k| p[k].x * p[(k + 1) % p.len()].y - p[(k + 1) % p.len()].x * p[k].y).sum::<f64>() * 0.5
}

#[test]
fn followers_outside_are_counted_and_brought_back() {
    let d = rest_domain(10, Vec2::new(0.0, 0.0), 0.0, 1.0);
    // Head centre at the origin, heading +x: the body spans x ∈ [−4, 0], y ∈ [−0.5, 0.5].
    let mut pts: Vec<Vec2> = common::grid_points(10, 4.0, 1.0).map(|p| Vec2::new(-p.x, 0.5 - p.y)).collect();
    pts.push(Vec2::new(-1.5, 1.2)); // beside the left rail
    pts.push(Vec2::new(0.6, 0.1)); // ahead of the head
    let c = FollowersConfig { max_speed_mps: 3.0, ..cfg("tvd-d1", 12) };
    let mut cov = Coverage::from_world_positions(&c, &d, pts).unwrap();
    let r = *cov.update(&d).unwrap();
    assert_eq!(r.metrics.outside, 2);
    let locs = cov.locate_all(&d).unwrap();
    assert_eq!(locs[10].mesh, 0);
    assert_eq!(locs[11].mesh, 0);
    assert_eq!(locs[11].map_mesh, 1);
    for _ in 0..2000 {
        cov.update(&d).unwrap();
        cov.advance(0.001, open_world()).unwrap();
    }
    let m = *cov.evaluate(&d).unwrap();
    assert_eq!(m.outside, 0, "followers return into S");
    assert!(cov.velocities_world().iter().all(|v| v.norm() <= 3.0 + 1e-12), "speed limit");
}

#[test]
fn explicit_grid_and_random_init_place_followers_inside() {
    let d = rest_domain(10, Vec2::new(2.0, 1.0), 1.0, 1.5);
    for init in [InitKind::RandomInDomain, InitKind::Grid] {
        let c = FollowersConfig { init, ..cfg("tvd-d1", 50) };
        let mut cov = Coverage::new(&c, &d, &mut seeded_stream(1, Stream::FollowerInit)).unwrap();
        let locs = cov.locate_all(&d).unwrap();
        assert!(locs.iter().all(|l| l.mesh >= 1), "{init:?}");
        let r = cov.update(&d).unwrap();
        assert_eq!(r.metrics.outside, 0);
    }
    let c = FollowersConfig {
        init: InitKind::Explicit,
        count: 2,
        positions: Some(vec![[1.0, 1.0], [0.5, 0.8]]),
        ..FollowersConfig::default()
    };
    let cov = Coverage::new(&c, &d, &mut seeded_stream(1, Stream::FollowerInit)).unwrap();
    assert_eq!(cov.positions_world()[1], Vec2::new(0.5, 0.8));
    // errors are values
    let bad = FollowersConfig { count: 3, ..c };
    assert!(Coverage::new(&bad, &d, &mut seeded_stream(1, Stream::FollowerInit)).is_err());
    let mut cov = Coverage::new(&FollowersConfig::default(), &d, &mut seeded_stream(1, Stream::FollowerInit)).unwrap();
    assert!(cov.advance(f64::NAN, open_world()).is_err());
    let mut broken = d.clone();
    broken.positions[3].x = f64::NAN;
    assert!(cov.update(&broken).is_err());
    broken.positions.truncate(3);
    broken.velocities.truncate(3);
    assert!(cov.update(&broken).is_err());
}

#[test]
fn coincident_followers_separate() {
    let d = rest_domain(6, Vec2::new(0.0, 0.0), 0.0, 1.0);
    let pts = vec![Vec2::new(-1.0, 0.0); 8];
    let mut cov = Coverage::from_world_positions(&cfg("tvd-d1", 8), &d, pts).unwrap();
    for _ in 0..3000 {
        cov.update(&d).unwrap();
        cov.advance(0.002, open_world()).unwrap();
    }
    let p = cov.positions_world();
    let min_d = (0..8)
        .flat_map(|i| (0..i).map(move |j| (i, j)))
        .map(|(i, j)| (p[i] - p[j]).norm())
        .fold(f64::INFINITY, f64::min);
    assert!(min_d > 0.1, "followers spread out, min distance {min_d}");
}

#[test]
fn a_single_follower_goes_to_the_centre_of_q() {
    let d = rest_domain(6, Vec2::new(1.0, 2.0), 0.4, 1.0);
    let mut cov =
        Coverage::from_world_positions(&cfg("tvd-d1", 1), &d, vec![d.positions[0] * 0.9 + d.positions[5] * 0.1])
            .unwrap();
    for _ in 0..2000 {
        cov.update(&d).unwrap();
        cov.advance(0.005, open_world()).unwrap();
    }
    let l = cov.locate_all(&d).unwrap()[0];
    // tolerance: 1e-6 m from the centroid (1, 0.5) of Q̃ = [0, 2] × [0, 1]
    assert!((l.p_virtual - Vec2::new(1.0, 0.5)).norm() < 1e-6, "{l:?}");
}

#[test]
fn the_crate_depends_on_herd_core_only() {
    let manifest = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml")).unwrap();
    for forbidden in ["herd-leaders", "herd-planner", "herd-sim", "herd-render"] {
        assert!(!manifest.contains(forbidden), "herd-followers must not depend on {forbidden}");
    }
    assert!(manifest.contains("herd-core.workspace = true"));
}

#[test]
fn large_n_results_do_not_depend_on_the_number_of_threads() {
    // Above PARALLEL_MIN_GENERATORS the step runs on the rayon pool in fixed chunks; one and
    // two threads must give bit-identical commands, positions and metrics.
    let motion = Motion { omega: 0.2, velocity: Vec2::new(0.8, -0.3), deform: 0.05, freq: 1.5 };
    let count = herd_followers::PARALLEL_MIN_GENERATORS + 1500;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut rng = seeded_stream(9, Stream::FollowerInit);
            let mut cov = Coverage::new(&cfg("tvd-d1", count), &moving_domain(10, motion, 0.0), &mut rng).unwrap();
            let mut e_c = Vec::new();
            for k in 0..6 {
                let d = moving_domain(10, motion, k as f64 * 0.005);
                e_c.push(cov.update(&d).unwrap().metrics.e_c.to_bits());
                cov.advance(0.005, open_world()).unwrap();
            }
            let bits = |v: &[Vec2]| v.iter().flat_map(|p| [p.x.to_bits(), p.y.to_bits()]).collect::<Vec<u64>>();
            (e_c, bits(cov.positions_world()), bits(cov.velocities_world()))
        })
    };
    assert!(run(1) == run(2), "one and two threads differ");
}
