//! The outcomes of issue 11: `collided` (a robot or spring inside an obstacle, never reported
//! as success), `stalled` (no progress, with where and why), the governed reference and
//! `reference.csv`, and `sim.t_max_s = "auto"`.

use herd_core::{Obstacle, ObstacleShape, Vec2, World};
use herd_sim::outcome::{Collider, Outcome};
use herd_sim::world::WorldModel;
use herd_sim::{LoadedScenario, Simulation, parse_scenario};
use std::path::Path;

const OPEN: &str = r#"
name = "outcomes"
[world]
bounds = [[-4.0, -4.0], [14.0, 6.0]]
[start]
position = [0.0, 0.0]
[goal]
position = [10.0, 0.0]
[planner]
kind = "a-star"
[followers]
count = 8
[output]
every_s = 0.05
figures = false
replay = false
"#;

fn scenario(extra: &str) -> LoadedScenario {
    parse_scenario(&format!("{OPEN}{extra}"), Path::new("outcomes.toml")).unwrap()
}

/// A world in which a disk drops onto leader 3's position at t = 1 s (a moving obstacle the
/// leaders cannot avoid).
#[derive(Debug)]
struct DropAt {
    empty: World,
    with_disk: Option<World>,
    center: Vec2,
    dropped: bool,
}

impl WorldModel for DropAt {
    fn world(&self) -> &World {
        if self.dropped { self.with_disk.as_ref().unwrap() } else { &self.empty }
    }

    fn advance_to(&mut self, t_s: f64) -> bool {
        if !self.dropped && t_s >= 1.0 {
            let disk = Obstacle::new(ObstacleShape::Circle { center: self.center, radius: 0.3 }).unwrap();
            self.with_disk = Some(World::new(self.empty.bounds(), vec![disk]).unwrap());
            self.dropped = true;
            return true;
        }
        false
    }
}

fn dropping(s: &LoadedScenario, center: Vec2) -> Box<DropAt> {
    Box::new(DropAt { empty: s.world.clone(), with_disk: None, center, dropped: false })
}

#[test]
fn a_robot_inside_an_obstacle_ends_the_run_collided() {
    let s = scenario("");
    let mut sim = Simulation::builder(s.clone()).world_model(dropping(&s, Vec2::new(-1.0, -0.5))).build().unwrap();
    let outcome = sim.run_to_end().unwrap();
    let Outcome::Collided { first, max_penetration_m, .. } = outcome else { panic!("{outcome}") };
    assert!(first.t_s >= 1.0 && first.t_s <= 1.06, "{first:?}");
    assert!(matches!(first.what, Collider::Leader(_) | Collider::Spring(..) | Collider::Follower(_)), "{first:?}");
    assert!(*max_penetration_m > 0.0);
    let text = outcome.to_string();
    assert!(text.contains("inside obstacle world.obstacles[0]"), "{text}");
    let report = sim.finish().unwrap();
    assert_eq!(report.summary.status.as_str(), "collided");
    assert!(report.summary.metrics.max_penetration_m > 0.0);
}

#[test]
fn with_on_collision_record_the_run_goes_on_and_still_ends_collided() {
    let s = scenario("[sim]\non_collision = \"record\"\n");
    let mut sim = Simulation::builder(s.clone()).world_model(dropping(&s, Vec2::new(-1.0, -0.5))).build().unwrap();
    let outcome = sim.run_to_end().unwrap();
    let Outcome::Collided { then, times, .. } = outcome else { panic!("{outcome}") };
    assert!(*times > 1, "counted at several recorded times");
    let then = then.as_ref().expect("the run went on to an end of its own");
    assert!(matches!(**then, Outcome::GoalReached { .. }), "{then}");
    assert!(outcome.to_string().contains("the run went on"), "{outcome}");
    // Never success after a collision.
    assert_eq!(outcome.status().as_str(), "collided");
}

#[test]
fn a_body_that_cannot_pass_stalls_and_says_where() {
    // A wall across the whole world: no path? The planner finds none, so block the body
    // instead with a wall dropped in front of it after planning.
    let s = scenario("[sim]\nstall_s = 2.0\n");
    #[derive(Debug)]
    struct Wall(World);
    impl WorldModel for Wall {
        fn world(&self) -> &World {
            &self.0
        }
        fn advance_to(&mut self, _t_s: f64) -> bool {
            false
        }
    }
    let wall = Obstacle::new(ObstacleShape::Rectangle {
        center: Vec2::new(4.0, 1.0),
        half_extents: Vec2::new(0.25, 6.0),
        rotation_rad: 0.0,
    })
    .unwrap();
    let world = World::new(s.world.bounds(), vec![wall]).unwrap();
    let mut sim = Simulation::builder(s).world_model(Box::new(Wall(world))).build().unwrap();
    let outcome = sim.run_to_end().unwrap();
    let Outcome::Stalled(stall) = outcome else { panic!("{outcome}") };
    assert!(stall.head.x < 4.0 && stall.sigma_m < 4.0, "{stall:?}");
    let text = outcome.to_string();
    assert!(text.contains("no progress along the path for 2 s") && text.contains("m along the path"), "{text}");
    assert!(text.contains("world.obstacles[0]"), "{text}");
    assert_eq!(outcome.status().as_str(), "stalled");
    let report = sim.finish().unwrap();
    assert_eq!(report.summary.metrics.max_penetration_m, 0.0, "nothing went inside the wall");
}

#[test]
fn the_governed_reference_waits_and_the_timed_one_does_not() {
    // Both runs are held back by the same wall; the governed Γ stays within 2·e₀ of the
    // head, the timed one runs away.
    let wall = || {
        World::new(
            herd_core::Aabb2::new(Vec2::new(-4.0, -4.0), Vec2::new(14.0, 6.0)),
            vec![
                Obstacle::new(ObstacleShape::Rectangle {
                    center: Vec2::new(4.0, 1.0),
                    half_extents: Vec2::new(0.25, 6.0),
                    rotation_rad: 0.0,
                })
                .unwrap(),
            ],
        )
        .unwrap()
    };
    let lag_after = |mode: &str| {
        let s = scenario(&format!("[leaders]\nreference = \"{mode}\"\n[sim]\nstall_s = 100.0\nt_max_s = 16.0\n"));
        let mut sim =
            Simulation::builder(s).world_model(Box::new(herd_sim::world::StaticWorld(wall()))).build().unwrap();
        sim.run_until(16.0).unwrap();
        (sim.reference().position - sim.leaders().head_center()).norm()
    };
    let (governed, timed) = (lag_after("governed"), lag_after("timed"));
    assert!(governed <= 2.0 * 1.5 + 0.05, "governed lag {governed}");
    assert!(timed > 2.0 * governed, "timed lag {timed}, governed {governed}");
}

#[test]
fn reference_csv_lets_anyone_recompute_the_lag() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario("");
    let report = herd_sim::run_scenario(&s, dir.path(), herd_sim::RunMode::Full, &mut ()).unwrap();
    let read = |name: &str| std::fs::read_to_string(dir.path().join(name)).unwrap();
    let (reference, leaders, metrics) = (read("reference.csv"), read("leaders.csv"), read("metrics.csv"));
    assert_eq!(reference.lines().next(), Some("t,sigma,x,y,vx,vy"));
    assert!(metrics.lines().next().unwrap().ends_with(",reference_lag,min_follower_clearance,max_penetration"));
    let num = |s: &str| s.parse::<f64>().unwrap();
    let mut leader_rows = leaders.lines().skip(1).map(|l| l.split(',').map(num).collect::<Vec<f64>>());
    let mut worst: f64 = 0.0;
    for (r, m) in reference.lines().skip(1).zip(metrics.lines().skip(1)) {
        let r: Vec<f64> = r.split(',').map(num).collect();
        let m: Vec<&str> = m.split(',').collect();
        // Leaders 1 and 2 are the first two rows of each time.
        let (l1, l2) = (leader_rows.next().unwrap(), leader_rows.next().unwrap());
        for _ in 2..10 {
            leader_rows.next();
        }
        assert_eq!(l1[0], r[0]);
        let head = Vec2::new(0.5 * (l1[2] + l2[2]), 0.5 * (l1[3] + l2[3]));
        let lag = (Vec2::new(r[2], r[3]) - head).norm();
        worst = worst.max((lag - num(m[6])).abs());
    }
    assert!(worst < 1e-5, "lag recomputed from the CSV files differs by {worst}");
    assert!(report.summary.metrics.reference_lag_max_m > 0.0);
}

#[test]
fn an_auto_time_limit_follows_the_reference() {
    let s = scenario("");
    assert_eq!(s.config.sim.t_max_s, herd_sim::scenario::TimeLimit::Auto);
    let sim = Simulation::new(s).unwrap();
    let expected = 1.5 * sim.trajectory().duration_s() + 10.0;
    assert!((sim.t_max_s() - expected).abs() < 1e-12);
    assert!(herd_sim::scenario::TimeLimit::Seconds(7.0).seconds_for(100.0) == 7.0);
    let err = parse_scenario(&format!("{OPEN}[sim]\nt_max_s = \"soon\"\n"), Path::new("x.toml")).unwrap_err();
    assert!(err.to_string().contains("key `sim.t_max_s`") && err.to_string().contains("\"auto\""), "{err}");
}
