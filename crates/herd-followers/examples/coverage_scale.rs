//! The coverage state at scale: N followers (default 10⁶) in the benchmark's domain (a rest
//! ladder of 12 leaders, spacing 2s, Q̃ = [0, 10s] × [0, 2s], s = √(N/20): one follower per unit
//! area), `tvd-d1`, uniform density; builds the controller, runs `steps` coverage periods
//! (`update`, then `advance` by 5 ms) and prints the wall time of the first update (the bulk
//! load) and of the later ones (repairs). Run it under `/usr/bin/time -v` for the peak memory:
//!
//!     cargo build --release -p herd-followers --example coverage_scale
//!     /usr/bin/time -v target/release/examples/coverage_scale 1000000 5 [tvd-d1|tvd-c|lloyd|block-jacobi]
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{Aabb2, DomainView, Vec2, World, ladder_meshes, ladder_rest_positions};
use herd_followers::{Coverage, FollowersConfig};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().map_or(Ok(1_000_000), |s| s.parse())?;
    let steps: usize = args.get(1).map_or(Ok(5), |s| s.parse())?;
    let law = args.get(2).map_or("tvd-d1", String::as_str);
    let s = (n as f64 / 20.0).sqrt();
    let positions = ladder_rest_positions(12, Vec2::new(3.0, -2.0), 0.3, 2.0 * s);
    let velocities = vec![Vec2::zeros(); 12];
    let meshes = ladder_meshes(12);
    let domain =
        DomainView { positions_world: &positions, velocities_world: &velocities, meshes: &meshes, spacing_m: 2.0 * s };
    let cfg = FollowersConfig { count: n, law: law.into(), max_speed_mps: f64::INFINITY, ..FollowersConfig::default() };
    let mut cov = Coverage::new(&cfg, &domain, &mut seeded_stream(0, Stream::FollowerInit))?;
    let open = World::new(Aabb2::new(Vec2::new(-1e7, -1e7), Vec2::new(1e7, 1e7)), Vec::new())?;
    let mut times = Vec::with_capacity(steps);
    for _ in 0..steps {
        let started = Instant::now();
        let report = *cov.update(&domain)?;
        times.push(started.elapsed().as_secs_f64() * 1e3);
        cov.advance(0.005, &open)?;
        let (e_c, law) = (report.metrics.e_c, report.law);
        eprintln!("update {:.1} ms, E_c {e_c:.6e}, {law:?}", times.last().copied().unwrap_or(0.0));
    }
    let (rebuilds, repairs) = cov.cells().triangulation_counts();
    let mut later = times.get(1..).unwrap_or_default().to_vec();
    later.sort_by(f64::total_cmp);
    let median = later.get(later.len() / 2).copied().unwrap_or(f64::NAN);
    println!(
        "N={n}: first update {:.1} ms, median of the later {} {median:.1} ms; rebuilds {rebuilds}, repairs {repairs}",
        times.first().copied().unwrap_or(f64::NAN),
        later.len()
    );
    Ok(())
}
