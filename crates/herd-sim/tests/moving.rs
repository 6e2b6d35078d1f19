//! Moving obstacles (issue 13, `velocity_mps` and `track`): the leaders and followers sense
//! them where they are at every step and never enter one whose speed they can outrun; a
//! faster one that hits the body ends `collided`, honestly; `obstacles.csv` records them.

use herd_sim::outcome::Outcome;
use herd_sim::run::{RunMode, run_scenario};
use herd_sim::{Simulation, load_scenario, parse_scenario};
use std::path::{Path, PathBuf};

fn traffic() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/traffic.toml")
}

#[test]
fn traffic_crossing_the_path_is_never_entered() {
    let mut scenario = load_scenario(&traffic()).unwrap();
    scenario.config.output.figures = false;
    scenario.config.output.replay = false;
    let mut sim = Simulation::new(scenario).unwrap();
    let mut closest = f64::INFINITY;
    loop {
        let ended = sim.step().unwrap();
        let world = sim.world();
        for p in sim.leader_positions().iter().chain(sim.follower_positions()) {
            assert!(!world.in_obstacle(*p), "a robot inside a moving obstacle at t = {}", sim.time_s());
            closest = closest.min(world.distance(*p));
        }
        if ended {
            break;
        }
    }
    assert!(matches!(sim.outcome(), Some(Outcome::GoalReached { .. })), "{:?}", sim.outcome());
    // The obstacles did come close: the filters had work to do.
    assert!(closest < 0.5, "closest approach {closest} m");
}

#[test]
fn obstacles_csv_records_the_moving_obstacles_where_they_are() {
    let mut scenario = load_scenario(&traffic()).unwrap();
    scenario.config.output.figures = false;
    scenario.config.output.replay = false;
    scenario.config.sim.t_max_s = herd_sim::scenario::TimeLimit::Seconds(12.0);
    let dir = tempfile::tempdir().unwrap();
    run_scenario(&scenario, dir.path(), RunMode::Full, &mut ()).unwrap();
    let text = std::fs::read_to_string(dir.path().join("obstacles.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,id,x,y,rotation_deg"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    // Two moving obstacles per recorded time.
    assert_eq!(rows.len() % 2, 0);
    let at = |t: f64, id: f64| rows.iter().find(|r| (r[0] - t).abs() < 1e-9 && r[1] == id).unwrap().clone();
    // The disk at 0.6 m/s downwards from (8, 5.5); the block on its track, rotated 30°.
    let disk = at(5.0, 0.0);
    assert!((disk[2] - 8.0).abs() < 1e-6 && (disk[3] - 2.5).abs() < 1e-6, "{disk:?}");
    let block = at(5.0, 1.0);
    assert!((block[3] - -2.5).abs() < 1e-6 && (block[4] - 30.0).abs() < 1e-6, "{block:?}");
    let held = at(12.0, 1.0);
    assert!((held[3] - 0.0).abs() < 1e-6, "held at the track's point between 10 and 14 s: {held:?}");
}

#[test]
fn an_obstacle_faster_than_the_body_can_flee_ends_the_run_collided() {
    let text = r#"
name = "rammed"
[world]
bounds = [[-6.0, -8.0], [26.0, 8.0]]
[[world.obstacles]]
shape = "circle"
center = [-1.5, 7.0]
radius = 1.0
velocity_mps = [0.0, -6.0]
[start]
position = [0.0, 0.0]
[goal]
position = [20.0, 0.0]
[planner]
kind = "a-star"
resolution_m = 0.1
[followers]
count = 12
[output]
figures = false
replay = false
"#;
    let scenario = parse_scenario(text, Path::new("rammed.toml")).unwrap();
    let mut sim = Simulation::new(scenario).unwrap();
    sim.run_to_end().unwrap();
    let outcome = sim.outcome().unwrap();
    assert_eq!(outcome.status().as_str(), "collided", "{outcome}");
}
