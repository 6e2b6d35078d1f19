//! One leader step for M = 10, 100, 1000 on a paper-like world (see benches/README.md).

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{Pose2, Vec2};
use herd_leaders::{IntegratorKind, LeaderNetwork, LeadersConfig};
use std::hint::black_box;

fn bench_step(c: &mut Criterion) {
    let world = common::paper_like_world();
    let traj = common::paper_like_reference();
    let dt = 1e-3;
    for integrator in [IntegratorKind::SemiImplicitEuler, IntegratorKind::Rk4] {
        let name = match integrator {
            IntegratorKind::SemiImplicitEuler => "leader_step/semi-implicit-euler",
            IntegratorKind::Rk4 => "leader_step/rk4",
        };
        let mut group = c.benchmark_group(name);
        for count in [10usize, 100, 1000] {
            let cfg = LeadersConfig { count, integrator, ..Default::default() };
            let mut rng = seeded_stream(1, Stream::LeaderInit);
            let mut net =
                LeaderNetwork::new(&cfg, Pose2 { position: Vec2::zeros(), heading_rad: 0.0 }, &mut rng).unwrap();
            // Warm up 3 s so the head is among the obstacles and the body is moving.
            let steps = 3000;
            for i in 0..steps {
                net.step(&traj.sample(i as f64 * dt), &world, dt).unwrap();
            }
            let sample = traj.sample(steps as f64 * dt);
            group.bench_with_input(BenchmarkId::from_parameter(count), &count, |b, _| {
                b.iter_batched_ref(
                    || net.clone(),
                    |n| n.step(black_box(&sample), black_box(&world), dt).unwrap(),
                    BatchSize::SmallInput,
                )
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
