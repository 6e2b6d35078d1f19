//! Criterion benches for layer 1: grid search on a large random grid, and the full planner
//! pipeline on the paper-like scenario for the grid and the sampling planners. See `benches/README.md` for how to run and read them.

#[path = "../src/test_util.rs"]
mod test_util;

use criterion::{Criterion, criterion_group, criterion_main};
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{PathPlanner, PlanningProblem, Vec2};
use herd_planner::{
    Cell, OccupancyGrid, PlannerConfig, PotentialFieldPlanner, astar, dijkstra, plan_reference, planner_from_config,
};
use rand::Rng;
use std::hint::black_box;
use test_util::{PaperCase, paper};

/// 1000 × 1000 cells, 20 % blocked at random (seed 7), corners kept free.
fn random_grid() -> OccupancyGrid {
    let n = 1000;
    let mut rng = seeded_stream(7, Stream::Misc);
    let mut blocked: Vec<bool> = (0..n * n).map(|_| rng.random_bool(0.2)).collect();
    blocked[0] = false;
    blocked[n * n - 1] = false;
    OccupancyGrid::from_mask(Vec2::zeros(), 0.05, n, n, blocked).expect("valid mask")
}

fn grid_search(c: &mut Criterion) {
    let grid = random_grid();
    let (s, t) = (Cell::new(0, 0), Cell::new(999, 999));
    assert!(dijkstra(&grid, s, t).is_some(), "seeded grid must have a path");
    let mut group = c.benchmark_group("grid_1000x1000_20pct");
    group.sample_size(10);
    group.bench_function("dijkstra", |b| b.iter(|| dijkstra(black_box(&grid), s, t)));
    group.bench_function("astar", |b| b.iter(|| astar(black_box(&grid), s, t)));
    group.finish();
}

fn paper_scenario(c: &mut Criterion) {
    let PaperCase { cfg, world, start, goal } = paper();
    let planner = PotentialFieldPlanner::from_config(&cfg).expect("valid config");
    let problem = PlanningProblem { world: &world, start, goal, clearance_m: cfg.clearance_m };
    let mut group = c.benchmark_group("paper");
    group.sample_size(10);
    group.bench_function("rasterize", |b| {
        b.iter(|| OccupancyGrid::rasterize(black_box(&world), cfg.clearance_m, cfg.margin_m, cfg.resolution_m))
    });
    group.bench_function("potential_field_plan", |b| b.iter(|| planner.plan(black_box(&problem))));
    group.bench_function("plan_reference_potential_field", |b| {
        b.iter(|| plan_reference(black_box(&cfg), &world, start, goal))
    });
    let astar_cfg = PlannerConfig { kind: "a-star".into(), ..cfg.clone() };
    group.bench_function("plan_reference_astar", |b| {
        b.iter(|| plan_reference(black_box(&astar_cfg), &world, start, goal))
    });
    // The sampling planners with the paper's table and sim.seed = 1 (the scenario's default).
    for kind in ["rrt-star", "prm"] {
        let cfg = PlannerConfig { kind: kind.into(), seed: 1, ..cfg.clone() };
        let planner = planner_from_config(&cfg).expect("valid config");
        let name = kind.replace('-', "_");
        group.bench_function(format!("{name}_plan"), |b| b.iter(|| planner.plan(black_box(&problem))));
        group.bench_function(format!("plan_reference_{name}"), |b| {
            b.iter(|| plan_reference(black_box(&cfg), &world, start, goal))
        });
    }
    group.finish();
}

criterion_group!(benches, grid_search, paper_scenario);
criterion_main!(benches);
