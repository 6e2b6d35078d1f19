//! One full follower coverage step (locate, map, cells, centroids, ∂C/∂p, law, map back) for
//! N = 20 … 100 000, against spade's Delaunay bulk load of the same points (the lower bound).
//!
//! Domain: a rotated rest ladder of 12 leaders (5 meshes) with spacing ℓ = W = 2s, so that
//! Q̃ = [0, 10s] × [0, 2s] with s = √(N/20): the Python baseline's rectangle, one follower per
//! unit area. Followers start uniform random in Q̃, mapped to the world.
//!
//! Each measured step is what a run does per coverage period: `update` at the current leader
//! state, then the followers advance by their commands for `update_period_s` and the ladder
//! turns rigidly by ω·dt (ω = 0.1 rad/s, so ∂T/∂t is not zero). The triangulation is therefore
//! repaired from the previous step's, as in a run, not rebuilt; the rebuild and repair counts are
//! printed at the end of each group.
//!
//! `pair_barrier` (N = 1 000, 10 000) times one step of the robot–robot safety filter on the
//! same setup, to compare with `step_tvd_d1_uniform`.
use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use herd_core::domain::ladder_rest_positions;
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{
    Aabb2, DomainView, Mesh, Obstacle, ObstacleShape, SafetyConfig, SafetyMode, Vec2, World, ladder_meshes,
};
use herd_followers::{Coverage, DensityConfig, DensityKind, FollowersConfig, GaussianComponentConfig, LeaderBodies};
use rand::Rng;
use spade::{DelaunayTriangulation, Point2, Triangulation};
use std::hint::black_box;
use std::time::{Duration, Instant};

const OMEGA_RAD_S: f64 = 0.1;
const DT_S: f64 = 0.005;

struct Setup {
    positions: Vec<Vec2>,
    velocities: Vec<Vec2>,
    meshes: Vec<Mesh>,
    spacing: f64,
    centre: Vec2,
}

impl Setup {
    fn new(n: usize) -> Self {
        let s = (n as f64 / 20.0).sqrt();
        let spacing = 2.0 * s;
        let positions = ladder_rest_positions(12, Vec2::new(3.0, -2.0), 0.3, spacing);
        // A slow rigid rotation so that ∂T/∂t is not trivially zero.
        let centre = Vec2::new(3.0, -2.0);
        let mut me = Self { positions, velocities: Vec::new(), meshes: ladder_meshes(12), spacing, centre };
        me.set_velocities();
        me
    }
    fn set_velocities(&mut self) {
        let c = self.centre;
        self.velocities = self.positions.iter().map(|p| Vec2::new(-(p.y - c.y), p.x - c.x) * OMEGA_RAD_S).collect();
    }
    /// The rigid rotation by ω·dt about the centre.
    fn turn(&mut self, dt_s: f64) {
        let (s, c) = (OMEGA_RAD_S * dt_s).sin_cos();
        for p in &mut self.positions {
            let d = *p - self.centre;
            *p = self.centre + Vec2::new(c * d.x - s * d.y, s * d.x + c * d.y);
        }
        self.set_velocities();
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

fn coverage(n: usize, law: &str, gaussian: bool, setup: &Setup) -> Coverage {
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
    // No speed limit: the far end of a 200 m ladder turning at 0.1 rad/s moves at 20 m/s.
    let cfg = FollowersConfig {
        count: n,
        law: law.into(),
        density,
        max_speed_mps: f64::INFINITY,
        ..FollowersConfig::default()
    };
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
        let steps: [(&str, &str, bool, bool); 4] = [
            ("step_tvd_d1_uniform", "tvd-d1", false, true),
            ("step_tvd_c_uniform", "tvd-c", false, n == 1_000 || n == 10_000),
            ("step_tvd_d1_gaussian", "tvd-d1", true, n == 1_000 || n == 10_000),
            ("step_lloyd_uniform", "lloyd", false, n == 1_000 || n == 10_000),
        ];
        for (name, law, gaussian, run) in steps {
            if !run {
                continue;
            }
            let mut setup = Setup::new(n);
            let mut cov = coverage(n, law, gaussian, &setup);
            let open =
                World::new(Aabb2::new(Vec2::new(-1e6, -1e6), Vec2::new(1e6, 1e6)), Vec::new()).expect("valid world");
            group.bench_function(BenchmarkId::new(name, n), |b| {
                b.iter(|| {
                    let e_c = cov.update(&setup.view()).map(|r| r.metrics.e_c);
                    cov.advance(DT_S, &open).expect("finite step");
                    setup.turn(DT_S);
                    black_box(e_c)
                })
            });
            let (rebuilds, repairs) = cov.cells().triangulation_counts();
            eprintln!("{name} N={n}: triangulation rebuilds {rebuilds}, repairs {repairs}");
        }
        if n == 1_000 || n == 10_000 {
            pair_barrier(&mut group, n);
        }
        group.finish();
    }
}

/// A crowd-20k-like body: 30 leaders at rest (14 meshes, 14 m × 1 m), followers at
/// 1 430 per m² for N = 20 000, `tvd-d1`, the default speed limit and filter keys, and three
/// posts (two circles, a rotated rectangle): `squeeze` has them overlap the body's sides by
/// 0.25 m (the leaders squeezing past: a third of the followers within 0.35 m of a post,
/// ~0.5 % held at one), `beside` 0.3 m off its sides (sensed, never filtered), `open` none.
struct Crowd {
    domain: Setup,
    worlds: [(&'static str, World); 3],
}

impl Crowd {
    const LEADERS: usize = 30;
    const DT_S: f64 = 0.001;
    const STEPS_PER_UPDATE: usize = 5;

    fn new() -> Self {
        let positions = ladder_rest_positions(Self::LEADERS, Vec2::zeros(), 0.0, 1.0);
        let domain = Setup {
            velocities: vec![Vec2::zeros(); Self::LEADERS],
            positions,
            meshes: ladder_meshes(Self::LEADERS),
            spacing: 1.0,
            centre: Vec2::zeros(),
        };
        // `gap`: how far each post is from the body's side (negative: overlap), metres.
        let world = |gap: Option<f64>| {
            let circle = |c: [f64; 2], r: f64| ObstacleShape::Circle { center: Vec2::new(c[0], c[1]), radius: r };
            let shapes = gap.map_or_else(Vec::new, |gap| {
                vec![
                    circle([-3.0, 0.5 + 1.0 + gap], 1.0),
                    circle([-8.0, -0.5 - 1.2 - gap], 1.2),
                    // Its lowest corner is 0.97 m below its centre.
                    ObstacleShape::Rectangle {
                        center: Vec2::new(-12.0, 0.5 + 0.97 + gap),
                        half_extents: Vec2::new(1.5, 0.6),
                        rotation_rad: -15f64.to_radians(),
                    },
                ]
            });
            let obstacles = shapes.into_iter().map(|s| Obstacle::new(s).expect("valid obstacle")).collect();
            World::new(Aabb2::new(Vec2::new(-18.0, -9.0), Vec2::new(42.0, 9.0)), obstacles).expect("valid world")
        };
        let worlds = [("squeeze", world(Some(-0.25))), ("beside", world(Some(0.3))), ("open", world(None))];
        Self { domain, worlds }
    }

    fn coverage(&self, n: usize) -> Coverage {
        let cfg = FollowersConfig { count: n, ..FollowersConfig::default() };
        Coverage::new(&cfg, &self.domain.view(), &mut seeded_stream(0, Stream::FollowerInit))
            .expect("valid bench setup")
    }
}

/// One coverage period of a run (`update`, then 5 advances of 1 ms) and the advances alone,
/// on the [`Crowd`] body in each of its worlds.
fn crowd(c: &mut Criterion) {
    let sizes: Vec<usize> = match std::env::var("HERD_CROWD_SIZES") {
        Ok(s) => s.split(',').filter_map(|x| x.trim().parse().ok()).collect(),
        Err(_) => vec![2_000, 20_000],
    };
    let crowd = Crowd::new();
    for &n in &sizes {
        let mut group = c.benchmark_group(format!("crowd{n}"));
        configure(&mut group, n);
        for (name, world) in &crowd.worlds {
            let mut cov = crowd.coverage(n);
            group.bench_function(BenchmarkId::new(format!("period_{name}"), n), |b| {
                b.iter(|| {
                    let e_c = cov.update(&crowd.domain.view()).map(|r| r.metrics.e_c);
                    for _ in 0..Crowd::STEPS_PER_UPDATE {
                        advance(&mut cov, Crowd::DT_S, world);
                    }
                    black_box(e_c)
                })
            });
            let mut cov = crowd.coverage(n);
            group.bench_function(BenchmarkId::new(format!("advance_{name}"), n), |b| {
                b.iter_custom(|iters| {
                    let mut spent = Duration::ZERO;
                    for k in 0..iters {
                        if k.is_multiple_of(Crowd::STEPS_PER_UPDATE as u64) {
                            cov.update(&crowd.domain.view()).expect("update");
                        }
                        let started = Instant::now();
                        advance(&mut cov, Crowd::DT_S, world);
                        spent += started.elapsed();
                    }
                    spent
                })
            });
        }
        group.finish();
    }
}

/// `pair_barrier`: one step of the robot–robot filter (`safety.mode = "barrier"`, radius
/// 0.01 m, margin 0.005 m, γ = 0.5) on the `step_tvd_d1_uniform` setup, the ladder's leaders
/// (radius 0.1 m) included: the timed part is `advance_among` alone (grids, one QP per
/// follower, the move, the exact clearances after it); the `tvd-d1` update that gives the
/// commands and the ladder's turn run untimed before each step. The budget: at most
/// one `step_tvd_d1_uniform`.
fn pair_barrier(group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>, n: usize) {
    let mut setup = Setup::new(n);
    let cfg = FollowersConfig {
        count: n,
        law: "tvd-d1".into(),
        max_speed_mps: f64::INFINITY,
        radius_m: 0.01,
        ..FollowersConfig::default()
    };
    let mut cov = Coverage::new(&cfg, &setup.view(), &mut seeded_stream(0, Stream::FollowerInit)).expect("valid setup");
    let safety = SafetyConfig { mode: SafetyMode::Barrier, margin_m: 0.005, gamma: 0.5 };
    cov.set_safety(&safety).expect("valid safety");
    let open = World::new(Aabb2::new(Vec2::new(-1e6, -1e6), Vec2::new(1e6, 1e6)), Vec::new()).expect("valid world");
    let (mut active, mut infeasible, mut steps) = (0, 0, 0);
    group.bench_function(BenchmarkId::new("pair_barrier", n), |b| {
        b.iter_custom(|iters| {
            let mut spent = Duration::ZERO;
            for _ in 0..iters {
                cov.update(&setup.view()).expect("update");
                let leaders = LeaderBodies {
                    positions_world: &setup.positions,
                    velocities_world: &setup.velocities,
                    radius_m: 0.1,
                };
                let started = Instant::now();
                let report = cov.advance_among(DT_S, &open, leaders).expect("finite step");
                spent += started.elapsed();
                (active, infeasible, steps) =
                    (active + report.safety_active, infeasible + report.infeasible, steps + 1);
                black_box(report);
                setup.turn(DT_S);
            }
            spent
        })
    });
    eprintln!("pair_barrier N={n}: {steps} steps, changed commands {active}, infeasible {infeasible}");
}

fn advance(cov: &mut Coverage, dt_s: f64, world: &World) {
    cov.advance(dt_s, world).expect("finite step");
}

criterion_group!(benches, bench, crowd);
criterion_main!(benches);
