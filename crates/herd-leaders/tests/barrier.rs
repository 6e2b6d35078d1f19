//! The safety filter (MATH.md §2.6a, `src/barrier.rs`): after the filter and the position
//! update no leader is closer than d_min to any convex obstacle if it was not before, whatever
//! its velocity; a leader that starts closer (or inside) is pushed out, never further in; a
//! narrow gate that drives leaders into obstacles with `"capped"` is passed at ≥ d_min with
//! `"barrier"`; and where the filter never acts, `"barrier"` and `"capped"` agree bit for bit.

mod common;
use common::*;
use herd_core::{Aabb2, Obstacle, ObstacleShape, Vec2, World};
use herd_leaders::barrier::filter_velocity;
use herd_leaders::forces::sense_obstacles;
use herd_leaders::{IntegratorKind, LeaderError, LeaderNetwork, LeadersConfig, ObstacleResponse};
use proptest::prelude::*;

/// One random obstacle in the 10 m box around the origin: convex, or a star-shaped
/// non-convex polygon (split into convex pieces by `herd_core`).
fn obstacle() -> impl Strategy<Value = Obstacle> {
    let centre = (-4.0f64..4.0, -4.0f64..4.0);
    prop_oneof![
        (centre.clone(), 0.05f64..2.0)
            .prop_map(|((x, y), radius)| { Obstacle::new(ObstacleShape::Circle { center: v(x, y), radius }).unwrap() }),
        (centre.clone(), 0.05f64..2.0, 0.05f64..2.0, -3.2f64..3.2).prop_map(|((x, y), hx, hy, rotation_rad)| {
            Obstacle::new(ObstacleShape::Rectangle { center: v(x, y), half_extents: v(hx, hy), rotation_rad }).unwrap()
        }),
        // A polygon: 3 to 8 points on an ellipse, at increasing angles at least 0.2 rad apart.
        (centre.clone(), 0.1f64..2.0, 0.1f64..2.0, proptest::collection::vec(0.2f64..1.5, 3..9)).prop_map(
            |((x, y), a, b, gaps)| {
                let total: f64 = gaps.iter().sum();
                let scale = std::f64::consts::TAU / total.max(std::f64::consts::TAU);
                let mut angle = 0.0;
                let points: Vec<Vec2> = gaps
                    .iter()
                    .map(|g| {
                        angle += g * scale;
                        v(x + a * angle.cos(), y + b * angle.sin())
                    })
                    .collect();
                Obstacle::new(ObstacleShape::Polygon { points })
                    .unwrap_or_else(|_| Obstacle::new(ObstacleShape::Circle { center: v(x, y), radius: a }).unwrap())
            },
        ),
        (centre, 0.4f64..2.0, proptest::collection::vec(0.25f64..1.0, 5..13)).prop_map(|((x, y), r, radii)| {
            let k = radii.len() as f64;
            let points: Vec<Vec2> = radii
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    let a = i as f64 * std::f64::consts::TAU / k;
                    v(x + r * f * a.cos(), y + r * f * a.sin())
                })
                .collect();
            Obstacle::new(ObstacleShape::Polygon { points }).unwrap()
        }),
    ]
}

fn world_of(obstacles: Vec<Obstacle>) -> World {
    World::new(Aabb2::new(v(-10.0, -10.0), v(10.0, 10.0)), obstacles).unwrap()
}

/// The filter as a step uses it: nearest distance from the leader's own sensor, then
/// `x' = x + h v'`.
fn filtered_step(x: Vec2, vel: Vec2, h: f64, world: &World, p: &LeadersConfig) -> Vec2 {
    let nearest = sense_obstacles(x, world, p).min_distance_m;
    let safe = filter_velocity(x, vel, nearest, h, world, p).unwrap_or(vel);
    x + h * safe
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2048))]

    /// The convexity argument: `sd(x + h v') ≥ (1 − αh) sd(x) + αh d_min` for each obstacle,
    /// so a leader at d ≥ d_min stays at ≥ d_min, for velocities up to 10⁸ m/s, any
    /// `αh ≤ 1`, and obstacles beyond the sensing range (the horizon cap).
    #[test]
    fn barrier_keeps_min_clearance_for_any_velocity(
        obstacles in proptest::collection::vec(obstacle(), 1..5),
        (px, py) in (-5.0f64..5.0, -5.0f64..5.0),
        // Unfiltered step lengths h‖v‖ up to 1 km (speeds up to 10⁸ m/s).
        (step_m, direction) in (prop_oneof![0.0f64..0.1, 0.0f64..10.0, 0.0f64..1e3], -3.2f64..3.2),
        min_clearance_m in 0.0f64..0.19,
        barrier_rate in 0.5f64..1000.0,
        rate_dt in 0.01f64..=1.0,
    ) {
        let p = LeadersConfig { min_clearance_m, barrier_rate, ..Default::default() };
        p.validate().unwrap();
        let world = world_of(obstacles);
        let x = v(px, py);
        let d = world.distance(x);
        prop_assume!(d >= min_clearance_m);
        let h = rate_dt / barrier_rate;
        let vel = step_m / h * v(direction.cos(), direction.sin());
        let x_next = filtered_step(x, vel, h, &world, &p);
        let d_next = world.distance(x_next);
        prop_assert!(d_next >= min_clearance_m - 1e-12, "d {d} → {d_next} (d_min {min_clearance_m})");
        // And per convex part (a non-convex polygon's pieces each, MATH.md §10.8), the
        // convex-combination bound of the proof.
        for o in world.obstacles().iter().flat_map(|o| o.convex_parts()).map(|s| Obstacle::new(s.clone()).unwrap()) {
            let (sd, sd_next) = (o.contact(x, 0).signed_distance(x), o.contact(x_next, 0).signed_distance(x_next));
            if sd < p.sensing_range_m {
                let bound = (1.0 - rate_dt) * sd + rate_dt * min_clearance_m;
                prop_assert!(sd_next >= bound.min(sd) - 1e-12, "{sd} → {sd_next}, bound {bound}");
            }
        }
    }

    /// A moving obstacle (translating by h·v_o over the step, MATH.md §10.7): the condition on
    /// the relative velocity, (v − v_o)·n ≥ −α (d − d_min), keeps a leader at d ≥ d_min from
    /// the obstacle where it is at the step's end, for obstacle speeds up to the horizon.
    #[test]
    fn barrier_keeps_min_clearance_from_a_moving_obstacle(
        obstacle in obstacle(),
        (px, py) in (-5.0f64..5.0, -5.0f64..5.0),
        (step_m, direction) in (prop_oneof![0.0f64..0.1, 0.0f64..10.0], -3.2f64..3.2),
        (obstacle_fraction, obstacle_direction) in (0.0f64..0.3, -3.2f64..3.2),
        min_clearance_m in 0.0f64..0.19,
        barrier_rate in 0.5f64..1000.0,
        rate_dt in 0.01f64..=1.0,
    ) {
        let p = LeadersConfig { min_clearance_m, barrier_rate, ..Default::default() };
        let h = rate_dt / barrier_rate;
        let reach_mps = (p.sensing_range_m - min_clearance_m) / h;
        let v_o = obstacle_fraction * reach_mps * v(obstacle_direction.cos(), obstacle_direction.sin());
        let moving = obstacle.clone().with_velocity(v_o).unwrap();
        let world = world_of(vec![moving.clone()]);
        let x = v(px, py);
        let d = world.distance(x);
        prop_assume!(d >= min_clearance_m);
        let vel = step_m / h * v(direction.cos(), direction.sin());
        let x_next = filtered_step(x, vel, h, &world, &p);
        let moved = moving.translated(h * v_o).unwrap();
        let d_next = moved.distance(x_next);
        prop_assert!(d_next >= min_clearance_m - 1e-9 * (1.0 + h * v_o.norm()), "d {d} → {d_next} (d_min {min_clearance_m}, v_o {v_o:?})");
    }

    /// A leader closer than d_min, or inside an obstacle, never goes further in: the signed
    /// distance to the nearest obstacle does not decrease (it grows towards d_min).
    #[test]
    fn barrier_never_pushes_a_close_leader_further_in(
        obstacles in proptest::collection::vec(obstacle(), 1..4),
        pick in 0usize..4,
        (u, w) in (-1.0f64..1.0, -1.0f64..1.0),
        (speed, direction) in (0.0f64..1e4, -3.2f64..3.2),
    ) {
        let p = LeadersConfig::default();
        let world = world_of(obstacles);
        // A point in the chosen obstacle's bounding box (mostly inside it or close).
        let o = &world.obstacles()[pick % world.obstacles().len()];
        let b = o.aabb();
        let x = 0.5 * (b.min + b.max) + v(u, w).component_mul(&(0.5 * b.extents()));
        let sd = world.signed_distance(x);
        prop_assume!(sd < p.min_clearance_m);
        let vel = speed * v(direction.cos(), direction.sin());
        let x_next = filtered_step(x, vel, 1e-3, &world, &p);
        let sd_next = world.signed_distance(x_next);
        prop_assert!(sd_next >= sd - 1e-12, "signed distance {sd} → {sd_next}");
    }
}

#[test]
fn barrier_pushes_a_leader_out_of_an_obstacle() {
    // A 4-leader ladder at rest, head heading +x; leader 1 (right, y = −0.5) starts 0.1 m
    // deep in a disk below it. The filter requires v·n ≥ α (d_min − sd) > 0: the signed
    // distance grows every step while below d_min and passes it within a second; beyond, it
    // may shrink again (the springs pull back) but never below d_min.
    let cfg = LeadersConfig { count: 4, ..Default::default() };
    let x = [v(0.0, -0.5), v(0.0, 0.5), v(-1.0, -0.5), v(-1.0, 0.5)];
    let world = World::new(bounds(), vec![circle(0.0, -0.9, 0.5)]).unwrap();
    let mut net = LeaderNetwork::from_state(&cfg, &x, &[Vec2::zeros(); 4]).unwrap();
    let reference = still_reference(v(0.0, 0.0), v(1.0, 0.0));
    let mut sd = world.signed_distance(net.positions()[0]);
    assert!((sd + 0.1).abs() < 1e-12, "{sd}");
    for _ in 0..1000 {
        net.step(&reference, &world, 1e-3).unwrap();
        let next = world.signed_distance(net.positions()[0]);
        assert!(next >= sd.min(cfg.min_clearance_m) - 1e-12, "{sd} → {next}");
        sd = next;
    }
    assert!(sd >= cfg.min_clearance_m - 1e-9, "{sd}");
    assert!(net.monitor().barrier_activations() > 0);
}

struct Gate {
    min_distance_m: f64,
    activations: u64,
    clearance_violation_steps: u64,
    crossing_steps: u64,
    first_crossing_edge: Option<usize>,
    tail_x: f64,
}

/// The issue-11 gate: two r = 0.6 m disks with a 0.5 m gap (±0.85 m off the path), far
/// narrower than the 1 m ladder, default sensing. Checks the monitor's springs-crossing
/// count against a brute-force `World::segment_distance` over every spring at every step.
fn narrow_gate(obstacle_response: ObstacleResponse, integrator: IntegratorKind) -> Gate {
    let cfg = LeadersConfig { obstacle_response, integrator, ..Default::default() };
    let world = gate_world(8.0, 0.85);
    let traj = straight(20.0);
    let mut net = network_on(&cfg, &traj);
    let dt = 1e-3;
    let mut min_d = f64::INFINITY;
    for i in 0..((traj.duration_s() + 3.0) / dt) as usize {
        net.step(&traj.sample(i as f64 * dt), &world, dt).unwrap();
        for x in net.positions() {
            min_d = min_d.min(world.distance(*x));
        }
        let x = net.positions();
        let brute = net.ladder().edges().iter().filter(|e| world.segment_distance(x[e.a], x[e.b]) <= 0.0).count();
        assert_eq!(net.monitor().springs_crossing(), brute, "step {i}");
    }
    let m = net.monitor();
    assert!((m.min_obstacle_distance_seen_m() - min_d).abs() < 1e-12);
    let g = Gate {
        min_distance_m: min_d,
        activations: m.barrier_activations(),
        clearance_violation_steps: m.min_clearance_violation_steps(),
        crossing_steps: m.spring_crossing_steps(),
        first_crossing_edge: m.first_crossing_edge(),
        tail_x: net.positions().iter().map(|x| x.x).fold(f64::INFINITY, f64::min),
    };
    eprintln!(
        "{obstacle_response:?} {integrator:?}: min distance {:.4} m, filter activations {}, steps below d_min {}, \
         steps with a spring crossing {}, first crossing edge {:?}, tail x {:.2}",
        g.min_distance_m, g.activations, g.clearance_violation_steps, g.crossing_steps, g.first_crossing_edge, g.tail_x
    );
    g
}

#[test]
fn barrier_holds_min_clearance_in_a_gate_where_capped_sensing_fails() {
    for integrator in [IntegratorKind::SemiImplicitEuler, IntegratorKind::Rk4] {
        let capped = narrow_gate(ObstacleResponse::Capped, integrator);
        // The paper's capped force loses against the tracking push: leaders end up inside.
        assert_eq!(capped.min_distance_m, 0.0, "{integrator:?}");
        assert!(capped.clearance_violation_steps > 0 && capped.activations == 0);
        assert!(capped.crossing_steps > 0 && capped.first_crossing_edge.is_some());
        let barrier = narrow_gate(ObstacleResponse::Barrier, integrator);
        assert!(barrier.min_distance_m >= LeadersConfig::default().min_clearance_m - 1e-12, "{integrator:?}");
        assert_eq!(barrier.clearance_violation_steps, 0);
        assert!(barrier.activations > 0);
    }
}

#[test]
fn barrier_is_bit_identical_to_capped_where_it_never_acts() {
    // MATH.md §7's 1.5 m gate: leaders stay ≥ 0.2 m from the disks, so the filter never acts
    // and the two responses give the same bits (for both integrators).
    for integrator in [IntegratorKind::SemiImplicitEuler, IntegratorKind::Rk4] {
        let world = gate_world(8.0, 1.35);
        let traj = straight(20.0);
        let run = |obstacle_response| {
            let cfg = LeadersConfig { obstacle_response, integrator, ..Default::default() };
            let mut net = network_on(&cfg, &traj);
            for i in 0..15_000 {
                net.step(&traj.sample(i as f64 * 1e-3), &world, 1e-3).unwrap();
            }
            net
        };
        let (barrier, capped) = (run(ObstacleResponse::Barrier), run(ObstacleResponse::Capped));
        assert_eq!(barrier.monitor().barrier_activations(), 0);
        assert_eq!(barrier.positions(), capped.positions());
        assert_eq!(barrier.velocities(), capped.velocities());
        assert_eq!(barrier.monitor().spring_crossing_steps(), 0);
    }
}

#[test]
fn barrier_rate_times_dt_above_one_names_both_keys() {
    let cfg = LeadersConfig { barrier_rate: 100.0, ..Default::default() };
    let net = network_on(&cfg, &straight(10.0));
    net.check_time_step(0.01).unwrap();
    match net.check_time_step(0.02) {
        Err(LeaderError::Config(k)) => {
            assert_eq!(k.key, "barrier_rate");
            assert!(k.message.contains("sim.dt_s") && k.message.contains("100 1/s × 0.02 s = 2"), "{k}");
            assert_eq!(k.within("leaders").key, "leaders.barrier_rate");
        }
        other => panic!("expected a barrier_rate error, got {other:?}"),
    }
    // The step refuses it too, and "capped" has no such condition.
    let mut stepped = network_on(&cfg, &straight(10.0));
    assert!(stepped.step(&straight(10.0).sample(0.0), &empty_world(), 0.02).is_err());
    let capped = LeadersConfig { obstacle_response: ObstacleResponse::Capped, ..cfg };
    network_on(&capped, &straight(10.0)).check_time_step(0.02).unwrap();
}

#[test]
fn monitor_reports_the_first_spring_crossing_an_obstacle() {
    // A 4-leader ladder at rest whose head rung (edge 0, leaders 1–2) straddles a small disk
    // at its middle; nothing else touches it.
    let cfg = LeadersConfig { count: 4, obstacle_response: ObstacleResponse::Capped, ..Default::default() };
    let x = [v(0.0, -0.5), v(0.0, 0.5), v(-1.0, -0.5), v(-1.0, 0.5)];
    let world = World::new(bounds(), vec![circle(0.0, 0.0, 0.1)]).unwrap();
    let mut net = LeaderNetwork::from_state(&cfg, &x, &[Vec2::zeros(); 4]).unwrap();
    assert_eq!(net.monitor().first_crossing_edge(), None);
    net.step(&still_reference(v(0.0, 0.0), v(1.0, 0.0)), &world, 1e-3).unwrap();
    let m = net.monitor();
    assert_eq!(m.springs_crossing(), 1);
    assert_eq!(m.spring_crossing_steps(), 1);
    let e = net.ladder().edges()[m.first_crossing_edge().unwrap()];
    assert_eq!((e.a, e.b), (0, 1));
    assert_eq!(m.first_crossing_step(), Some(1));
    // Moved away from the disk: no crossing now, the run's record stays.
    let far = World::new(bounds(), vec![circle(50.0, 50.0, 0.1)]).unwrap();
    net.step(&still_reference(v(0.0, 0.0), v(1.0, 0.0)), &far, 1e-3).unwrap();
    assert_eq!(net.monitor().springs_crossing(), 0);
    assert_eq!(net.monitor().spring_crossing_steps(), 1);
    assert_eq!(net.monitor().first_crossing_step(), Some(1));
}
