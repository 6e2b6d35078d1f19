//! Navigation in narrow passages (issue 11): for gates of 0.6 to 1.5 m, a hairpin round a
//! wall and a 90° corridor with 10, 20 and 30 leaders, no leader, follower or spring is inside
//! an obstacle at any step, and every run ends `goal_reached` or `stalled` with its reason:
//! never `goal_reached`, `time_limit` or `collided` after entering an obstacle.

use herd_sim::outcome::Outcome;
use herd_sim::{Simulation, parse_scenario};
use std::path::Path;

/// `scenarios/gate.toml` with the two posts `gap_m` apart and walls to the world's edge.
fn gate(gap_m: f64) -> String {
    let c = gap_m / 2.0 + 0.6;
    let clearance = (gap_m / 2.0 - 0.1).min(0.6);
    format!(
        "name = \"gate-{gap_m}\"\n[world]\nbounds = [[-6.0, -5.0], [18.0, 5.0]]\n\
         [[world.obstacles]]\nshape = \"circle\"\ncenter = [8.0, {c}]\nradius = 0.6\n\
         [[world.obstacles]]\nshape = \"circle\"\ncenter = [8.0, {}]\nradius = 0.6\n\
         [[world.obstacles]]\nshape = \"rectangle\"\ncenter = [8.0, {}]\nhalf_extents = [0.25, 3.0]\n\
         [[world.obstacles]]\nshape = \"rectangle\"\ncenter = [8.0, {}]\nhalf_extents = [0.25, 3.0]\n\
         [start]\nposition = [0.0, 0.0]\n[goal]\nposition = [15.0, 0.0]\n\
         [planner]\nkind = \"dijkstra\"\nclearance_m = {clearance}\n[followers]\ncount = 20\n\
         [output]\nfigures = false\nreplay = false\n",
        -c,
        c + 3.0,
        -(c + 3.0)
    )
}

fn bundled(name: &str, leaders: Option<usize>) -> String {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/navigation").join(name))
        .unwrap()
        .replace("count = 20\n", "count = 20\n[output]\nfigures = false\nreplay = false\n");
    match leaders {
        Some(m) => format!("{text}[leaders]\ncount = {m}\nspacing_m = 0.5\n"),
        None => text,
    }
}

/// Steps the run to its end, checking every step that nothing is inside an obstacle; returns
/// the outcome's status and reason.
fn run_checked(text: &str) -> (String, String) {
    let (status, reason, _, _) = run_measured(text);
    (status, reason)
}

/// [`run_checked`], also returning the largest compression (−strain) and |strain| seen.
fn run_measured(text: &str) -> (String, String, f64, f64) {
    let (mut compression, mut peak) = (0.0f64, 0.0f64);
    let scenario = parse_scenario(text, Path::new("navigation.toml")).unwrap();
    let name = scenario.config.name.clone();
    let mut sim = Simulation::new(scenario).unwrap();
    loop {
        let ended = sim.step().unwrap();
        let world = sim.world();
        let x = sim.leader_positions();
        let t = sim.time_s();
        for (i, p) in x.iter().enumerate() {
            assert!(!world.in_obstacle(*p), "{name}: leader {} inside an obstacle at t = {t}", i + 1);
        }
        for e in sim.leaders().ladder().edges() {
            assert!(
                world.segment_distance(x[e.a], x[e.b]) > 0.0,
                "{name}: spring {}–{} crosses an obstacle at t = {t}",
                e.a + 1,
                e.b + 1
            );
        }
        for (i, p) in sim.follower_positions().iter().enumerate() {
            assert!(!world.in_obstacle(*p), "{name}: follower {} inside an obstacle at t = {t}", i + 1);
        }
        for s in sim.leaders().monitor().strains() {
            compression = compression.max(-s);
            peak = peak.max(s.abs());
        }
        if ended {
            break;
        }
    }
    let outcome = sim.outcome().unwrap();
    // The figures of the closing note: `cargo test --release --test navigation -- --nocapture`.
    eprintln!(
        "{name}: {} at t = {:.2} s, largest compression {:.1} %, largest |strain| {:.3}",
        outcome.status().as_str(),
        sim.time_s(),
        100.0 * compression,
        peak
    );
    assert!(
        matches!(outcome, Outcome::GoalReached { .. } | Outcome::Stalled(_)),
        "{name}: ended {} ({outcome})",
        outcome.status().as_str()
    );
    (outcome.status().as_str().to_owned(), outcome.to_string(), compression, peak)
}

fn scenario_file(name: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios").join(name))
        .unwrap()
        .replace("[followers]", "[output]\nfigures = false\nreplay = false\n[followers]")
}

#[test]
fn squeeze_compresses_the_rungs_and_passes_within_the_strain_bound() {
    // A 1.2 m passage for a 1 m ladder.
    passes_compressed_within_the_strain_bound("squeeze.toml", 0.08);
}

/// `scenarios/NAME` ends `goal_reached`, some rung compressed by at least `min_compression`,
/// every strain below the Lemma's e*.
fn passes_compressed_within_the_strain_bound(name: &str, min_compression: f64) {
    let (status, reason, compression, peak) = run_measured(&scenario_file(name));
    assert_eq!(status, "goal_reached", "{name}: {reason}");
    assert!(compression >= min_compression, "{name}: a rung must compress by ≥ {min_compression}, got {compression}");
    let e_star = 3.0 - 2.0 * 2f64.sqrt();
    assert!(peak < e_star, "{name}: strain {peak} above e* = {e_star}");
}

#[test]
fn blocked_stalls_saying_the_passage_is_too_narrow() {
    let (status, reason) = run_checked(&scenario_file("blocked.toml"));
    assert_eq!(status, "stalled", "{reason}");
    assert!(reason.contains("narrower than") && reason.contains("m along the path"), "{reason}");
}

#[test]
fn narrow_gates_are_passed_or_stall_with_a_reason_never_entered() {
    for gap in [0.6, 0.8, 1.0, 1.2, 1.5] {
        let (status, reason) = run_checked(&gate(gap));
        // A 1 m ladder squeezes to 0.83 m within the strain bound: gates from 1 m pass.
        if gap >= 1.0 {
            assert_eq!(status, "goal_reached", "gate {gap} m: {reason}");
        } else {
            assert!(reason.contains("narrower than"), "gate {gap} m: {reason}");
        }
    }
}

#[test]
fn the_hairpin_is_passed_without_crossing_the_wall() {
    let (status, reason) = run_checked(&bundled("hairpin.toml", None));
    assert_eq!(status, "goal_reached", "{reason}");
}

#[test]
fn the_corridor_is_passed_by_ladders_of_10_20_and_30_leaders() {
    for m in [10, 20, 30] {
        let (status, reason) = run_checked(&bundled("corridor.toml", Some(m)));
        assert_eq!(status, "goal_reached", "{m} leaders: {reason}");
    }
}

#[test]
fn the_paper_scenario_squeezes_the_body_between_obstacles_on_both_sides() {
    // Three passages 1.6–1.8 m wide for a 1 m ladder: the sensing forces compress the rungs.
    passes_compressed_within_the_strain_bound("paper.toml", 0.06);
}
