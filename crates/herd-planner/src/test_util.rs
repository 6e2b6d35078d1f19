//! Test fixtures shared by the unit tests and the benches: the paper scenario's planning
//! problem and small world builders. Not part of the public API: the unit tests compile it as
//! a module, the bench includes it with `#[path = "../src/test_util.rs"]`.
#![allow(dead_code)]

use herd_core::{GoalConfig, Obstacle, ObstacleShape, StartConfig, Vec2, World, WorldConfig};
use herd_planner::PlannerConfig;

/// `Vec2::new(x, y)`.
pub fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

/// An axis-aligned rectangle centred at (`cx`, `cy`) with half extents `hx`, `hy`.
pub fn rect(cx: f64, cy: f64, hx: f64, hy: f64) -> Obstacle {
    Obstacle::new(ObstacleShape::Rectangle { center: v(cx, cy), half_extents: v(hx, hy), rotation_rad: 0.0 })
        .expect("positive half extents")
}

/// A disk of radius `r` centred at (`x`, `y`).
pub fn circle(x: f64, y: f64, r: f64) -> Obstacle {
    Obstacle::new(ObstacleShape::Circle { center: v(x, y), radius: r }).expect("positive radius")
}

/// The planning problem of `scenarios/paper.toml`.
#[derive(Clone, Debug)]
pub struct PaperCase {
    /// Its `[planner]` table (validated).
    pub cfg: PlannerConfig,
    /// Its world.
    pub world: World,
    /// Its start position.
    pub start: Vec2,
    /// Its goal.
    pub goal: Vec2,
}

/// The parts of `scenarios/paper.toml` this layer reads (other sections are ignored).
#[derive(serde::Deserialize)]
struct PaperScenario {
    world: WorldConfig,
    start: StartConfig,
    goal: GoalConfig,
    planner: PlannerConfig,
}

/// Reads `scenarios/paper.toml` of this repository.
pub fn paper() -> PaperCase {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.toml");
    let text = std::fs::read_to_string(path).expect("scenarios/paper.toml is readable");
    case_from(&text)
}

/// The planning problems of the bundled scenarios (`scenarios/*.toml`): their `[start]`,
/// `[goal]`, `[planner]` and `[world]` tables, copied here so that these tests do not move
/// when a scenario file is edited for another purpose.
pub const BUNDLED: &[(&str, &str)] = &[
    // As on main since issue 11: three passages 1.6 to 1.8 m wide, closed off to the edges.
    (
        "paper",
        r#"
start = { position = [0.0, 0.0], heading_deg = 0.0 }
goal = { position = [20.0, 0.0], radius = 0.5 }
planner = { kind = "potential-field", resolution_m = 0.05, clearance_m = 0.6, speed_mps = 1.0 }
[world]
bounds = [[-6.0, -4.0], [24.0, 4.0]]
obstacles = [
    { shape = "circle", center = [5.0, 2.25], radius = 1.4 },
    { shape = "rectangle", center = [5.0, -2.425], half_extents = [0.9, 1.575] },
    { shape = "rectangle", center = [10.0, 2.9], half_extents = [1.0, 1.4], rotation_deg = 15.0 },
    { shape = "circle", center = [10.0, -1.75], radius = 1.5 },
    { shape = "polygon", points = [[13.8, 4.0], [16.2, 4.0], [15.0, 0.7]] },
    { shape = "circle", center = [15.0, -2.5], radius = 1.4 },
]
"#,
    ),
    // The layout before issue 11 (obstacles on both sides of the straight line, open round).
    (
        "paper-before-issue-11",
        r#"
start = { position = [0.0, 0.0], heading_deg = 0.0 }
goal = { position = [20.0, 0.0], radius = 0.5 }
planner = { kind = "potential-field", resolution_m = 0.05, clearance_m = 0.8, speed_mps = 1.0 }
[world]
bounds = [[-6.0, -5.0], [24.0, 5.0]]
obstacles = [
    { shape = "circle", center = [4.5, 0.6], radius = 0.8 },
    { shape = "circle", center = [4.0, -3.3], radius = 0.7 },
    { shape = "rectangle", center = [9.5, -0.9], half_extents = [1.2, 0.45], rotation_deg = 20.0 },
    { shape = "circle", center = [9.8, 2.8], radius = 0.6 },
    { shape = "polygon", points = [[14.0, 0.3], [16.0, 0.6], [15.0, 2.0]] },
    { shape = "circle", center = [15.2, -2.6], radius = 0.6 },
]
"#,
    ),
    (
        "gate",
        r#"
start = { position = [0.0, 0.0] }
goal = { position = [15.0, 0.0] }
planner = { kind = "dijkstra", clearance_m = 0.6 }
[world]
bounds = [[-6.0, -5.0], [18.0, 5.0]]
obstacles = [
    { shape = "circle", center = [8.0, 1.35], radius = 0.6 },
    { shape = "circle", center = [8.0, -1.35], radius = 0.6 },
    { shape = "rectangle", center = [8.0, 3.35], half_extents = [0.25, 1.7] },
    { shape = "rectangle", center = [8.0, -3.35], half_extents = [0.25, 1.7] },
]
"#,
    ),
    (
        "slalom",
        r#"
start = { position = [0.0, 0.0] }
goal = { position = [23.0, 0.0] }
planner = { kind = "potential-field" }
[world]
bounds = [[-6.0, -5.0], [26.0, 5.0]]
obstacles = [
    { shape = "circle", center = [4.0, 0.4], radius = 0.6 },
    { shape = "circle", center = [9.0, -0.4], radius = 0.6 },
    { shape = "rectangle", center = [14.0, 0.5], half_extents = [0.5, 0.5], rotation_deg = 45.0 },
    { shape = "polygon", points = [[18.5, -1.2], [19.8, -0.9], [19.2, 0.2]] },
]
"#,
    ),
    ("crowd", CROWD),
    (
        "open-field",
        r#"
start = { position = [0.0, 0.0], heading_deg = 0.0 }
goal = { position = [16.0, 6.0], radius = 0.5 }
planner = { kind = "a-star" }
[world]
bounds = [[-8.0, -6.0], [22.0, 10.0]]
"#,
    ),
    (
        "squeeze",
        r#"
start = { position = [0.0, 0.0] }
goal = { position = [18.0, 0.0] }
planner = { kind = "a-star", clearance_m = 0.45 }
[world]
bounds = [[-4.0, -5.0], [22.0, 5.0]]
obstacles = [
    { shape = "polygon", points = [[5.0, 2.4], [8.0, 0.6], [13.0, 0.6], [13.0, 1.2], [8.0, 2.4]] },
    { shape = "polygon", points = [[5.0, -2.4], [8.0, -2.4], [13.0, -1.2], [13.0, -0.6], [8.0, -0.6]] },
]
"#,
    ),
    (
        "blocked",
        r#"
start = { position = [0.0, 0.0] }
goal = { position = [18.0, 0.0] }
planner = { kind = "a-star", clearance_m = 0.2 }
[world]
bounds = [[-4.0, -5.0], [22.0, 5.0]]
obstacles = [
    { shape = "polygon", points = [[5.0, 2.4], [8.0, 0.3], [13.0, 0.3], [13.0, 1.2], [8.0, 2.4]] },
    { shape = "polygon", points = [[5.0, -2.4], [8.0, -2.4], [13.0, -1.2], [13.0, -0.3], [8.0, -0.3]] },
]
"#,
    ),
    // crowd-20k differs from crowd in its follower count only.
    ("crowd-20k", CROWD),
];

/// `scenarios/crowd.toml`'s planning problem.
const CROWD: &str = r#"
start = { position = [0.0, 0.0] }
goal = { position = [34.0, 2.0] }
planner = { kind = "a-star" }
[world]
bounds = [[-18.0, -9.0], [42.0, 9.0]]
obstacles = [
    { shape = "circle", center = [8.0, 2.6], radius = 1.0 },
    { shape = "circle", center = [16.0, -3.2], radius = 1.2 },
    { shape = "rectangle", center = [24.0, 3.0], half_extents = [1.5, 0.6], rotation_deg = -15.0 },
]
"#;

/// The bundled scenario `name`'s planning problem (see [`BUNDLED`]).
pub fn bundled(name: &str) -> PaperCase {
    let (_, text) = BUNDLED.iter().find(|(n, _)| *n == name).expect("a bundled scenario");
    case_from(text)
}

fn case_from(text: &str) -> PaperCase {
    let s: PaperScenario = toml::from_str(text).expect("the scenario parses");
    s.planner.validate().expect("the scenario has a valid [planner] table");
    PaperCase {
        cfg: s.planner,
        world: s.world.build().expect("the world is valid"),
        start: s.start.pose().expect("valid start").position,
        goal: s.goal.point().expect("valid goal"),
    }
}
