//! One leader step for M = 10, 100, 1000 on a paper-like world (see benches/README.md).

use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{Aabb2, Obstacle, ObstacleShape, Pose2, ReferencePath, ReferenceTrajectory, Vec2, World};
use herd_leaders::{IntegratorKind, LeaderNetwork, LeadersConfig};
use std::hint::black_box;

/// Circles on both sides of the x axis, like `scenarios/paper.toml` (within sensing range
/// of the ladder's rails).
fn paper_like_world() -> World {
    let circle =
        |x: f64, y: f64, r: f64| Obstacle::new(ObstacleShape::Circle { center: Vec2::new(x, y), radius: r }).unwrap();
    World::new(
        Aabb2::new(Vec2::new(-600.0, -10.0), Vec2::new(60.0, 10.0)),
        vec![
            circle(3.0, 1.9, 0.8),
            circle(6.5, -1.7, 0.7),
            circle(10.0, 2.0, 0.9),
            circle(13.5, -1.8, 0.6),
            circle(17.0, 1.8, 0.6),
        ],
    )
    .unwrap()
}

fn bench_step(c: &mut Criterion) {
    let world = paper_like_world();
    let traj = ReferenceTrajectory::new(
        ReferencePath::through(&[Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.3), Vec2::new(40.0, 0.0)]).unwrap(),
        1.0,
        2.0,
    );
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
