//! A warm leader step allocates nothing: both integrators, M = 10 and 100, obstacles within
//! sensing range (the network is driven through the paper-like world of the benchmark).
//!
//! A plain `main` (`harness = false`): dhat counts the whole process, and libtest's own threads
//! would allocate alongside the measured steps.
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{Aabb2, Obstacle, ObstacleShape, Pose2, ReferencePath, ReferenceTrajectory, Vec2, World};
use herd_leaders::{IntegratorKind, LeaderNetwork, LeadersConfig};

#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

fn world() -> World {
    let circle =
        |x: f64, y: f64, r: f64| Obstacle::new(ObstacleShape::Circle { center: Vec2::new(x, y), radius: r }).unwrap();
    World::new(
        Aabb2::new(Vec2::new(-600.0, -10.0), Vec2::new(60.0, 10.0)),
        vec![circle(3.0, 1.9, 0.8), circle(6.5, -1.7, 0.7), circle(10.0, 2.0, 0.9), circle(13.5, -1.8, 0.6)],
    )
    .unwrap()
}

fn main() {
    let name = "warm_leader_steps_allocate_nothing";
    if std::env::args().skip(1).any(|a| !a.starts_with('-') && !name.contains(a.as_str())) {
        println!("0 passed; 0 failed; 1 filtered out");
        return;
    }
    let _profiler = dhat::Profiler::builder().testing().build();
    let world = world();
    let traj = ReferenceTrajectory::new(
        ReferencePath::through(&[Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.3), Vec2::new(40.0, 0.0)]).unwrap(),
        1.0,
        2.0,
    );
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
