//! The followers' safety filter (issue 11, "no robot inside an obstacle"): the barrier
//! `v·n ≥ −α (d − d_min)` keeps every follower at least `min_clearance_m` from every convex
//! obstacle (and never deeper inside the band), for any command, whenever `α dt ≤ 1`.
mod common;

use common::{open_world, rest_domain, world_with};
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{Obstacle, ObstacleShape, Vec2, World};
use herd_followers::{Barrier, Coverage, FollowerError, FollowersConfig, InitKind, check_time_step};
use proptest::prelude::*;

/// The signed distance of `p` to every obstacle of `world` (negative inside).
/// The signed distance to every convex part of every obstacle (a non-convex polygon's pieces
/// each: the guarantee is per part, and from outside the polygon it is the polygon's, since
/// its distance is the least of its pieces').
fn signed_distances(world: &World, p: Vec2) -> Vec<f64> {
    world
        .obstacles()
        .iter()
        .flat_map(|o| o.convex_parts().iter().map(|s| Obstacle::new(s.clone()).unwrap()))
        .map(|part| part.contact(p, 0).signed_distance(p))
        .collect()
}

/// A random obstacle near the origin: a convex one ([`convex_obstacle`]) or, one time in four,
/// a star-shaped non-convex polygon of 5–12 points (split into convex pieces by `herd_core`).
fn obstacle() -> impl Strategy<Value = ObstacleShape> {
    let center = (-5.0f64..5.0, -5.0f64..5.0).prop_map(|(x, y)| Vec2::new(x, y));
    prop_oneof![
        3 => convex_obstacle(),
        1 => (center, 0.4f64..2.0, -3.2f64..3.2, prop::collection::vec(0.25f64..1.0, 5..13)).prop_map(
            |(c, r, turn, radii)| {
                let k = radii.len() as f64;
                let points = radii
                    .iter()
                    .enumerate()
                    .map(|(i, f)| {
                        let a = turn + i as f64 * std::f64::consts::TAU / k;
                        c + Vec2::new(a.cos(), a.sin()) * (r * f)
                    })
                    .collect();
                ObstacleShape::Polygon { points }
            }
        ),
    ]
}

/// A random convex obstacle near the origin: a circle, a rotated rectangle, or a polygon of
/// 3–8 points on a circle with jittered angles.
fn convex_obstacle() -> impl Strategy<Value = ObstacleShape> {
    let center = (-5.0f64..5.0, -5.0f64..5.0).prop_map(|(x, y)| Vec2::new(x, y));
    prop_oneof![
        (center.clone(), 0.1f64..2.0).prop_map(|(center, radius)| ObstacleShape::Circle { center, radius }),
        (center.clone(), 0.05f64..1.5, 0.05f64..1.5, -3.2f64..3.2).prop_map(|(center, hx, hy, rotation_rad)| {
            ObstacleShape::Rectangle { center, half_extents: Vec2::new(hx, hy), rotation_rad }
        }),
        (center, 0.2f64..1.8, -3.2f64..3.2, prop::collection::vec(-0.3f64..0.3, 3..9)).prop_map(
            |(c, r, turn, jitter)| {
                let k = jitter.len() as f64;
                let points = jitter
                    .iter()
                    .enumerate()
                    .map(|(i, j)| {
                        let a = turn + (i as f64 + j) * std::f64::consts::TAU / k;
                        c + Vec2::new(a.cos(), a.sin()) * r
                    })
                    .collect();
                ObstacleShape::Polygon { points }
            }
        ),
    ]
}

/// Followers with commands: positions in [−7, 7]², speeds up to 10⁶ m/s.
fn followers() -> impl Strategy<Value = Vec<(Vec2, Vec2)>> {
    let one = (-7.0f64..7.0, -7.0f64..7.0, -3.2f64..3.2, -3.0f64..6.0)
        .prop_map(|(x, y, a, log_speed)| (Vec2::new(x, y), Vec2::new(a.cos(), a.sin()) * 10f64.powf(log_speed)));
    prop::collection::vec(one, 1..40)
}

fn filter_config(sensing_range_m: f64, min_clearance_m: f64, barrier_rate: f64) -> FollowersConfig {
    FollowersConfig {
        max_speed_mps: f64::INFINITY,
        sensing_range_m,
        min_clearance_m,
        barrier_rate,
        ..FollowersConfig::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// d(p') ≥ min(d_min, d(p)) for every follower and every obstacle after each of 40 steps
    /// (huge commands without a speed limit; below a random limit, where most followers are
    /// skipped between checks), with the commands changed every few steps (faster, turned);
    /// the reported smallest distance is the
    /// brute-force one; the filtered count is the number of changed velocities; the held
    /// commands stay the caller's.
    #[test]
    fn barrier_keeps_every_follower_out_of_every_convex_obstacle(
        shapes in prop::collection::vec(obstacle(), 1..7),
        crowd in followers(),
        range in 0.05f64..2.5,
        clearance_fraction in 0.0f64..0.95,
        barrier_rate in 0.5f64..500.0,
        rate_dt in 0.0f64..=1.0,
        speed_limit in prop_oneof![Just(f64::INFINITY), 0.1f64..20.0],
        change_every in 1usize..40,
    ) {
        let world = world_with(shapes);
        let min_clearance_m = clearance_fraction * range;
        let cfg = FollowersConfig { max_speed_mps: speed_limit, ..filter_config(range, min_clearance_m, barrier_rate) };
        let dt_s = rate_dt / barrier_rate;
        let d = rest_domain(6, Vec2::zeros(), 0.0, 1.0);
        let (positions, commands): (Vec<Vec2>, Vec<Vec2>) = crowd.into_iter().unzip();
        let mut cov = Coverage::from_world_positions(&cfg, &d, positions).unwrap();
        let n = commands.len();
        let faster: Vec<Vec2> = (0..n).map(|i| commands[(i + 1) % n] * 2.7).collect();
        for k in 0..40 {
            if k % change_every == 0 {
                cov.set_commands(if k % (2 * change_every) == 0 { &commands } else { &faster }).unwrap();
            }
            let held = cov.velocities_world().to_vec();
            let before: Vec<Vec<f64>> = cov.positions_world().iter().map(|p| signed_distances(&world, *p)).collect();
            let report = cov.advance(dt_s, &world).unwrap();
            let mut smallest = f64::INFINITY;
            for (i, p) in cov.positions_world().iter().enumerate() {
                for (j, after) in signed_distances(&world, *p).into_iter().enumerate() {
                    let floor = before[i][j].min(min_clearance_m);
                    prop_assert!(
                        after >= floor - 1e-9,
                        "follower {i}, obstacle {j}: {} -> {after} (d_min {min_clearance_m}, α dt {rate_dt})",
                        before[i][j]
                    );
                }
                smallest = smallest.min(world.distance(*p));
            }
            let reported = cov.min_obstacle_distance_m();
            prop_assert!((reported - smallest).abs() < 1e-9, "{reported} vs brute force {smallest}");
            let changed = cov.applied_velocities_world().iter().zip(cov.velocities_world()).filter(|(a, v)| a != v).count();
            prop_assert_eq!(report.filtered, changed);
            prop_assert!(report.checked >= report.filtered);
            prop_assert_eq!(cov.velocities_world(), &held[..], "advance leaves the held commands alone");
        }
    }

    /// Followers far from a post head for it at the speed limit and keep their commands for
    /// 1.5 s: each goes from a far bound (projected with the speed limit) to a near one and is
    /// checked from then on; none comes closer than d_min.
    #[test]
    fn followers_heading_for_a_post_from_afar_are_checked_in_time(
        obstacle in obstacle(),
        starts in prop::collection::vec((1.0f64..4.0, -3.2f64..3.2, -0.3f64..0.3), 1..12),
        speed_limit in 0.5f64..5.0,
    ) {
        let world = world_with(vec![obstacle]);
        let centre = match world.obstacles()[0].shape() {
            ObstacleShape::Circle { center, .. } | ObstacleShape::Rectangle { center, .. } => *center,
            ObstacleShape::Polygon { points } => points.iter().sum::<Vec2>() / points.len() as f64,
        };
        let positions: Vec<Vec2> =
            starts.iter().map(|&(r, a, _)| centre + Vec2::new(a.cos(), a.sin()) * (r + 2.0)).collect();
        prop_assume!(positions.iter().all(|p| world.distance(*p) > 0.5));
        let commands: Vec<Vec2> = positions
            .iter()
            .zip(&starts)
            .map(|(p, &(_, _, skew))| {
                let to = (centre - p).normalize();
                (to + Vec2::new(-to.y, to.x) * skew).normalize() * speed_limit
            })
            .collect();
        let cfg = FollowersConfig { max_speed_mps: speed_limit, ..FollowersConfig::default() };
        let d = rest_domain(6, Vec2::new(40.0, 40.0), 0.0, 1.0);
        let mut cov = Coverage::from_world_positions(&cfg, &d, positions).unwrap();
        cov.set_commands(&commands).unwrap();
        let mut checked = 0;
        for k in 0..1500 {
            checked += cov.advance(0.001, &world).unwrap().checked;
            for (i, p) in cov.positions_world().iter().enumerate() {
                let d = world.distance(*p);
                prop_assert!(d >= cfg.min_clearance_m - 1e-9, "step {k}, follower {i}: {d}");
            }
        }
        prop_assert!(checked < 1500 * commands.len(), "some steps were skipped");
    }

    /// One follower, one obstacle, no speed limit in play: the approach speed is exactly the
    /// barrier's bound when the command exceeds it, and the way out of the band is geometric.
    #[test]
    fn the_barrier_is_tight_and_recovers_geometrically(
        obstacle in convex_obstacle(),
        offset in (0.0f64..3.0, -3.2f64..3.2),
        heading in -3.2f64..3.2,
        rate_dt in 0.01f64..=1.0,
    ) {
        let centre = match &obstacle {
            ObstacleShape::Circle { center, .. } | ObstacleShape::Rectangle { center, .. } => *center,
            ObstacleShape::Polygon { points } => points.iter().sum::<Vec2>() / points.len() as f64,
        };
        let p = centre + Vec2::new(offset.1.cos(), offset.1.sin()) * offset.0;
        let world = world_with(vec![obstacle]);
        // One obstacle, one condition (a non-convex polygon gives one per piece).
        let barrier = Barrier { sensing_range_m: 2.0, min_clearance_m: 0.1, barrier_rate: 10.0 };
        let dt_s = rate_dt / barrier.barrier_rate;
        let contact = world.obstacles()[0].contact(p, 0);
        let d = contact.signed_distance(p);
        // Not so deep that the sensing cap α (R − d_min) = 19 m/s takes over.
        prop_assume!(d > -0.5 && d < 1.5 && (contact.point - p).norm() > 1e-9);
        // Straight at the obstacle, faster than the bound.
        let bound = -barrier.barrier_rate * (d - barrier.min_clearance_m);
        let v0 = -contact.normal_outward * (bound.abs() + 1.0) + Vec2::new(heading.cos(), heading.sin());
        let out = barrier.filter(&world, p, v0, None);
        prop_assert!(!out.stopped && out.sensed == 1);
        let approach = out.velocity.dot(&contact.normal_outward);
        prop_assert!((approach - bound.max(v0.dot(&contact.normal_outward))).abs() <= 1e-9 * (1.0 + bound.abs()));
        let after = world.obstacles()[0].contact(p + out.velocity * dt_s, 0).signed_distance(p + out.velocity * dt_s);
        let floor = (1.0 - rate_dt) * d + rate_dt * barrier.min_clearance_m;
        prop_assert!(after >= floor - 1e-9, "{d} -> {after}, floor {floor}");
    }
}

proptest! {
    /// A moving obstacle (translating by h·v_o over the step, MATH.md §10.7): the condition
    /// on the relative velocity keeps a follower at d ≥ d_min from where the obstacle is at the
    /// step's end, for obstacle speeds below half the sensing cap, ½ α (R − d_min) (then the
    /// escape velocity an approaching obstacle needs is within the lowered cap).
    #[test]
    fn the_barrier_keeps_followers_out_of_a_moving_obstacle(
        shape in obstacle(),
        (follower, command) in (-7.0f64..7.0, -7.0f64..7.0).prop_flat_map(|p| (Just(p), (-3.2f64..3.2, -3.0f64..4.0))),
        (fraction, heading) in (0.0f64..0.5, -3.2f64..3.2),
        range in 0.1f64..2.5,
        clearance_fraction in 0.0f64..0.9,
        barrier_rate in 0.5f64..500.0,
        rate_dt in 0.01f64..=1.0,
    ) {
        let min_clearance_m = clearance_fraction * range;
        let barrier = Barrier { sensing_range_m: range, min_clearance_m, barrier_rate };
        let v_o = fraction * barrier_rate * (range - min_clearance_m) * Vec2::new(heading.cos(), heading.sin());
        let moving = Obstacle::new(shape.clone()).unwrap().with_velocity(v_o).unwrap();
        let world = World::new(
            herd_core::Aabb2::new(Vec2::new(-20.0, -20.0), Vec2::new(20.0, 20.0)),
            vec![moving.clone()],
        )
        .unwrap();
        let p = Vec2::new(follower.0, follower.1);
        let d = world.distance(p);
        prop_assume!(d >= min_clearance_m);
        let (angle, log_speed) = command;
        let v = Vec2::new(angle.cos(), angle.sin()) * 10f64.powf(log_speed);
        let h = rate_dt / barrier_rate;
        let out = barrier.filter(&world, p, v, None);
        let moved = moving.translated(h * v_o).unwrap();
        let d_next = moved.distance(p + h * out.velocity);
        prop_assert!(d_next >= min_clearance_m - 1e-9 * (1.0 + d), "d {d} → {d_next}, d_min {min_clearance_m}, v_o {v_o:?}");
    }
}

#[test]
fn a_step_beyond_the_barrier_rate_is_refused_naming_the_key() {
    let cfg = FollowersConfig { count: 3, ..FollowersConfig::default() }; // barrier_rate = 20
    assert!(check_time_step(&cfg, 0.05).is_ok());
    let e = check_time_step(&cfg, 0.1).unwrap_err();
    assert_eq!(e.key, "barrier_rate");
    assert!(e.message.contains("20 1/s · 0.1 s = 2 must be <= 1") && e.message.contains("at most 10"), "{e}");
    assert_eq!(e.within("followers").key, "followers.barrier_rate");
    let d = rest_domain(6, Vec2::zeros(), 0.0, 1.0);
    let mut cov = Coverage::new(&cfg, &d, &mut seeded_stream(1, Stream::FollowerInit)).unwrap();
    let start = cov.positions_world().to_vec();
    let e = cov.advance(0.1, open_world()).unwrap_err();
    assert_eq!(e, FollowerError::BarrierStep { barrier_rate: 20.0, dt_s: 0.1 });
    assert!(e.to_string().starts_with("followers.barrier_rate = 20 1/s times dt_s = 0.1 s is 2, above 1"), "{e}");
    assert_eq!(cov.positions_world(), &start[..], "nothing moved");
    assert!(cov.advance(0.05, open_world()).is_ok());
}

/// The situation: the leaders' domain overlaps a post on its edge (and a second one
/// inside it), the coverage law pulls followers onto it, and the filter holds them at the
/// clearance. Followers pushed out of every mesh stay located (mesh 0), the cells stay a
/// tessellation of the leaders' virtual rectangle, and every update succeeds.
#[test]
fn followers_are_held_at_posts_on_and_inside_the_domain_and_keep_covering_it() {
    // 10 leaders at rest: x ∈ [−4, 0], y ∈ [−0.5, 0.5]; Q̃ = [0, 4] × [0, 1].
    let d = rest_domain(10, Vec2::zeros(), 0.0, 1.0);
    let world = world_with(vec![
        // Overlaps the upper edge by 0.3 m.
        ObstacleShape::Circle { center: Vec2::new(-1.0, 0.8), radius: 0.5 },
        // Wholly inside the domain.
        ObstacleShape::Rectangle {
            center: Vec2::new(-3.0, 0.0),
            half_extents: Vec2::new(0.2, 0.15),
            rotation_rad: 0.4,
        },
    ]);
    let mut cfg = FollowersConfig { count: 60, init: InitKind::Grid, ..FollowersConfig::default() };
    let mut cov = Coverage::new(&cfg, &d, &mut seeded_stream(4, Stream::FollowerInit)).unwrap();
    // The grid puts some followers inside the posts: they are pushed out, never deeper.
    let inside_at_start = cov.positions_world().iter().filter(|p| world.in_obstacle(**p)).count();
    assert!(inside_at_start > 0);
    let (dt_s, steps_per_update) = (0.001, 5);
    let mut worst_after_out = f64::INFINITY;
    let mut filtered_total = 0;
    let mut checked_total = 0;
    let mut outside_seen = 0;
    for k in 0..4000 {
        if k % steps_per_update == 0 {
            let report = cov.update(&d).unwrap();
            outside_seen = outside_seen.max(report.metrics.outside);
            let area: f64 = (0..cov.len()).map(|i| polygon_area(cov.cell_virtual(i))).sum();
            assert!((area - 4.0).abs() < 1e-9, "the cells tile Q̃: {area}");
        }
        let before: Vec<f64> = cov.positions_world().iter().map(|p| world.signed_distance(*p)).collect();
        let report = cov.advance(dt_s, &world).unwrap();
        filtered_total += report.filtered;
        checked_total += report.checked;
        for (p, b) in cov.positions_world().iter().zip(&before) {
            let after = world.signed_distance(*p);
            assert!(after >= b.min(cfg.min_clearance_m) - 1e-9, "step {k}: {b} -> {after}");
            if *b >= cfg.min_clearance_m {
                worst_after_out = worst_after_out.min(after);
            }
        }
    }
    assert!(filtered_total > 0);
    // Most followers need no check most of the time (their bound keeps them clear).
    let checked_fraction = checked_total as f64 / (4000.0 * cov.len() as f64);
    assert!(checked_fraction < 0.5, "{checked_fraction}");
    assert!(worst_after_out >= cfg.min_clearance_m - 1e-9, "{worst_after_out}");
    // After 4 s every follower is out of the posts and at least d_min away.
    let closest = cov.positions_world().iter().map(|p| world.signed_distance(*p)).fold(f64::INFINITY, f64::min);
    assert!(closest >= cfg.min_clearance_m - 1e-9, "{closest}");
    assert!(cov.min_obstacle_distance_m() < 0.1, "followers are held at a post: {}", cov.min_obstacle_distance_m());
    // Locations and metrics at the end are well defined, wherever the followers are.
    let locations = cov.locate_all(&d).unwrap().to_vec();
    let m = cov.evaluate(&d).unwrap();
    assert!(m.e_c.is_finite());
    assert_eq!(m.outside, locations.iter().filter(|l| l.mesh == 0).count());
    // A follower placed outside every mesh, right at the post on the edge, with a command
    // straight into it: it stays out of the post, and everything keeps working.
    let mut positions = cov.positions_world().to_vec();
    positions[0] = Vec2::new(-1.0, 0.8 + 0.5 + 0.06);
    cfg.count = positions.len();
    let mut held = Coverage::from_world_positions(&cfg, &d, positions).unwrap();
    assert_eq!(held.locate_all(&d).unwrap()[0].mesh, 0, "outside every mesh");
    for k in 0..200 {
        if k % steps_per_update == 0 {
            held.update(&d).unwrap();
            let mut commands = held.velocities_world().to_vec();
            commands[0] = Vec2::new(0.0, -3.0);
            held.set_commands(&commands).unwrap();
        }
        held.advance(dt_s, &world).unwrap();
        assert!(world.signed_distance(held.positions_world()[0]) >= cfg.min_clearance_m - 1e-9);
    }
    assert!(held.update(&d).unwrap().metrics.e_c.is_finite());
    let approach = held.applied_velocities_world()[0].y;
    assert!((-0.01..=0.0).contains(&approach), "held at the post: {approach} m/s of the 3 m/s command left");
}

/// A follower skipped between checks under one world is checked at once under another (a
/// post appears 6 cm ahead of it): the bounds of the old world are dropped.
#[test]
fn a_changed_world_drops_the_distance_bounds() {
    let d = rest_domain(6, Vec2::zeros(), 0.0, 1.0);
    let cfg = FollowersConfig { max_speed_mps: 1.0, ..FollowersConfig::default() };
    let mut cov = Coverage::from_world_positions(&cfg, &d, vec![Vec2::new(-1.0, 0.0)]).unwrap();
    cov.set_commands(&[Vec2::new(1.0, 0.0)]).unwrap();
    let far = world_with(vec![ObstacleShape::Circle { center: Vec2::new(30.0, 30.0), radius: 1.0 }]);
    for _ in 0..10 {
        cov.advance(0.001, &far).unwrap();
    }
    assert_eq!(cov.last_advance().checked, 0, "far from everything: skipped");
    let x = cov.positions_world()[0].x;
    let near = world_with(vec![ObstacleShape::Circle { center: Vec2::new(x + 0.11, 0.0), radius: 0.05 }]);
    for k in 0..200 {
        let r = cov.advance(0.001, &near).unwrap();
        assert_eq!(r.checked, 1, "step {k}");
        assert!(near.distance(cov.positions_world()[0]) >= cfg.min_clearance_m - 1e-12);
    }
    assert!((cfg.min_clearance_m..0.051).contains(&cov.min_obstacle_distance_m()), "held at d_min");
}

/// The filter passes split over the rayon pool (N above the parallel threshold) give the
/// same bits with one thread and with four.
#[test]
fn the_filter_does_not_depend_on_the_thread_count() {
    let d = rest_domain(10, Vec2::zeros(), 0.0, 1.0);
    let world = world_with(vec![
        ObstacleShape::Circle { center: Vec2::new(-1.0, 0.8), radius: 0.5 },
        ObstacleShape::Polygon { points: vec![Vec2::new(-3.0, -0.9), Vec2::new(-2.2, -0.7), Vec2::new(-2.7, -0.2)] },
    ]);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let cfg = FollowersConfig { count: 6000, ..FollowersConfig::default() };
            let mut cov = Coverage::new(&cfg, &d, &mut seeded_stream(9, Stream::FollowerInit)).unwrap();
            let mut reports = Vec::new();
            for k in 0..20 {
                if k % 5 == 0 {
                    cov.update(&d).unwrap();
                }
                reports.push(cov.advance(0.001, &world).unwrap());
            }
            (cov.positions_world().to_vec(), reports)
        })
    };
    let (one, four) = (run(1), run(4));
    assert!(one.1.iter().all(|r| r.filtered > 0));
    assert_eq!(one, four);
}

fn polygon_area(poly: &[Vec2]) -> f64 {
    let n = poly.len();
    (0..n).map(|i| poly[i].x * poly[(i + 1) % n].y - poly[(i + 1) % n].x * poly[i].y).sum::<f64>() / 2.0
}
