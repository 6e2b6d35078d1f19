//! The `Simulation` API: stepping by hand gives the run that `run_scenario` writes, the state
//! accessors describe the run, sinks see every recorded frame, and misuse is a typed error.

use herd_core::{PathPlanner, PlanError, PlanningProblem, Vec2, World};
use herd_sim::sink::{Frame, RunEnd, Sink, SinkError, names};
use herd_sim::{
    LoadedScenario, Outcome, RunMode, SimError, Simulation, StaticWorld, WorldModel, parse_scenario, run_scenario,
};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

const SCENARIO: &str = r#"
name = "api"
[world]
bounds = [[-4.0, -4.0], [14.0, 6.0]]
[[world.obstacles]]
shape = "circle"
center = [6.0, 3.2]
radius = 0.6
[start]
position = [0.0, 0.0]
[goal]
position = [10.0, 1.0]
[planner]
kind = "a-star"
[followers]
count = 12
[sim]
t_max_s = 6.0
[output]
every_s = 0.1
figures = false
replay = false
"#;

fn scenario(extra: &str) -> LoadedScenario {
    parse_scenario(&format!("{SCENARIO}{extra}"), Path::new("api.toml")).unwrap()
}

#[test]
fn stepping_by_hand_writes_what_run_scenario_writes() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let report = run_scenario(&scenario(""), &a, RunMode::Full, &mut ()).unwrap();
    let mut sim = Simulation::builder(scenario("")).output_dir(&b).build().unwrap();
    assert_eq!(sim.steps(), 0);
    assert_eq!(sim.latest_metrics().t_s, 0.0);
    let mut steps = 0;
    while !sim.step().unwrap() {
        steps += 1;
        assert_eq!(sim.steps(), steps);
        assert!((sim.time_s() - steps as f64 * 0.001).abs() < 1e-12);
    }
    let stepped = sim.finish().unwrap();
    assert_eq!(stepped.summary.steps, report.summary.steps);
    assert_eq!(stepped.summary.reason, report.summary.reason);
    for name in [names::LEADERS_CSV, names::FOLLOWERS_CSV, names::METRICS_CSV, names::PATH_CSV, names::SCENARIO_TOML] {
        assert_eq!(std::fs::read(a.join(name)).unwrap(), std::fs::read(b.join(name)).unwrap(), "{name} differs");
    }
    let file_names = |r: &herd_sim::RunReport| -> Vec<String> {
        r.files.iter().map(|f| f.file_name().unwrap().to_string_lossy().into_owned()).collect()
    };
    assert_eq!(file_names(&stepped), file_names(&report));
    assert_eq!(file_names(&report).last().map(String::as_str), Some(names::SUMMARY_JSON));
}

#[test]
fn the_state_is_readable_while_the_run_goes_on() {
    let mut sim = Simulation::new(scenario("")).unwrap();
    assert_eq!(sim.leader_positions().len(), 10);
    assert_eq!(sim.leader_velocities().len(), 10);
    assert_eq!(sim.meshes().len(), 4);
    assert_eq!(sim.follower_positions().len(), 12);
    assert!(sim.outcome().is_none());
    assert!(sim.run_until(1.0).unwrap().is_none());
    assert_eq!(sim.steps(), 1000);
    // Γ(t) at t = 1 s is the trajectory's sample; the head is near it.
    let reference = sim.reference();
    assert_eq!(reference.position, sim.trajectory().sample(1.0).position);
    let head = (sim.leader_positions()[0] + sim.leader_positions()[1]) / 2.0;
    assert!((head - reference.position).norm() < 1.0, "head {head:?} far from Γ(1) {:?}", reference.position);
    // Metrics of the latest record (t = 1 is a record time: every_s = 0.1).
    let m = *sim.latest_metrics();
    assert!((m.t_s - 1.0).abs() < 1e-12);
    assert!(m.coverage_error.unwrap() > 0.0);
    let locations = sim.locate_followers().unwrap().to_vec();
    assert_eq!(locations.len(), 12);
    assert!(locations.iter().all(|l| (1..=4).contains(&l.mesh)), "{locations:?}");
    // Locating changes nothing: the next step is that of an untouched run.
    let mut other = Simulation::new(scenario("")).unwrap();
    other.run_until(1.0).unwrap();
    sim.step().unwrap();
    other.step().unwrap();
    assert_eq!(sim.follower_positions(), other.follower_positions());
    assert_eq!(sim.leader_positions(), other.leader_positions());
}

#[test]
fn stepping_after_the_end_and_finishing_early_are_typed_errors() {
    let sim = Simulation::new(scenario("")).unwrap();
    match sim.finish() {
        Err(SimError::NotEnded { t_s }) => assert_eq!(t_s, 0.0),
        other => panic!("{other:?}"),
    }
    let mut sim = Simulation::new(scenario("")).unwrap();
    let outcome = sim.run_to_end().unwrap();
    assert!(matches!(outcome, Outcome::GoalReached { .. } | Outcome::TimeLimit { .. }), "{outcome}");
    let err = sim.step().unwrap_err();
    assert!(matches!(err, SimError::Ended { .. }), "{err}");
    assert!(err.to_string().contains("already ended"), "{err}");
    assert!(sim.finish().is_ok());
}

#[test]
fn output_followers_false_writes_no_followers_csv() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario("followers = false\n");
    assert!(s.resolved_toml().contains("followers = false"));
    assert!(!scenario("").resolved_toml().contains("followers = "), "the default is not written");
    let report = run_scenario(&s, dir.path(), RunMode::Full, &mut ()).unwrap();
    assert!(!dir.path().join(names::FOLLOWERS_CSV).exists());
    assert!(dir.path().join(names::METRICS_CSV).exists());
    assert!(report.summary.metrics.coverage_error_final.is_some());
}

/// Collects what a sink is shown.
#[derive(Default)]
struct Seen {
    times: Vec<f64>,
    followers: Vec<usize>,
    status: Option<String>,
    final_cells: bool,
}

struct Recorder(Arc<Mutex<Seen>>);

impl Sink for Recorder {
    fn name(&self) -> &str {
        "recorder"
    }
    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let mut seen = self.0.lock().unwrap();
        seen.times.push(frame.t_s);
        seen.followers.push(frame.followers.map_or(0, |f| f.positions.len()));
        assert_eq!(frame.t_text, herd_sim::format::fixed(frame.t_s, 9));
        assert_eq!(frame.metrics.t_s, frame.t_s);
        Ok(())
    }
    fn finish(&mut self, end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        let mut seen = self.0.lock().unwrap();
        seen.status = Some(end.summary.status.as_str().to_owned());
        seen.final_cells = end.final_followers.is_some();
        Ok(Vec::new())
    }
}

#[test]
fn a_sink_sees_every_recorded_frame_and_the_end() {
    let seen = Arc::new(Mutex::new(Seen::default()));
    let mut sim = Simulation::builder(scenario("")).sink(Box::new(Recorder(seen.clone()))).build().unwrap();
    sim.run_to_end().unwrap();
    let steps = sim.steps();
    let report = sim.finish().unwrap();
    assert!(report.files.is_empty(), "no output folder, no files: {:?}", report.files);
    let seen = seen.lock().unwrap();
    assert_eq!(seen.times.len() as u64, steps / 100 + 1, "one frame per 0.1 s from t = 0");
    for (j, t) in seen.times.iter().enumerate() {
        assert!((t - j as f64 * 0.1).abs() < 1e-12);
    }
    assert!(seen.followers.iter().all(|&n| n == 12));
    assert_eq!(seen.status.as_deref(), Some(report.summary.status.as_str()));
    assert!(seen.final_cells);
}

struct FailingSink;

impl Sink for FailingSink {
    fn name(&self) -> &str {
        "failing"
    }
    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        if frame.index == 3 { Err("disk full".into()) } else { Ok(()) }
    }
}

#[test]
fn a_failing_sink_stops_the_run_with_its_name() {
    let mut sim = Simulation::builder(scenario("")).sink(Box::new(FailingSink)).build().unwrap();
    let err = sim.run_to_end().unwrap_err();
    assert!(matches!(&err, SimError::Sink { sink, .. } if sink == "failing"), "{err}");
    assert!(err.to_string().contains("disk full"), "{err}");
    assert_eq!(sim.steps(), 300);
}

#[derive(Debug)]
struct Detour;

impl PathPlanner for Detour {
    fn kind(&self) -> &str {
        "detour"
    }
    fn plan(&self, problem: &PlanningProblem<'_>) -> Result<Vec<Vec2>, PlanError> {
        let via = Vec2::new(5.0, -2.0);
        Ok(vec![problem.start, via, problem.goal])
    }
}

#[test]
fn a_callers_planner_replaces_planner_kind() {
    let sim = Simulation::builder(scenario("")).planner(Box::new(Detour)).build().unwrap();
    assert_eq!(sim.scenario().config.planner.kind, "detour");
    // The planner's polyline is kept as planned; the shared shortcut then straightens it (the
    // segment from start to goal is clear), as for every built-in planner.
    let start = sim.scenario().start.position;
    assert_eq!(sim.planned().grid_path, vec![start, Vec2::new(5.0, -2.0), sim.scenario().goal]);
    assert_eq!(sim.planned().waypoints.len(), 2, "{:?}", sim.planned().waypoints);
}

/// A world that counts how often it is asked to advance.
#[derive(Debug)]
struct Counting {
    world: World,
    calls: Arc<Mutex<Vec<f64>>>,
}

impl WorldModel for Counting {
    fn world(&self) -> &World {
        &self.world
    }
    fn advance_to(&mut self, t_s: f64) -> bool {
        self.calls.lock().unwrap().push(t_s);
        false
    }
}

#[test]
fn the_world_model_is_brought_to_the_start_of_every_step() {
    let s = scenario("");
    let calls = Arc::new(Mutex::new(Vec::new()));
    let counting = Counting { world: s.world.clone(), calls: calls.clone() };
    let mut sim = Simulation::builder(s.clone()).world_model(Box::new(counting)).build().unwrap();
    sim.run_until(0.01).unwrap();
    let calls = calls.lock().unwrap();
    // t = 0 when built, then t_k after each of the 10 steps.
    assert_eq!(calls.len(), 11);
    for (k, t) in calls.iter().enumerate() {
        assert!((t - k as f64 * 0.001).abs() < 1e-12);
    }
    // The static world is the scenario's.
    let world = StaticWorld(s.world.clone());
    assert_eq!(world.world().obstacles().len(), 1);
}

#[test]
fn a_leaders_only_run_has_no_followers() {
    let mut sim = Simulation::builder(scenario("")).mode(RunMode::LeadersOnly).build().unwrap();
    sim.run_until(0.5).unwrap();
    assert!(sim.follower_positions().is_empty());
    assert!(sim.followers().is_none());
    assert!(sim.latest_metrics().coverage_error.is_none());
}

/// Lloyd at half the gain: a law of the caller's own.
#[derive(Debug)]
struct HalfLloyd;

impl herd_followers::CoverageLaw for HalfLloyd {
    fn name(&self) -> &str {
        "half-lloyd"
    }
    fn needs_jacobian(&self) -> bool {
        false
    }
    fn velocities(
        &mut self,
        gain: f64,
        cells: &herd_followers::VoronoiCells,
        v_virtual: &mut [Vec2],
    ) -> herd_followers::LawOutcome {
        for ((v, c), p) in v_virtual.iter_mut().zip(cells.centroids()).zip(cells.generators()) {
            *v = (c - p) * (0.5 * gain);
        }
        herd_followers::LawOutcome::default()
    }
}

fn with_half_lloyd() -> herd_sim::Registries {
    let mut registries = herd_sim::Registries::default();
    registries.laws.register("half-lloyd", |_: &herd_followers::FollowersConfig| {
        Ok(Box::new(HalfLloyd) as Box<dyn herd_followers::CoverageLaw>)
    });
    registries
}

#[test]
fn a_law_registered_at_run_time_is_selected_by_name_in_a_scenario() {
    let text = SCENARIO.replace("count = 12", "count = 12\nlaw = \"half-lloyd\"");
    let err = parse_scenario(&text, Path::new("api.toml")).unwrap_err();
    assert_eq!(err.key(), Some("followers.law"), "{err}");
    assert!(err.to_string().contains("\"half-lloyd\"") && err.to_string().contains("api.toml:"), "{err}");
    let registries = with_half_lloyd();
    let loaded = herd_sim::parse_scenario_with(&text, Path::new("api.toml"), &registries).unwrap();
    let mut sim = Simulation::builder(loaded).registries(registries).build().unwrap();
    assert_eq!(sim.followers().unwrap().law_name(), "half-lloyd");
    sim.run_to_end().unwrap();
    let report = sim.finish().unwrap();
    let (e0, e1) =
        (report.summary.metrics.coverage_error_initial.unwrap(), report.summary.metrics.coverage_error_final);
    assert!(e1.unwrap() < 0.5 * e0, "E_c {e0} → {e1:?}");
}

#[test]
fn a_batch_sweeps_over_a_registered_law() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("api.toml");
    std::fs::write(&base, SCENARIO.replace("t_max_s = 6.0", "t_max_s = 1.0")).unwrap();
    let batch = "name = \"laws\"\nbase = \"api.toml\"\n[sweep]\n\"followers.law\" = [\"lloyd\", \"half-lloyd\"]\n";
    let path = dir.path().join("laws.toml");
    std::fs::write(&path, batch).unwrap();
    assert!(herd_sim::load_batch(&path).is_err(), "half-lloyd is not a built-in");
    let registries = with_half_lloyd();
    let plan = herd_sim::load_batch_with(&path, &registries).unwrap();
    assert_eq!(plan.runs.len(), 2);
    let options = herd_sim::BatchOptions { jobs: 1, registries, ..Default::default() };
    let report = herd_sim::run_batch(&plan, &dir.path().join("out"), &options, &()).unwrap();
    assert_eq!(report.ran, 2);
    assert!(report.missing.is_empty());
    let csv = std::fs::read_to_string(dir.path().join("out/batch.csv")).unwrap();
    assert!(csv.contains(",half-lloyd,") && !csv.contains("failed"), "{csv}");
}

#[test]
fn a_callers_law_and_model_replace_the_scenarios() {
    /// Moves every follower at a tenth of its command.
    #[derive(Debug)]
    struct Sluggish;
    impl herd_followers::FollowerModel for Sluggish {
        fn name(&self) -> &str {
            "sluggish"
        }
        fn command(&mut self, _p: &[Vec2], desired: &[Vec2], velocities: &mut [Vec2]) -> usize {
            for (v, d) in velocities.iter_mut().zip(desired) {
                *v = d * 0.1;
            }
            0
        }
        fn advance(&mut self, positions: &mut [Vec2], velocities: &mut [Vec2], dt_s: f64) {
            for (p, v) in positions.iter_mut().zip(velocities.iter()) {
                *p += v * dt_s;
            }
        }
    }
    let mut sim =
        Simulation::builder(scenario("")).law(Box::new(HalfLloyd)).follower_model(Box::new(Sluggish)).build().unwrap();
    assert_eq!(sim.scenario().config.followers.law, "half-lloyd");
    let followers = sim.followers().unwrap();
    assert_eq!((followers.law_name(), followers.model_name()), ("half-lloyd", "sluggish"));
    let mut plain = Simulation::builder(scenario("")).law(Box::new(HalfLloyd)).build().unwrap();
    sim.run_until(0.2).unwrap();
    plain.run_until(0.2).unwrap();
    // Leaders are unaffected by the followers; the followers' speeds are a tenth.
    assert_eq!(sim.leader_positions(), plain.leader_positions());
    let speed = |s: &Simulation| s.follower_velocities().iter().map(|v| v.norm()).sum::<f64>();
    assert!(speed(&sim) < 0.2 * speed(&plain), "{} vs {}", speed(&sim), speed(&plain));
}

#[test]
fn a_planner_registered_at_run_time_is_selected_by_planner_kind() {
    let text = SCENARIO.replace("kind = \"a-star\"", "kind = \"detour\"");
    let err = parse_scenario(&text, Path::new("api.toml")).unwrap_err();
    assert_eq!(err.key(), Some("planner.kind"), "{err}");
    assert!(err.to_string().contains("\"detour\""), "{err}");
    let mut registries = herd_sim::Registries::default();
    registries
        .planners
        .register("detour", |_: &herd_planner::PlannerConfig| Ok(Box::new(Detour) as Box<dyn PathPlanner>));
    let loaded = herd_sim::parse_scenario_with(&text, Path::new("api.toml"), &registries).unwrap();
    let sim = Simulation::builder(loaded).registries(registries).build().unwrap();
    assert_eq!(sim.planned().grid_path[1], Vec2::new(5.0, -2.0), "the registered planner planned");
}

/// A law that panics (a bug in a user's code): in a batch it is one failed run of kind
/// `internal`, and the batch finishes with its other runs and `batch.csv`.
#[test]
fn a_run_that_panics_is_a_failed_run_and_the_batch_goes_on() {
    #[derive(Debug)]
    struct Panicky;
    impl herd_followers::CoverageLaw for Panicky {
        fn name(&self) -> &str {
            "panicky"
        }
        fn needs_jacobian(&self) -> bool {
            false
        }
        fn velocities(
            &mut self,
            _gain: f64,
            _cells: &herd_followers::VoronoiCells,
            _v: &mut [Vec2],
        ) -> herd_followers::LawOutcome {
            panic!("a bug in a user's law");
        }
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("api.toml"), SCENARIO.replace("t_max_s = 6.0", "t_max_s = 0.5")).unwrap();
    let batch = "name = \"p\"\nbase = \"api.toml\"\n[sweep]\n\"followers.law\" = [\"panicky\", \"lloyd\"]\n";
    let path = dir.path().join("p.toml");
    std::fs::write(&path, batch).unwrap();
    let mut registries = herd_sim::Registries::default();
    registries.laws.register("panicky", |_: &herd_followers::FollowersConfig| {
        Ok(Box::new(Panicky) as Box<dyn herd_followers::CoverageLaw>)
    });
    let plan = herd_sim::load_batch_with(&path, &registries).unwrap();
    let options = herd_sim::BatchOptions { jobs: 2, registries, ..Default::default() };
    let out = dir.path().join("out");
    let report = herd_sim::run_batch(&plan, &out, &options, &()).unwrap();
    assert_eq!((report.ran, report.counts.get("failed").copied()), (2, Some(1)), "{report:?}");
    let failed = herd_sim::batch::read_outcome(&herd_sim::batch::run_dir(&out, &plan.runs[0].id), &plan.runs[0].id);
    let herd_sim::batch::RunOutcome::Failed(f) = failed else { panic!("run 0 should have failed: {failed:?}") };
    assert_eq!(f.kind, herd_sim::batch::FailureKind::Internal);
    assert!(f.error.contains("panicked") && f.error.contains("a bug in a user's law"), "{}", f.error);
    let csv = std::fs::read_to_string(out.join("batch.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
}

#[test]
fn a_callers_follower_velocities_move_the_followers_for_the_next_step() {
    let mut sim = Simulation::new(scenario("")).unwrap();
    let n = sim.follower_positions().len();
    let before = sim.follower_positions().to_vec();
    let v = Vec2::new(0.5, -0.25);
    sim.set_follower_velocities(&vec![v; n]).unwrap();
    sim.step().unwrap();
    let dt = sim.dt_s();
    for (p, q) in before.iter().zip(sim.follower_positions()) {
        assert!((q - (p + dt * v)).norm() < 1e-12, "{p:?} → {q:?}");
    }
    // Bad input changes nothing and says what is wrong.
    let e = sim.set_follower_velocities(&vec![v; n - 1]).unwrap_err();
    assert!(matches!(e, SimError::Followers(_)), "{e}");
    let mut bad = vec![v; n];
    bad[3] = Vec2::new(f64::NAN, 0.0);
    assert!(sim.set_follower_velocities(&bad).is_err());
    let mut leaders_only = Simulation::builder(scenario("")).mode(RunMode::LeadersOnly).build().unwrap();
    assert!(leaders_only.set_follower_velocities(&[]).is_err());
}

#[test]
fn a_callers_leader_forces_act_for_one_step() {
    let mut pushed = Simulation::new(scenario("")).unwrap();
    let mut plain = Simulation::new(scenario("")).unwrap();
    let m = pushed.leader_positions().len();
    let mut forces = vec![Vec2::zeros(); m];
    forces[0] = Vec2::new(0.0, 50.0);
    pushed.set_leader_forces(&forces).unwrap();
    pushed.step().unwrap();
    plain.step().unwrap();
    let dv = pushed.leader_velocities()[0] - plain.leader_velocities()[0];
    // Semi-implicit Euler: Δv = h F / m (mass 1 kg by default).
    assert!((dv - Vec2::new(0.0, 50.0 * pushed.dt_s())).norm() < 1e-9, "{dv:?}");
    assert_eq!(pushed.leader_velocities()[1], plain.leader_velocities()[1]);
    // Only for that step: the next ones see no extra force.
    pushed.step().unwrap();
    plain.step().unwrap();
    let dv2 = pushed.leader_velocities()[0] - plain.leader_velocities()[0];
    assert!((dv2 - dv).norm() < 0.1 * dv.norm(), "the force acted again: {dv2:?}");
    assert!(matches!(pushed.set_leader_forces(&forces[1..]).unwrap_err(), SimError::Leaders(_)));
    forces[2].x = f64::INFINITY;
    assert!(pushed.set_leader_forces(&forces).is_err());
}
