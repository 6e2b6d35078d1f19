//! A crowd-20k-like body squeezed by three posts: 30 leaders at rest (14 m × 1 m), obstacles
//! overlapping its sides by 0.2–0.3 m, N followers running `tvd-d1` with the default safety
//! filter, one update per 5 advances of 1 ms (as a run with the defaults). Prints what the
//! filter did and the wall time per update and per advance.
//!
//!     cargo run --release -p herd-followers --example crowd_filter -- [N=20000] [periods=40] [warm=200] [squeeze|beside|open]
//!
//! The first `warm` periods (1 s of the run with the defaults: the followers pushed out of
//! the posts they started in, and spread) are run before anything is counted. The posts
//! overlap the body's sides by 0.25 m (`squeeze`, the default), stand 0.3 m off them
//! (`beside`), or are absent (`open`); the same worlds as `benches/coverage_step.rs`.
//! `benches/README.md` (under `valgrind --tool=callgrind`, `RAYON_NUM_THREADS=1`).
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{Aabb2, DomainView, Obstacle, ObstacleShape, Vec2, World, ladder_meshes, ladder_rest_positions};
use herd_followers::{Coverage, FollowersConfig};
use std::time::{Duration, Instant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().map_or(Ok(20_000), |s| s.parse())?;
    let periods: usize = args.get(1).map_or(Ok(40), |s| s.parse())?;
    let warm: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(200);
    let mode = args.iter().find(|a| ["squeeze", "beside", "open"].contains(&a.as_str())).map_or("squeeze", |s| s);

    let leaders = 30;
    let positions = ladder_rest_positions(leaders, Vec2::zeros(), 0.0, 1.0);
    let velocities = vec![Vec2::zeros(); leaders];
    let meshes = ladder_meshes(leaders);
    let domain =
        DomainView { positions_world: &positions, velocities_world: &velocities, meshes: &meshes, spacing_m: 1.0 };
    let circle = |x: f64, y: f64, radius: f64| ObstacleShape::Circle { center: Vec2::new(x, y), radius };
    // How far each post is from the body's side (negative: overlap), metres.
    let gap = match mode {
        "squeeze" => Some(-0.25),
        "beside" => Some(0.3),
        _ => None,
    };
    let shapes = gap.map_or_else(Vec::new, |gap| {
        vec![
            circle(-3.0, 0.5 + 1.0 + gap, 1.0),
            circle(-8.0, -0.5 - 1.2 - gap, 1.2),
            // Its lowest corner is 0.97 m below its centre.
            ObstacleShape::Rectangle {
                center: Vec2::new(-12.0, 0.5 + 0.97 + gap),
                half_extents: Vec2::new(1.5, 0.6),
                rotation_rad: -15f64.to_radians(),
            },
        ]
    });
    let obstacles = shapes.into_iter().map(Obstacle::new).collect::<Result<Vec<_>, _>>()?;
    let world = World::new(Aabb2::new(Vec2::new(-18.0, -9.0), Vec2::new(42.0, 9.0)), obstacles)?;

    let cfg = FollowersConfig { count: n, ..FollowersConfig::default() };
    let dt_s = 0.001;
    herd_followers::check_time_step(&cfg, dt_s)?;
    let mut cov = Coverage::new(&cfg, &domain, &mut seeded_stream(0, Stream::FollowerInit))?;
    for _ in 0..warm {
        cov.update(&domain)?;
        for _ in 0..5 {
            cov.advance(dt_s, &world)?;
        }
    }
    measured(&mut cov, &domain, &world, periods, n, mode)
}

/// The counted periods; a function of its own so that callgrind can count it alone
/// (`--toggle-collect='*measured*'`).
#[inline(never)]
fn measured(
    cov: &mut Coverage,
    domain: &DomainView<'_>,
    world: &World,
    periods: usize,
    n: usize,
    mode: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let dt_s = 0.001;
    let (mut t_update, mut t_advance) = (Duration::ZERO, Duration::ZERO);
    let (mut checked, mut filtered, mut stopped) = (0, 0, 0);
    for _ in 0..periods {
        let started = Instant::now();
        cov.update(domain)?;
        t_update += started.elapsed();
        for _ in 0..5 {
            let started = Instant::now();
            let r = cov.advance(dt_s, world)?;
            t_advance += started.elapsed();
            (checked, filtered, stopped) = (checked + r.checked, filtered + r.filtered, stopped + r.stopped);
        }
    }
    let advances = (5 * periods) as f64;
    println!(
        "N = {n}, {periods} periods, {}: per advance {:.1} % of the followers checked, {:.1} % filtered, {:.2} stopped",
        mode,
        100.0 * checked as f64 / (advances * n as f64),
        100.0 * filtered as f64 / (advances * n as f64),
        stopped as f64 / advances,
    );
    let inside = cov.positions_world().iter().filter(|p| world.in_obstacle(**p)).count();
    let brute = cov.positions_world().iter().map(|p| world.distance(*p)).fold(f64::INFINITY, f64::min);
    println!(
        "at the end: smallest obstacle distance {:.4} m (brute force: {brute:.4} m), {inside} followers inside an obstacle",
        cov.min_obstacle_distance_m(),
    );
    println!(
        "wall time: update {:.3} ms, advance {:.1} µs",
        t_update.as_secs_f64() * 1e3 / periods as f64,
        t_advance.as_secs_f64() * 1e6 / advances
    );
    Ok(())
}
