//! One full follower coverage step (locate, map, cells, centroids, ∂C/∂p, law, map back) for
//! N = 20 … 100 000, against spade's Delaunay bulk load of the same points (the lower bound).
//!
//! Domain: a rotated rest ladder of 12 leaders (5 meshes) with spacing ℓ = W = 2s, so that
//! Q̃ = [0, 10s] × [0, 2s] with s = √(N/20): the Python baseline's rectangle, one follower per
//! unit area. Followers are uniform random in Q̃, mapped to the world.
use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use herd_core::domain::ladder_rest_positions;
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{DomainView, Mesh, Vec2, ladder_meshes};
use herd_followers::{Coverage, DensityConfig, DensityKind, FollowersConfig, GaussianComponentConfig, LawKind};
use rand::Rng;
use spade::{DelaunayTriangulation, Point2, Triangulation};
use std::hint::black_box;
use std::time::Duration;

struct Setup {
    positions: Vec<Vec2>,
    velocities: Vec<Vec2>,
    meshes: Vec<Mesh>,
    spacing: f64,
}

impl Setup {
    fn new(n: usize) -> Self {
        let s = (n as f64 / 20.0).sqrt();
        let spacing = 2.0 * s;
        let positions = ladder_rest_positions(12, Vec2::new(3.0, -2.0), 0.3, spacing);
        // A slow rigid rotation so that ∂T/∂t is not trivially zero.
        let c = Vec2::new(3.0, -2.0);
        let velocities = positions.iter().map(|p| Vec2::new(-(p.y - c.y), p.x - c.x) * 0.1).collect();
        Self { positions, velocities, meshes: ladder_meshes(12), spacing }
    }
    fn view(&self) -> DomainView<'_> {
        DomainView {
            positions_world: &self.positions,
            velocities_world: &self.velocities,
            meshes: &self.meshes,
            spacing_m: self.spacing,
        }
    }
}

fn coverage(n: usize, law: LawKind, gaussian: bool, setup: &Setup) -> Coverage {
    let s = (n as f64 / 20.0).sqrt();
    let density = if gaussian {
        // As py_coverage_step.py: mu = (0.3 L, 0.5 W), sigma = 0.3 W.
        DensityConfig {
            kind: DensityKind::GaussianMixture,
            components: vec![GaussianComponentConfig { mean: [3.0 * s, s], sigma: 0.6 * s, weight: 1.0 }],
        }
    } else {
        DensityConfig::default()
    };
    let cfg = FollowersConfig { count: n, law, density, ..FollowersConfig::default() };
    let mut rng = seeded_stream(0, Stream::FollowerInit);
    Coverage::new(&cfg, &setup.view(), &mut rng).expect("valid bench setup")
}

fn virtual_points(n: usize) -> Vec<Point2<f64>> {
    let s = (n as f64 / 20.0).sqrt();
    let mut rng = seeded_stream(0, Stream::Misc);
    (0..n).map(|_| Point2::new(rng.random::<f64>() * 10.0 * s, rng.random::<f64>() * 2.0 * s)).collect()
}

fn configure(group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>, n: usize) {
    if n >= 10_000 {
        group.sample_size(10);
        group.measurement_time(Duration::from_secs(if n >= 100_000 { 8 } else { 4 }));
        group.warm_up_time(Duration::from_secs(1));
    } else {
        group.sample_size(30);
        group.measurement_time(Duration::from_secs(2));
        group.warm_up_time(Duration::from_millis(500));
    }
}

fn bench(c: &mut Criterion) {
    let sizes: Vec<usize> = match std::env::var("HERD_BENCH_SIZES") {
        Ok(s) => s.split(',').filter_map(|x| x.trim().parse().ok()).collect(),
        Err(_) => vec![20, 100, 1_000, 10_000, 100_000],
    };
    for &n in &sizes {
        let setup = Setup::new(n);
        let mut group = c.benchmark_group(format!("n{n}"));
        configure(&mut group, n);
        let pts = virtual_points(n);
        group.bench_function(BenchmarkId::new("delaunay_bulk_load", n), |b| {
            b.iter_batched(
                || pts.clone(),
                |v| black_box(DelaunayTriangulation::<Point2<f64>>::bulk_load(v).map(|t| t.num_vertices())),
                BatchSize::LargeInput,
            )
        });
        let mut cov = coverage(n, LawKind::TvdD1, false, &setup);
        group.bench_function(BenchmarkId::new("step_tvd_d1_uniform", n), |b| {
            b.iter(|| black_box(cov.update(&setup.view()).map(|r| r.metrics.e_c)))
        });
        if n == 1_000 || n == 10_000 {
            let mut cov = coverage(n, LawKind::TvdC, false, &setup);
            group.bench_function(BenchmarkId::new("step_tvd_c_uniform", n), |b| {
                b.iter(|| black_box(cov.update(&setup.view()).map(|r| r.metrics.e_c)))
            });
            let mut cov = coverage(n, LawKind::TvdD1, true, &setup);
            group.bench_function(BenchmarkId::new("step_tvd_d1_gaussian", n), |b| {
                b.iter(|| black_box(cov.update(&setup.view()).map(|r| r.metrics.e_c)))
            });
            let mut cov = coverage(n, LawKind::Lloyd, false, &setup);
            group.bench_function(BenchmarkId::new("step_lloyd_uniform", n), |b| {
                b.iter(|| black_box(cov.update(&setup.view()).map(|r| r.metrics.e_c)))
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
