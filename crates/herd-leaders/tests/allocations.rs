//! A warm leader step allocates nothing: both integrators, M = 10 and 100, obstacles within
//! sensing range (the network is driven through the benchmark's paper-like world).
//!
//! A plain `main` (`harness = false`): dhat counts the whole process, and libtest's own threads
//! would allocate alongside the measured steps.
mod common;

use herd_core::rng::{Stream, seeded_stream};
use herd_core::{Pose2, Vec2};
use herd_leaders::{IntegratorKind, LeaderNetwork, LeadersConfig};

#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

fn main() {
    let name = "warm_leader_steps_allocate_nothing";
    if std::env::args().skip(1).any(|a| !a.starts_with('-') && !name.contains(a.as_str())) {
        println!("0 passed; 0 failed; 1 filtered out");
        return;
    }
    let _profiler = dhat::Profiler::builder().testing().build();
    let world = common::paper_like_world();
    let traj = common::paper_like_reference();
    let dt = 1e-3;
    for integrator in [IntegratorKind::SemiImplicitEuler, IntegratorKind::Rk4] {
        for count in [10usize, 100] {
            let cfg = LeadersConfig { count, integrator, ..Default::default() };
            let mut rng = seeded_stream(1, Stream::LeaderInit);
            let mut net = LeaderNetwork::new(&cfg, Pose2 { position: Vec2::zeros(), heading_rad: 0.0 }, &mut rng)
                .expect("valid network");
            let samples: Vec<_> = (0..4000).map(|i| traj.sample(i as f64 * dt)).collect();
            for s in &samples[..1000] {
                net.step(s, &world, dt).expect("step");
            }
            let before = dhat::HeapStats::get().total_blocks;
            // 3 s among the obstacles: sensing, forces, integrator and monitors every step.
            for s in &samples[1000..] {
                net.step(s, &world, dt).expect("step");
            }
            let blocks = dhat::HeapStats::get().total_blocks - before;
            dhat::assert_eq!(blocks, 0, "M = {count}, {integrator:?}");
        }
    }
    println!("test {name} ... ok\n1 passed; 0 failed");
}
