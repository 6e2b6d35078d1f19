//! # herd-core: the shared vocabulary of swarm-herding
//!
//! This crate owns what every layer of the scheme must agree on, and nothing else:
//!
//! - 2-D geometry types ([`Vec2`], [`Pose2`], [`Aabb2`]) and small planar predicates
//!   (signed area, strict convexity) in [`geom`];
//! - the [`World`]: rectangular bounds and convex obstacles, with exact distance and
//!   nearest-point queries ([`world`]). Obstacle geometry is `parry2d-f64`, which is built on
//!   glam; glam is confined to the `world` module and never appears in a public signature;
//! - the scenario sections that every layer reads: `[world]`, `[start]`, `[goal]`
//!   ([`config`]), with validation that names the offending key;
//! - the reference path: a C² cubic spline re-parameterised by arc length, and the trapezoidal
//!   time law that turns it into Γ(t), Γ̇(t), Γ̈(t), τ(t) ([`reference`], MATH.md §2.3);
//! - the trait seams between the layers: [`PathPlanner`] (layer 1), [`LeaderDomain`] (what
//!   layer 2 exposes to layer 3), and the ladder labelling both of them use ([`domain`]);
//! - seeded random streams ([`rng`]) so that the same scenario and seed reproduce bit for bit.
//!
//! ```
//! use herd_core::{ObstacleConfig, ReferencePath, ReferenceTrajectory, ShapeKind, Vec2, WorldConfig};
//!
//! // A 20 m × 10 m world with one disk, as the `[world]` table of a scenario gives it.
//! let disk = ObstacleConfig {
//!     shape: ShapeKind::Circle,
//!     center: Some([10.0, 1.0]),
//!     radius: Some(1.0),
//!     half_extents: None,
//!     rotation_deg: None,
//!     points: None,
//!     velocity_mps: None,
//!     track: None,
//! };
//! let world = WorldConfig { bounds: [[0.0, -5.0], [20.0, 5.0]], obstacles: vec![disk], bounds_are_walls: false }.build()?;
//! assert_eq!(world.distance(Vec2::new(10.0, -1.5)), 1.5);
//!
//! // A reference Γ(t) through three points at 1 m/s with 2 s ramps.
//! let points = [Vec2::new(1.0, 0.0), Vec2::new(10.0, -1.5), Vec2::new(19.0, 0.0)];
//! let gamma = ReferenceTrajectory::new(ReferencePath::through(&points)?, 1.0, 2.0);
//! let end = gamma.sample(gamma.duration_s());
//! assert!((end.position - points[2]).norm() < 1e-9 && end.velocity.norm() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Boundaries
//! `herd-core` depends on no other crate of the workspace and must never do so. It holds no
//! control law, no planner, no integrator and no rendering: those belong to `herd-planner`,
//! `herd-leaders`, `herd-followers` and the integration crate. Everything here is `f64`.
#![warn(missing_docs)]

pub mod config;
pub mod domain;
pub mod error;
pub mod exact;
pub mod geom;
pub mod planner;
pub mod polygon;
pub mod reference;
pub mod rng;
pub mod safety;
pub mod world;

#[cfg(test)]
mod test_util;

pub use config::{
    GoalConfig, MAX_OBSTACLE_SPEED_MPS, ObstacleConfig, ObstacleMotion, ShapeKind, StartConfig, WorldConfig,
};
pub use domain::{DomainView, LeaderDomain, Mesh, ladder_meshes, ladder_rest_positions, mesh_count};
pub use error::InvalidKey;
pub use geom::{Aabb2, Pose2, Vec2};
pub use planner::{
    Blocked, GridError, PathEnd, PathPlanner, PlanError, PlanningProblem, SmoothingError, SmoothingStop, Unreachable,
};
pub use reference::{
    CubicSpline, GovernedClock, ReferenceMode, ReferencePath, ReferenceSample, ReferenceTrajectory, SplineError,
    TrapezoidalTimeLaw,
};
pub use safety::{SafetyConfig, SafetyMode};
pub use world::{Obstacle, ObstacleContact, ObstacleRef, ObstacleShape, PolygonDefect, WallSide, World, WorldError};
