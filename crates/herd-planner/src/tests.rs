//! Whole-pipeline tests: every planner through `plan_reference`, on the paper's world, on
//! worlds that must fail, and on random worlds.

use super::*;
use herd_core::{Aabb2, GoalConfig, Obstacle, ObstacleShape, StartConfig, WorldConfig};
use proptest::prelude::*;

fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

/// The parts of `scenarios/paper.toml` this layer reads (other sections are ignored).
#[derive(serde::Deserialize)]
struct PaperScenario {
    world: WorldConfig,
    start: StartConfig,
    goal: GoalConfig,
    planner: PlannerConfig,
}

fn paper() -> (PlannerConfig, World, Vec2, Vec2) {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.toml")).unwrap();
    let s: PaperScenario = toml::from_str(&text).unwrap();
    s.planner.validate().unwrap();
    (s.planner, s.world.build().unwrap(), s.start.pose().unwrap().position, s.goal.point().unwrap())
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
    let (cfg, world, start, goal) = paper();
    let mut lengths = vec![];
    for kind in planner_kinds() {
        let cfg = with_kind(&cfg, kind);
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
    let (cfg, world, start, goal) = paper();
    let planner = PotentialFieldPlanner::from_config(&cfg).unwrap();
    let run = planner.run(&PlanningProblem { world: &world, start, goal, clearance_m: cfg.clearance_m }).unwrap();
    assert_eq!(run.escapes, 0);
    // The repulsion pushes the path off the straight line somewhere.
    assert!(run.polyline.iter().any(|p| p.y.abs() > 0.1));
}

fn rect(cx: f64, cy: f64, hx: f64, hy: f64) -> Obstacle {
    Obstacle::new(ObstacleShape::Rectangle { center: v(cx, cy), half_extents: v(hx, hy), rotation_rad: 0.0 }).unwrap()
}

fn small_cfg() -> PlannerConfig {
    PlannerConfig { resolution_m: 0.1, clearance_m: 0.5, ..PlannerConfig::default() }
}

fn unreachable_detail(cfg: &PlannerConfig, world: &World, start: Vec2, goal: Vec2) -> Vec<String> {
    planner_kinds()
        .into_iter()
        .map(|kind| match plan_reference(&with_kind(cfg, kind), world, start, goal) {
            Err(PlanError::Unreachable { detail, .. }) => detail,
            other => panic!("{kind}: expected Unreachable, got {other:?}"),
        })
        .collect()
}

#[test]
fn wall_across_the_world_is_unreachable() {
    let world = World::new(Aabb2::new(v(0.0, 0.0), v(10.0, 6.0)), vec![rect(5.0, 3.0, 0.2, 3.5)]).unwrap();
    for detail in unreachable_detail(&small_cfg(), &world, v(1.0, 3.0), v(9.0, 3.0)) {
        assert!(detail.contains("wall"), "{detail}");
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
    for detail in unreachable_detail(&cfg, &world, v(1.0, 3.0), v(9.0, 3.0)) {
        assert!(detail.contains("too narrow for the clearance"), "{detail}");
    }
}

#[test]
fn gap_wider_than_the_grid_inflation_is_passed_by_every_planner() {
    let cfg = small_cfg();
    let world = gap_world(2.0 * (cfg.clearance_m + cfg.margin_m) + 2.0 * cfg.resolution_m);
    for kind in planner_kinds() {
        let cfg = with_kind(&cfg, kind);
        let r = plan_reference(&cfg, &world, v(1.0, 3.0), v(9.0, 3.0)).unwrap_or_else(|e| panic!("{kind}: {e}"));
        assert_reference_ok(&world, &cfg, v(1.0, 3.0), v(9.0, 3.0), &r);
    }
}

#[test]
fn blocked_start_and_goal_are_reported_with_reasons() {
    let world = World::new(Aabb2::new(v(0.0, 0.0), v(10.0, 6.0)), vec![rect(5.0, 3.0, 1.0, 1.0)]).unwrap();
    for kind in planner_kinds() {
        let cfg = with_kind(&small_cfg(), kind);
        let plan = |s, g| plan_reference(&cfg, &world, s, g).unwrap_err();
        let e = plan(v(5.0, 3.0), v(9.0, 3.0));
        assert!(matches!(&e, PlanError::StartBlocked { reason, .. } if reason.contains("inside obstacle 0")), "{e}");
        let e = plan(v(3.8, 3.0), v(9.0, 3.0));
        assert!(matches!(&e, PlanError::StartBlocked { reason, .. } if reason.contains("clearance")), "{e}");
        let e = plan(v(1.0, 3.0), v(11.0, 3.0));
        assert!(matches!(&e, PlanError::GoalBlocked { reason, .. } if reason.contains("outside the bounds")), "{e}");
        let e = plan(v(1.0, 3.0), v(6.2, 3.0));
        assert!(matches!(&e, PlanError::GoalBlocked { reason, .. } if reason.contains("clearance")), "{e}");
        let e = plan(v(1.0, f64::NAN), v(9.0, 3.0));
        assert!(matches!(e, PlanError::StartBlocked { .. }), "{e}");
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
    assert!(matches!(&e, PlanError::Grid(m) if m.contains("100000×60000")), "{e}");
}

#[test]
fn start_and_goal_in_the_same_cell_still_give_an_exact_path() {
    let world = World::new(Aabb2::new(v(0.0, 0.0), v(10.0, 6.0)), vec![]).unwrap();
    for kind in planner_kinds() {
        let cfg = with_kind(&small_cfg(), kind);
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
        kind in 0usize..3,
        sy in 1.0..7.0f64,
        gy in 1.0..7.0f64,
    ) {
        let world = World::new(Aabb2::new(v(0.0, 0.0), v(12.0, 8.0)), obstacles).unwrap();
        let cfg = PlannerConfig { kind: planner_kinds()[kind].to_owned(), resolution_m: 0.1, clearance_m: 0.4, ..PlannerConfig::default() };
        let (start, goal) = (v(1.0, sy), v(11.0, gy));
        match plan_reference(&cfg, &world, start, goal) {
            Ok(r) => assert_reference_ok(&world, &cfg, start, goal, &r),
            Err(e) => prop_assert!(
                matches!(e, PlanError::Unreachable { .. } | PlanError::StartBlocked { .. } | PlanError::GoalBlocked { .. }),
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
        let planner: Box<dyn herd_core::PathPlanner> = if astar {
            Box::new(AStarPlanner::from_config(&cfg).unwrap())
        } else {
            Box::new(DijkstraPlanner::from_config(&cfg).unwrap())
        };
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
    assert!(matches!(&e, PlanError::Smoothing(m) if m.contains("max_smoothing_iterations")), "{e}");
}
