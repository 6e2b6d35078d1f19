//! Whole-pipeline tests: every planner through `plan_reference`, on the paper's world, on
//! worlds that must fail, and on random worlds.

use super::*;
use crate::test_util::{BUNDLED, PaperCase, bundled, paper, rect, v};
use herd_core::{Aabb2, Blocked, GridError, Obstacle, ObstacleShape, SmoothingError, SmoothingStop, Unreachable};
use proptest::prelude::*;

/// The built-in kinds.
fn kinds() -> Vec<String> {
    PlannerRegistry::builtin().kinds().into_iter().map(str::to_owned).collect()
}

/// The built-in planners that search the occupancy grid.
const GRID_KINDS: [&str; 3] = ["potential-field", "dijkstra", "a-star"];

/// The built-in planners that sample the exact geometry.
const SAMPLING_KINDS: [&str; 2] = ["rrt-star", "prm"];

/// True for the error a sampling planner gives when its budget ran out.
fn is_budget_error(e: &PlanError, kind: &str) -> bool {
    match e {
        PlanError::Planner { kind: k, source } => {
            k == kind && source.downcast_ref::<SampleBudgetExhausted>().is_some_and(|b| b.kind == kind)
        }
        _ => false,
    }
}

/// The properties every planned reference must have, checked independently of the planner's
/// own check: exact ends, point clearance on a 1 mm sampling, inside the bounds, and a planner
/// polyline whose every segment keeps the clearance.
fn assert_reference_ok(world: &World, cfg: &PlannerConfig, start: Vec2, goal: Vec2, r: &PlannedReference) {
    let path = r.trajectory.path();
    assert_eq!(path.start(), start);
    assert_eq!(path.end(), goal);
    assert_eq!(r.grid_path.first(), Some(&start));
    assert_eq!(r.grid_path.last(), Some(&goal));
    assert_eq!(r.waypoints.first(), Some(&start));
    assert_eq!(r.waypoints.last(), Some(&goal));
    for w in r.grid_path.windows(2) {
        assert!(world.segment_is_clear(w[0], w[1], cfg.clearance_m), "planner segment {w:?} not clear");
    }
    assert!(r.min_clearance_m >= cfg.clearance_m, "{}", r.min_clearance_m);
    for (s, q) in path.sample(1e-3) {
        assert!(world.bounds().contains(q), "σ = {s}: {q:?} outside the bounds");
        let d = world.distance(q);
        assert!(d >= cfg.clearance_m - 1e-4, "σ = {s}: {q:?} only {d} m from an obstacle");
    }
    assert!(r.trajectory.duration_s().is_finite() && r.trajectory.duration_s() > 0.0);
    let end = r.trajectory.sample(r.trajectory.duration_s() + 1.0);
    assert!((end.position - goal).norm() < 1e-9);
}

fn with_kind(cfg: &PlannerConfig, kind: &str) -> PlannerConfig {
    PlannerConfig { kind: kind.to_owned(), ..cfg.clone() }
}

#[test]
fn all_planners_succeed_on_the_paper_world() {
    let PaperCase { cfg, world, start, goal } = paper();
    let mut lengths = vec![];
    for kind in kinds() {
        let cfg = with_kind(&cfg, &kind);
        let r = plan_reference(&cfg, &world, start, goal).unwrap_or_else(|e| panic!("{kind}: {e}"));
        assert_reference_ok(&world, &cfg, start, goal, &r);
        let len: f64 = r.grid_path.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        lengths.push(len);
        // The straight line is 20 m; the path must not wander far from it.
        assert!(r.trajectory.path().length() < 24.0, "{kind}: {}", r.trajectory.path().length());
    }
    // Dijkstra and A* find grid paths of the same length.
    assert!((lengths[1] - lengths[2]).abs() < 1e-9, "{lengths:?}");
}

#[test]
fn paper_potential_field_descends_without_escape_and_weaves() {
    let PaperCase { cfg, world, start, goal } = paper();
    let planner = PotentialFieldPlanner::from_config(&cfg).unwrap();
    let run = planner.run(&PlanningProblem { world: &world, start, goal, clearance_m: cfg.clearance_m }).unwrap();
    assert_eq!(run.escapes, 0);
    // The repulsion pushes the path off the straight line somewhere.
    assert!(run.polyline.iter().any(|p| p.y.abs() > 0.1));
}

fn small_cfg() -> PlannerConfig {
    PlannerConfig { resolution_m: 0.1, clearance_m: 0.5, ..PlannerConfig::default() }
}

/// What each grid planner says; the sampling planners, which cannot prove that no path
/// exists, must say that their budget ran out.
fn unreachable_cause(cfg: &PlannerConfig, world: &World, start: Vec2, goal: Vec2) -> Vec<Unreachable> {
    for kind in SAMPLING_KINDS {
        let cfg = PlannerConfig { max_samples: 300, ..with_kind(cfg, kind) };
        let e = plan_reference(&cfg, world, start, goal).unwrap_err();
        assert!(is_budget_error(&e, kind), "{kind}: expected the budget error, got {e}");
    }
    GRID_KINDS
        .into_iter()
        .map(|kind| match plan_reference(&with_kind(cfg, kind), world, start, goal) {
            Err(PlanError::Unreachable { cause, .. }) => cause,
            other => panic!("{kind}: expected Unreachable, got {other:?}"),
        })
        .collect()
}

#[test]
fn wall_across_the_world_is_unreachable() {
    let world = World::new(Aabb2::new(v(0.0, 0.0), v(10.0, 6.0)), vec![rect(5.0, 3.0, 0.2, 3.5)]).unwrap();
    for cause in unreachable_cause(&small_cfg(), &world, v(1.0, 3.0), v(9.0, 3.0)) {
        assert_eq!(cause, Unreachable::WalledOff);
        assert!(cause.to_string().contains("wall"), "{cause}");
    }
}

fn gap_world(gap_m: f64) -> World {
    // Two blocks leave a vertical gap of `gap_m` around y = 3.
    let h = 0.5 * (6.0 - gap_m);
    World::new(
        Aabb2::new(v(0.0, 0.0), v(10.0, 6.0)),
        vec![rect(5.0, 0.5 * h - 1.0, 0.3, 0.5 * h + 1.0), rect(5.0, 6.0 - 0.5 * h + 1.0, 0.3, 0.5 * h + 1.0)],
    )
    .unwrap()
}

#[test]
fn gap_narrower_than_twice_the_clearance_is_too_narrow() {
    let cfg = small_cfg();
    let world = gap_world(2.0 * cfg.clearance_m - 0.1);
    for cause in unreachable_cause(&cfg, &world, v(1.0, 3.0), v(9.0, 3.0)) {
        assert!(matches!(cause, Unreachable::TooNarrow { .. }), "{cause}");
        assert!(cause.to_string().contains("too narrow for the clearance"), "{cause}");
    }
}

#[test]
fn gap_wider_than_the_grid_inflation_is_passed_by_every_planner() {
    let cfg = small_cfg();
    let world = gap_world(2.0 * (cfg.clearance_m + cfg.margin_m) + 2.0 * cfg.resolution_m);
    for kind in kinds() {
        let cfg = with_kind(&cfg, &kind);
        let r = plan_reference(&cfg, &world, v(1.0, 3.0), v(9.0, 3.0)).unwrap_or_else(|e| panic!("{kind}: {e}"));
        assert_reference_ok(&world, &cfg, v(1.0, 3.0), v(9.0, 3.0), &r);
    }
}

#[test]
fn blocked_start_and_goal_are_reported_with_reasons() {
    let world = World::new(Aabb2::new(v(0.0, 0.0), v(10.0, 6.0)), vec![rect(5.0, 3.0, 1.0, 1.0)]).unwrap();
    for kind in kinds() {
        let cfg = with_kind(&small_cfg(), &kind);
        let plan = |s, g| plan_reference(&cfg, &world, s, g).unwrap_err();
        let e = plan(v(5.0, 3.0), v(9.0, 3.0));
        assert!(matches!(e, PlanError::StartBlocked { reason: Blocked::InsideObstacle { obstacle: 0 }, .. }), "{e}");
        assert!(e.to_string().contains("inside obstacle 0"), "{e}");
        let e = plan(v(3.8, 3.0), v(9.0, 3.0));
        assert!(matches!(e, PlanError::StartBlocked { reason: Blocked::TooClose { obstacle: 0, .. }, .. }), "{e}");
        assert!(e.to_string().contains("closer than clearance_m = 0.5"), "{e}");
        let e = plan(v(1.0, 3.0), v(11.0, 3.0));
        assert!(matches!(e, PlanError::GoalBlocked { reason: Blocked::OutsideBounds { .. }, .. }), "{e}");
        assert!(e.to_string().contains("outside the bounds [0, 10] × [0, 6]"), "{e}");
        let e = plan(v(1.0, 3.0), v(6.2, 3.0));
        assert!(matches!(e, PlanError::GoalBlocked { reason: Blocked::TooClose { .. }, .. }), "{e}");
        let e = plan(v(1.0, f64::NAN), v(9.0, 3.0));
        assert!(matches!(e, PlanError::StartBlocked { reason: Blocked::NonFinite, .. }), "{e}");
        let e = plan(v(1.0, 3.0), v(1.0, 3.0));
        assert!(matches!(e, PlanError::GoalBlocked { reason: Blocked::CoincidesWithStart { .. }, .. }), "{e}");
    }
}

#[test]
fn invalid_config_is_an_error_not_a_panic() {
    let world = World::new(Aabb2::new(v(0.0, 0.0), v(10.0, 6.0)), vec![]).unwrap();
    let cfg = PlannerConfig { resolution_m: 0.0, ..small_cfg() };
    let e = plan_reference(&cfg, &world, v(1.0, 1.0), v(9.0, 5.0)).unwrap_err().to_string();
    assert!(e.contains("[planner]") && e.contains("key `resolution_m`") && e.contains("got 0"), "{e}");
    let cfg = PlannerConfig { resolution_m: 1e-4, ..small_cfg() };
    let e = plan_reference(&cfg, &world, v(1.0, 1.0), v(9.0, 5.0)).unwrap_err();
    assert!(matches!(e, PlanError::Grid(GridError::TooLarge { max_cells: MAX_GRID_CELLS, .. })), "{e}");
    assert!(e.to_string().contains("a 100000×60000 grid (6000000000 cells)"), "{e}");
}

#[test]
fn start_and_goal_in_the_same_cell_still_give_an_exact_path() {
    let world = World::new(Aabb2::new(v(0.0, 0.0), v(10.0, 6.0)), vec![]).unwrap();
    for kind in kinds() {
        let cfg = with_kind(&small_cfg(), &kind);
        let (s, g) = (v(5.01, 3.01), v(5.06, 3.03));
        let r = plan_reference(&cfg, &world, s, g).unwrap();
        assert_reference_ok(&world, &cfg, s, g, &r);
    }
}

fn obstacle_strategy() -> impl Strategy<Value = Obstacle> {
    prop_oneof![
        (1.5..10.5f64, 0.0..8.0f64, 0.2..1.5f64).prop_map(|(x, y, r)| Obstacle::new(ObstacleShape::Circle {
            center: v(x, y),
            radius: r
        })
        .unwrap()),
        (1.5..10.5f64, 0.0..8.0f64, 0.1..1.2f64, 0.1..1.2f64, 0.0..std::f64::consts::PI).prop_map(
            |(x, y, hx, hy, a)| {
                Obstacle::new(ObstacleShape::Rectangle { center: v(x, y), half_extents: v(hx, hy), rotation_rad: a })
                    .unwrap()
            }
        ),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn random_world_paths_are_collision_free_and_exact_at_the_ends(
        obstacles in proptest::collection::vec(obstacle_strategy(), 1..10),
        kind in 0usize..5,
        sy in 1.0..7.0f64,
        gy in 1.0..7.0f64,
    ) {
        let world = World::new(Aabb2::new(v(0.0, 0.0), v(12.0, 8.0)), obstacles).unwrap();
        let cfg = PlannerConfig {
            kind: kinds()[kind].clone(),
            resolution_m: 0.1,
            clearance_m: 0.4,
            max_samples: 800,
            seed: kind as u64,
            ..PlannerConfig::default()
        };
        let (start, goal) = (v(1.0, sy), v(11.0, gy));
        match plan_reference(&cfg, &world, start, goal) {
            Ok(r) => assert_reference_ok(&world, &cfg, start, goal, &r),
            Err(e) => prop_assert!(
                matches!(e, PlanError::Unreachable { .. } | PlanError::StartBlocked { .. } | PlanError::GoalBlocked { .. })
                    || is_budget_error(&e, &cfg.kind),
                "unexpected error {e}"
            ),
        }
    }

    #[test]
    fn grid_planner_vertices_keep_the_inflation_radius(
        obstacles in proptest::collection::vec(obstacle_strategy(), 1..10),
        astar in proptest::bool::ANY,
    ) {
        let world = World::new(Aabb2::new(v(0.0, 0.0), v(12.0, 8.0)), obstacles).unwrap();
        let cfg = PlannerConfig { resolution_m: 0.1, clearance_m: 0.4, ..PlannerConfig::default() };
        let heuristic = if astar { Heuristic::Octile } else { Heuristic::Zero };
        let planner = GridSearchPlanner::from_config(&cfg, heuristic).unwrap();
        let problem = PlanningProblem { world: &world, start: v(1.0, 4.0), goal: v(11.0, 4.0), clearance_m: 0.4 };
        if let Ok(path) = planner.plan(&problem) {
            let d = inflation_radius(cfg.clearance_m, cfg.margin_m, cfg.resolution_m);
            for p in &path[1..path.len() - 1] {
                prop_assert!(world.distance(*p) >= d, "{p:?}");
            }
            for w in path.windows(2) {
                prop_assert!(world.segment_distance(w[0], w[1]) >= cfg.clearance_m);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn sampling_planner_paths_on_random_worlds_keep_the_clearance_exactly(
        obstacles in proptest::collection::vec(obstacle_strategy(), 1..12),
        prm in proptest::bool::ANY,
        seed in 0u64..1_000_000,
        sy in 1.0..7.0f64,
        gy in 1.0..7.0f64,
    ) {
        let world = World::new(Aabb2::new(v(0.0, 0.0), v(12.0, 8.0)), obstacles).unwrap();
        let kind = SAMPLING_KINDS[usize::from(prm)];
        let cfg = PlannerConfig { kind: kind.into(), clearance_m: 0.3, max_samples: 600, seed, ..PlannerConfig::default() };
        let problem = PlanningProblem { world: &world, start: v(0.5, sy), goal: v(11.5, gy), clearance_m: cfg.clearance_m };
        match planner_from_config(&cfg).unwrap().plan(&problem) {
            Ok(path) => {
                prop_assert_eq!((path[0], path[path.len() - 1]), (problem.start, problem.goal));
                for w in path.windows(2) {
                    prop_assert!(world.bounds().contains(w[0]) && world.bounds().contains(w[1]));
                    let d = world.segment_distance(w[0], w[1]);
                    prop_assert!(d >= cfg.clearance_m && d > 0.0, "{:?} at {}", w, d);
                }
            }
            Err(e) => prop_assert!(
                matches!(e, PlanError::StartBlocked { .. } | PlanError::GoalBlocked { .. }) || is_budget_error(&e, kind),
                "unexpected error {e}"
            ),
        }
    }
}

#[test]
fn smoothing_relaxation_restores_clearance_where_the_spline_bows_into_an_obstacle() {
    // Found by the random-world property test: the spline through the shortcut waypoints
    // passes the disk closer than the clearance, and knots must be put back.
    let disk = Obstacle::new(ObstacleShape::Circle { center: v(8.929, 5.050), radius: 0.4427 }).unwrap();
    let world = World::new(Aabb2::new(v(0.0, 0.0), v(12.0, 8.0)), vec![disk]).unwrap();
    let cfg =
        PlannerConfig { kind: "dijkstra".into(), resolution_m: 0.1, clearance_m: 0.4, ..PlannerConfig::default() };
    let (start, goal) = (v(1.0, 6.909), v(11.0, 2.139));
    let r = plan_reference(&cfg, &world, start, goal).unwrap();
    assert_reference_ok(&world, &cfg, start, goal, &r);
    let s = smooth(&cfg, &world, &r.grid_path).unwrap();
    assert!(s.refinements >= 1, "the case no longer exercises relaxation");
    // Without relaxation the first fit violates the clearance.
    let no_relax = PlannerConfig { max_smoothing_iterations: 0, ..cfg };
    let e = smooth(&no_relax, &world, &r.grid_path).unwrap_err();
    assert!(
        matches!(
            e,
            PlanError::Smoothing(SmoothingError::ClearanceNotReached { stop: SmoothingStop::MaxIterations, .. })
        ),
        "{e}"
    );
    assert!(e.to_string().contains("max_smoothing_iterations reached: after 0 refinements"), "{e}");
}

/// A caller's planner: the straight segment (valid in an empty world).
#[derive(Debug)]
struct Straight {
    name: String,
}

impl PathPlanner for Straight {
    fn kind(&self) -> &str {
        &self.name
    }

    fn plan(&self, problem: &PlanningProblem<'_>) -> Result<Vec<Vec2>, PlanError> {
        Ok(vec![problem.start, problem.goal])
    }
}

#[test]
fn a_registered_planner_goes_through_the_shared_smoothing_and_time_law() {
    let world = World::new(Aabb2::new(v(0.0, 0.0), v(10.0, 6.0)), vec![]).unwrap();
    let (start, goal) = (v(1.0, 1.0), v(9.0, 5.0));
    let mut registry = PlannerRegistry::builtin();
    registry.register("straight", |cfg: &PlannerConfig| Ok(Box::new(Straight { name: cfg.kind.clone() })));
    let cfg = with_kind(&small_cfg(), "straight");
    let r = plan_reference_in(&registry, &cfg, &world, start, goal).unwrap();
    assert_reference_ok(&world, &cfg, start, goal, &r);
    assert_eq!(r.grid_path, vec![start, goal]);
    assert!((r.trajectory.path().length() - (goal - start).norm()).abs() < 1e-9);
    // The same through the planner object, and the built-ins are unknown to it only by name.
    let direct = plan_reference_with(&Straight { name: "straight".into() }, &cfg, &world, start, goal).unwrap();
    assert_eq!(direct, r);
    let e = plan_reference(&cfg, &world, start, goal).unwrap_err();
    assert!(e.to_string().contains("unknown planner kind \"straight\""), "{e}");
    // A built-in through the registry is exactly plan_reference.
    let astar = with_kind(&small_cfg(), "a-star");
    assert_eq!(
        plan_reference_in(&registry, &astar, &world, start, goal).unwrap(),
        plan_reference(&astar, &world, start, goal).unwrap()
    );
}

// --- The sampling planners (`rrt-star`, `prm`) ---

/// Length of a polyline, metres.
fn polyline_length(path: &[Vec2]) -> f64 {
    path.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

#[test]
fn sampling_planners_give_the_same_path_for_the_same_seed() {
    let PaperCase { cfg, world, start, goal } = paper();
    for kind in SAMPLING_KINDS {
        let plan = |seed| {
            let cfg = PlannerConfig { seed, ..with_kind(&cfg, kind) };
            let planner = planner_from_config(&cfg).unwrap();
            let raw = planner.plan(&PlanningProblem { world: &world, start, goal, clearance_m: cfg.clearance_m });
            (raw.unwrap(), plan_reference(&cfg, &world, start, goal).unwrap())
        };
        let (raw_a, a) = plan(1);
        let (raw_b, b) = plan(1);
        assert_eq!(raw_a, raw_b, "{kind}");
        assert_eq!(a, b, "{kind}");
        // Another seed draws other samples, so (almost surely) another polyline.
        let (raw_c, _) = plan(2);
        assert_ne!(raw_a, raw_c, "{kind}");
    }
}

#[test]
fn sampling_planner_paths_keep_the_clearance_on_the_exact_geometry() {
    let PaperCase { cfg, world, start, goal } = paper();
    for kind in SAMPLING_KINDS {
        let cfg = with_kind(&cfg, kind);
        let r = plan_reference(&cfg, &world, start, goal).unwrap_or_else(|e| panic!("{kind}: {e}"));
        assert_reference_ok(&world, &cfg, start, goal, &r);
        // Start and goal are far from the obstacles, so every segment keeps clearance + margin.
        for w in r.grid_path.windows(2) {
            let d = world.segment_distance(w[0], w[1]);
            assert!(d >= cfg.clearance_m + cfg.margin_m, "{kind}: segment {w:?} at {d} m");
        }
    }
}

#[test]
fn sampling_planners_are_within_5_percent_of_astar_on_the_bundled_scenarios_for_three_seeds() {
    for (name, _) in BUNDLED {
        let PaperCase { cfg, world, start, goal } = bundled(name);
        let astar = plan_reference(&with_kind(&cfg, "a-star"), &world, start, goal)
            .unwrap_or_else(|e| panic!("{name}: a-star: {e}"));
        let astar_m = astar.trajectory.path().length();
        for (kind, seed) in SAMPLING_KINDS.into_iter().flat_map(|k| (1..=3).map(move |s| (k, s))) {
            let cfg = PlannerConfig { seed, ..with_kind(&cfg, kind) };
            let r = plan_reference(&cfg, &world, start, goal)
                .unwrap_or_else(|e| panic!("{name}: {kind}, seed {seed}: {e}"));
            assert_reference_ok(&world, &cfg, start, goal, &r);
            let length_m = r.trajectory.path().length();
            assert!(
                length_m <= 1.05 * astar_m,
                "{name}: {kind}, seed {seed}: {length_m:.3} m vs a-star {astar_m:.3} m ({:+.2} %)",
                100.0 * (length_m / astar_m - 1.0)
            );
        }
    }
}

/// A maze of four thin walls across a 20 m × 10 m world, each with one 1 m gap, alternately
/// low and high: with 0.3 m clearance (and 0.03 m margin) each gap leaves a free passage of
/// 0.34 m, a narrow passage for a sampling planner.
fn maze() -> (World, PlannerConfig, Vec2, Vec2) {
    let gap_m = 1.0;
    let mut walls = Vec::new();
    for (i, x) in [4.0, 8.0, 12.0, 16.0].into_iter().enumerate() {
        let gap_y = if i % 2 == 0 { 2.0 } else { 8.0 };
        let (lo, hi) = (gap_y - 0.5 * gap_m, gap_y + 0.5 * gap_m);
        walls.push(rect(x, 0.5 * lo, 0.1, 0.5 * lo));
        walls.push(rect(x, 0.5 * (hi + 10.0), 0.1, 0.5 * (10.0 - hi)));
    }
    let world = World::new(Aabb2::new(v(0.0, 0.0), v(20.0, 10.0)), walls).unwrap();
    let cfg = PlannerConfig { clearance_m: 0.3, seed: 1, ..PlannerConfig::default() };
    (world, cfg, v(1.0, 5.0), v(19.0, 5.0))
}

#[test]
fn narrow_passage_maze_is_solved_within_the_sample_budget() {
    let (world, cfg, start, goal) = maze();
    // 8 000 samples solved it for each of seeds 1 to 20 when this test was written (the
    // default 3 000: 15 of 20 for rrt-star, 18 of 20 for prm).
    for (kind, seed) in SAMPLING_KINDS.into_iter().flat_map(|k| (1..=3).map(move |s| (k, s))) {
        let cfg = PlannerConfig { max_samples: 10_000, seed, ..with_kind(&cfg, kind) };
        let r = plan_reference(&cfg, &world, start, goal).unwrap_or_else(|e| panic!("{kind}, seed {seed}: {e}"));
        assert_reference_ok(&world, &cfg, start, goal, &r);
        // Through all four gaps: at least the zigzag's straight legs.
        let zigzag = polyline_length(&[start, v(4.0, 2.0), v(8.0, 8.0), v(12.0, 2.0), v(16.0, 8.0), goal]);
        assert!(r.trajectory.path().length() >= zigzag - 1.0, "{kind}");
    }
}

#[test]
fn an_exhausted_sample_budget_is_a_clear_error() {
    let (world, cfg, start, goal) = maze();
    for kind in SAMPLING_KINDS {
        let cfg = PlannerConfig { max_samples: 50, ..with_kind(&cfg, kind) };
        let e = plan_reference(&cfg, &world, start, goal).unwrap_err();
        assert!(is_budget_error(&e, kind), "{kind}: {e}");
        let other = if kind == "prm" { "neighbours" } else { "step_m" };
        let message = e.to_string();
        assert!(
            message.starts_with(&format!(
                "planner `{kind}` failed: no path found within planner.max_samples = 50 samples"
            )) && message.ends_with(&format!("raise planner.max_samples or planner.{other}")),
            "{message}"
        );
    }
}
