//! Planning online in an unknown world (issue 13, `planner.knowledge = "sensed"`): the planner
//! knows only what the leaders have sensed; a newly sensed obstacle that blocks the rest of the
//! reference makes the run replan, and the new path is spliced on with Γ and Γ̇ continuous;
//! `path.csv` is what was followed, `paths.csv` every version, `replans.csv` the replans.

use herd_sim::online::PlanReason;
use herd_sim::outcome::Outcome;
use herd_sim::run::{RunMode, run_scenario};
use herd_sim::{LoadedScenario, Simulation, load_scenario, parse_scenario};
use std::path::{Path, PathBuf};

fn bundled(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name)
}

fn unknown_wall(extra: &str) -> LoadedScenario {
    let text = std::fs::read_to_string(bundled("unknown.toml")).unwrap();
    let text = text.replace("knowledge = \"sensed\"\n", extra);
    parse_scenario(&format!("{text}[output]\nfigures = false\nreplay = false\n"), Path::new("unknown.toml")).unwrap()
}

#[test]
fn a_wall_sensed_on_the_way_is_planned_round_with_a_continuous_reference() {
    let scenario = unknown_wall("knowledge = \"sensed\"\n");
    let speed_mps = scenario.config.planner.speed_mps;
    let mut sim = Simulation::new(scenario).unwrap();
    // Nothing is known at the start: the first plan is the straight line through the wall.
    assert_eq!(sim.known_world().unwrap().count(), 0);
    let first = sim.planned().trajectory.path().length();
    assert!((first - 20.0).abs() < 1e-6, "{first}");
    let dt = sim.dt_s();
    let mut before = sim.reference();
    let mut worst_jump = 0.0f64;
    loop {
        let ended = sim.step().unwrap();
        let world = sim.world();
        for p in sim.leader_positions().iter().chain(sim.follower_positions()) {
            assert!(!world.in_obstacle(*p), "a robot inside an obstacle at t = {}", sim.time_s());
        }
        let now = sim.reference();
        // Γ moves at most at the cruise speed (up to the arc-length table's 1e-5); Γ̇ changes
        // at most by the ramp's acceleration and the curvature term (the splice's turn), never
        // by a jump.
        let moved = (now.position - before.position).norm();
        assert!(moved <= speed_mps * dt * (1.0 + 1e-5), "Γ moved {moved} m at t = {}", sim.time_s());
        worst_jump = worst_jump.max((now.velocity - before.velocity).norm());
        before = now;
        if ended {
            break;
        }
    }
    assert!(matches!(sim.outcome(), Some(Outcome::GoalReached { .. })), "{:?}", sim.outcome());
    assert!(worst_jump < 0.05, "Γ̇ changed by {worst_jump} m/s in one step");
    let plans = sim.plans();
    assert!(plans.len() >= 2, "no replan");
    assert!(matches!(plans[1].reason, PlanReason::Blocked { obstacle: 0, .. }), "{:?}", plans[1].reason);
    // The splice starts where the first version was left, at the head's side of the wall.
    let left = plans[0].trajectory.path().position(plans[0].followed_m);
    assert!((plans[1].trajectory.path().start() - left).norm() < 1e-9);
    assert!(left.x < 10.0 - 0.4 - 0.5, "replanned only at {left:?}");
    assert_eq!(sim.known_world().unwrap().count(), 2);
}

#[test]
fn with_full_knowledge_the_wall_is_planned_round_once() {
    let mut sim = Simulation::new(unknown_wall("")).unwrap();
    assert!(sim.known_world().is_none());
    sim.run_to_end().unwrap();
    assert!(matches!(sim.outcome(), Some(Outcome::GoalReached { .. })));
    assert_eq!(sim.plans().len(), 1);
    let length = sim.planned().trajectory.path().length();
    assert!(length > 21.0, "round the wall, not through it: {length}");
}

#[test]
fn a_goal_found_walled_in_ends_stalled_saying_no_path_was_found() {
    // A closed box round the goal, unseen from the start: four walls.
    let walls: String = [(12.0, 0.0, 0.3, 3.0), (17.0, 0.0, 0.3, 3.0), (14.5, 2.8, 2.8, 0.3), (14.5, -2.8, 2.8, 0.3)]
        .iter()
        .map(|(x, y, hx, hy)| {
            format!("[[world.obstacles]]\nshape = \"rectangle\"\ncenter = [{x}, {y}]\nhalf_extents = [{hx}, {hy}]\n")
        })
        .collect();
    let text = format!(
        "name = \"boxed\"\n[world]\nbounds = [[-4.0, -6.0], [20.0, 6.0]]\n{walls}\
         [start]\nposition = [0.0, 0.0]\n[goal]\nposition = [14.5, 0.0]\n\
         [planner]\nkind = \"a-star\"\nresolution_m = 0.1\nclearance_m = 0.6\nknowledge = \"sensed\"\n\
         [followers]\ncount = 8\n[output]\nfigures = false\nreplay = false\n"
    );
    let scenario = parse_scenario(&text, Path::new("boxed.toml")).unwrap();
    let mut sim = Simulation::new(scenario).unwrap();
    sim.run_to_end().unwrap();
    let outcome = sim.outcome().unwrap();
    assert_eq!(outcome.status().as_str(), "stalled", "{outcome}");
    let reason = outcome.to_string();
    assert!(reason.contains("found no path to the goal"), "{reason}");
    for p in sim.leader_positions() {
        assert!(!sim.world().in_obstacle(*p));
    }
}

#[test]
fn the_run_folder_holds_the_followed_path_every_version_and_the_replans() {
    let scenario = load_scenario(&bundled("unknown.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut scenario = scenario;
    scenario.config.output.figures = false;
    scenario.config.output.replay = false;
    let report = run_scenario(&scenario, dir.path(), RunMode::Full, &mut ()).unwrap();
    let summary = std::fs::read_to_string(dir.path().join("summary.json")).unwrap();
    let s: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(s["status"], "goal_reached");
    let replans = s["replans"].as_u64().unwrap();
    assert!(replans >= 1);
    assert_eq!(s["obstacles_discovered"], 2);
    let replans_csv = std::fs::read_to_string(dir.path().join("replans.csv")).unwrap();
    let rows: Vec<&str> = replans_csv.lines().collect();
    assert_eq!(rows[0], "t,version,head_x,head_y,reason");
    assert_eq!(rows.len() as u64, replans + 1);
    assert!(
        rows[1].starts_with("9.") && rows[1].contains(",1,") && rows[1].ends_with("m from the reference"),
        "{}",
        rows[1]
    );
    let paths = std::fs::read_to_string(dir.path().join("paths.csv")).unwrap();
    assert_eq!(paths.lines().next(), Some("version,s,x,y"));
    let versions: std::collections::BTreeSet<&str> =
        paths.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(versions.len() as u64, replans + 1);
    // path.csv: the followed reference, continuous, ending at the goal.
    let path = std::fs::read_to_string(dir.path().join("path.csv")).unwrap();
    let points: Vec<(f64, f64, f64)> = path
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], v[1], v[2])
        })
        .collect();
    for w in points.windows(2) {
        let step = ((w[1].1 - w[0].1).powi(2) + (w[1].2 - w[0].2).powi(2)).sqrt();
        assert!(step <= 0.05 + 1e-6 && w[1].0 > w[0].0, "{w:?}");
    }
    let last = points.last().unwrap();
    assert!((last.1 - 20.0).abs() < 1e-6 && last.2.abs() < 1e-6, "{last:?}");
    assert!(report.files.iter().any(|f| f.ends_with("paths.csv")));
}

#[test]
fn sensed_planning_is_deterministic() {
    let run = || {
        let mut sim = Simulation::new(unknown_wall("knowledge = \"sensed\"\n")).unwrap();
        sim.run_to_end().unwrap();
        (sim.time_s(), sim.leader_positions().to_vec(), sim.plans().len())
    };
    assert_eq!(run(), run());
}
