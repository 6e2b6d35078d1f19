//! Steps the benchmark's network (`benches/leader_step.rs`: paper-like world, 3 s warm-up)
//! `N` more steps along the reference, for counting instructions per step under callgrind:
//!
//! ```text
//! cargo build --release -p herd-leaders --example step_instructions
//! valgrind --tool=callgrind target/release/examples/step_instructions 10 semi-implicit-euler 200
//! valgrind --tool=callgrind target/release/examples/step_instructions 10 semi-implicit-euler 1200
//! ```
//!
//! The difference of the two totals over 1000 is the cost of one warm step.

#[path = "../tests/common/mod.rs"]
mod common;

use herd_core::rng::{Stream, seeded_stream};
use herd_core::{Pose2, Vec2};
use herd_leaders::{IntegratorKind, LeaderNetwork, LeadersConfig};
use std::hint::black_box;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let count: usize = args.get(1).map_or(Ok(10), |s| s.parse())?;
    let integrator = match args.get(2).map(String::as_str) {
        Some("rk4") => IntegratorKind::Rk4,
        _ => IntegratorKind::SemiImplicitEuler,
    };
    let steps: usize = args.get(3).map_or(Ok(1000), |s| s.parse())?;
    let world = common::paper_like_world();
    let traj = common::paper_like_reference();
    let dt = 1e-3;
    let cfg = LeadersConfig { count, integrator, ..Default::default() };
    let mut rng = seeded_stream(1, Stream::LeaderInit);
    let mut net = LeaderNetwork::new(&cfg, Pose2 { position: Vec2::zeros(), heading_rad: 0.0 }, &mut rng)?;
    let warm_up = 3000;
    for i in 0..warm_up {
        net.step(&traj.sample(i as f64 * dt), &world, dt)?;
    }
    // Then on along the reference, among the obstacles.
    for i in warm_up..warm_up + steps {
        net.step(black_box(&traj.sample(i as f64 * dt)), black_box(&world), dt)?;
    }
    println!("{count} leaders, {integrator:?}, {steps} steps, head at {:?}", net.head_center());
    Ok(())
}
