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
    let s: PaperScenario = toml::from_str(&text).expect("paper.toml parses");
    s.planner.validate().expect("paper.toml has a valid [planner] table");
    PaperCase {
        cfg: s.planner,
        world: s.world.build().expect("paper world is valid"),
        start: s.start.pose().expect("valid start").position,
        goal: s.goal.point().expect("valid goal"),
    }
}
