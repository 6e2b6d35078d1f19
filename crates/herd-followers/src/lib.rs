//! # herd-followers: layer 3 of swarm-herding
//!
//! Coverage control of N follower robots over the time-varying domain S(t) that the leaders
//! define (paper §3, MATH.md §4–§6).
//!
//! ```
//! use herd_core::rng::{Stream, seeded_stream};
//! use herd_core::{Aabb2, DomainView, Obstacle, ObstacleShape, Vec2, World, ladder_meshes, ladder_rest_positions};
//! use herd_followers::{Coverage, FollowersConfig};
//!
//! // Six leaders at rest: two meshes, Q̃ = [0, 2] × [0, 1].
//! let positions = ladder_rest_positions(6, Vec2::new(0.0, 0.0), 0.0, 1.0);
//! let velocities = vec![Vec2::zeros(); 6];
//! let meshes = ladder_meshes(6);
//! let leaders = DomainView { positions_world: &positions, velocities_world: &velocities, meshes: &meshes, spacing_m: 1.0 };
//!
//! let cfg = FollowersConfig { count: 8, ..FollowersConfig::default() }; // tvd-d1, K = 2
//! let mut followers = Coverage::new(&cfg, &leaders, &mut seeded_stream(1, Stream::FollowerInit))?;
//! assert_eq!((followers.law_name(), followers.model_name()), ("tvd-d1", "single-integrator"));
//! let report = followers.update(&leaders)?; // locate, map, cells, ∂C/∂p, law, map back
//! assert_eq!(report.metrics.outside, 0);
//! // A post 2 m off the domain: no follower senses it (sensing_range_m = 1), nothing is filtered.
//! let post = Obstacle::new(ObstacleShape::Circle { center: Vec2::new(1.0, 3.0), radius: 0.5 })?;
//! let world = World::new(Aabb2::new(Vec2::new(-10.0, -10.0), Vec2::new(10.0, 10.0)), vec![post])?;
//! let before = followers.positions_world()[0];
//! let moved = followers.advance(0.005, &world)?; // filter the held commands, p += dt v
//! assert_eq!(moved.filtered, 0);
//! assert!(followers.min_obstacle_distance_m() > 1.0); // exact, for recording
//! assert_eq!(followers.applied_velocities_world(), followers.velocities_world());
//! assert_eq!(followers.positions_world()[0], before + followers.velocities_world()[0] * 0.005);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! This crate owns:
//!
//! - the per-mesh maps between the physical quadrilaterals and the virtual rectangle
//!   Q̃ = [0, (M/2 − 1) ℓ] × [0, W], ℓ = W = the domain's spacing: the paper's perspective map
//!   ([`Homography`], closed form from projective bases, with ∂T/∂p and ∂T/∂t from the leader
//!   velocities) and the optional continuous [`Bilinear`] map;
//! - point location with hysteresis, outside handling and the rung-jump metric ([`DomainMaps`]);
//! - the Delaunay triangulation of the generators in Q̃: bulk-loaded by `spade`, then kept and
//!   repaired between updates with exact predicates ([`delaunay`]); it depends on nothing
//!   above it (the rectangle [`Rect`], the thread policy [`parallel`], typed indices);
//! - Voronoi cells from it, masses and centroids for uniform and Gaussian-mixture densities, and
//!   the sparse block Jacobian ∂C/∂p ([`VoronoiCells`]), in parallel chunks for large N;
//! - the coverage-law seam [`CoverageLaw`] with the built-ins [`Lloyd`], [`TvdD1`], [`TvdC`]
//!   (faer sparse LU) and [`BlockJacobi`], and the open [`LawRegistry`] that builds one from
//!   `followers.law`;
//! - the follower motion-model seam [`FollowerModel`] and the built-ins [`SingleIntegrator`]
//!   (`followers.model = "point"`) and [`Unicycle`] (`"unicycle"`: steered through its
//!   projection point, exact arcs), chosen by [`built_in_model`];
//! - the followers' obstacle safety filter ([`safety`], [`Barrier`]): each follower senses the
//!   obstacles within its own `sensing_range_m` and its velocity is filtered by a discrete
//!   barrier, proved for convex obstacles, so that it never comes closer than
//!   `min_clearance_m` to any obstacle (nor deeper, if it starts closer);
//! - robot size (`followers.radius_m`: placement keeps bodies apart) and the robot–robot
//!   filter ([`safety::pairs`], `[safety]` = `herd_core::SafetyConfig`, turned on by
//!   [`Coverage::set_safety`]): one QP per follower over obstacles, followers and leaders
//!   ([`LeaderBodies`], passed to [`Coverage::advance_among`]), a discrete-time barrier with
//!   the pair split half and half, so that no two robots come closer than their radii plus
//!   `safety.margin_m`;
//! - the stateful controller the integration crate drives ([`Coverage`]) and its scenario
//!   table `[followers]` ([`FollowersConfig`]).
//!
//! ## Boundaries
//! The leaders are seen only through `herd_core::LeaderDomain`. This crate depends on
//! `herd-core` and never on `herd-leaders`, `herd-planner` or `herd-sim`. It holds no leader
//! dynamics, no time loop and no recording: the integration crate calls
//! [`Coverage::update`] every `update_period_s` and [`Coverage::advance`] (or, with the
//! robot–robot filter, [`Coverage::advance_among`] with the leaders' bodies) with the current
//! `herd_core::World` every step (after [`check_time_step`] once at start-up). Laws and
//! motion models of the caller's own plug in through [`Coverage::with_parts`] (and a
//! [`LawRegistry`] for names in scenario files).
#![warn(missing_docs)]

mod buffers;
pub mod config;
pub mod coverage;
pub mod delaunay;
pub mod density;
pub mod error;
pub mod homography;
mod ids;
mod integrals;
pub mod laws;
pub mod location;
pub mod model;
pub mod parallel;
mod polygon;
pub mod rect;
pub mod safety;
pub mod voronoi;

pub use config::{
    DensityConfig, DensityKind, FollowersConfig, GaussianComponentConfig, InitKind, ModelKind, TransformKind,
    UnicycleConfig, check_time_step,
};
pub use coverage::{Coverage, CoverageMetrics, FollowerLocation, StepReport};
pub use delaunay::TriangulationStats;
pub use density::{Density, GaussianComponent};
pub use error::FollowerError;
pub use homography::{Bilinear, Homography, Mat2, Mat3, rung_jump};
pub use ids::GeneratorId;
pub use laws::{
    BlockJacobi, CoverageLaw, LawConstructor, LawOutcome, LawRegistry, Lloyd, TVD_C_MAX_CONDITION, TvdC, TvdD1,
};
pub use location::{DomainMaps, Location, MeshMap};
pub use model::{FollowerModel, SingleIntegrator, Unicycle, built_in_model};
pub use parallel::PARALLEL_MIN_GENERATORS;
pub use rect::Rect;
pub use safety::{AdvanceReport, Barrier, LeaderBodies, PairClearance, PairParams};
pub use voronoi::VoronoiCells;
