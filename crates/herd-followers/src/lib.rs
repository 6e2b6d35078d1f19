//! # herd-followers: layer 3 of swarm-herding
//!
//! Coverage control of N follower robots over the time-varying domain S(t) that the leaders
//! define (paper §3, MATH.md §4–§6). This crate owns:
//!
//! - the per-mesh maps between the physical quadrilaterals and the virtual rectangle
//!   Q̃ = [0, (M/2 − 1) ℓ] × [0, W], ℓ = W = the domain's spacing: the paper's perspective map
//!   ([`Homography`], closed form from projective bases, with ∂T/∂p and ∂T/∂t from the leader
//!   velocities) and the optional continuous [`Bilinear`] map;
//! - point location with hysteresis, outside handling and the rung-jump metric ([`DomainMaps`]);
//! - the Delaunay triangulation of the generators in Q̃: bulk-loaded by `spade`, then kept and
//!   repaired between updates with exact predicates ([`delaunay`]);
//! - Voronoi cells from it, masses and centroids for uniform and Gaussian-mixture densities, and
//!   the sparse block Jacobian ∂C/∂p ([`VoronoiCells`]), in parallel chunks for large N;
//! - the coverage laws `lloyd`, `tvd-d1`, `tvd-c` (faer sparse LU) and `block-jacobi`
//!   ([`LawSolver`]);
//! - the stateful controller the integration crate drives ([`Coverage`]) and its scenario
//!   table `[followers]` ([`FollowersConfig`]).
//!
//! ## Boundaries
//! The leaders are seen only through `herd_core::LeaderDomain`. This crate depends on
//! `herd-core` and never on `herd-leaders`, `herd-planner` or `herd-sim`. It holds no leader
//! dynamics, no time loop and no recording: the integration crate calls
//! [`Coverage::update`] every `update_period_s` and [`Coverage::advance`] every step.
#![warn(missing_docs)]

pub mod config;
pub mod coverage;
pub mod delaunay;
pub mod density;
pub mod error;
pub mod homography;
pub mod laws;
pub mod location;
pub mod voronoi;

pub use config::{
    DensityConfig, DensityKind, FollowersConfig, GaussianComponentConfig, InitKind, LawKind, TransformKind,
};
pub use coverage::{Coverage, CoverageMetrics, FollowerLocation, StepReport};
pub use delaunay::TriangulationStats;
pub use density::{Density, GaussianComponent};
pub use error::FollowerError;
pub use homography::{Bilinear, Homography, Mat2, Mat3, rung_jump};
pub use laws::{LawOutcome, LawSolver, TVD_C_MAX_CONDITION};
pub use location::{DomainMaps, Location, MeshMap};
pub use voronoi::{PARALLEL_MIN_GENERATORS, Rect, VoronoiCells};
