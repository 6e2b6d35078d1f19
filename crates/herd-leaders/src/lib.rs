//! # herd-leaders: layer 2 of swarm herding, the leaders as a mass-spring-damper ladder
//!
//! This crate owns the leader layer of Xu & Diaz-Mercado's scheme (the paper's Section 2,
//! MATH.md §1–§3 and §7):
//!
//! - the ladder topology as a `petgraph` undirected graph: rungs, rails and both diagonals
//!   of every mesh ([`topology`]);
//! - the forces, computed per leader from a local view only: springs and dampers to its
//!   neighbours, friction, tracking and orienting on the head, obstacle sensing ([`forces`]);
//! - the safety filter (`obstacle_response = "barrier"`, the default): a discrete
//!   control-barrier condition on each leader's velocity that keeps it `min_clearance_m` from
//!   every obstacle whatever the other forces, proved by convexity ([`barrier`]);
//! - the state and its integrators (semi-implicit Euler, RK4), with the time-step limit
//!   derived from the linearised network ([`network`], [`stability`]);
//! - per-step monitors: strains against the Lemma's bound, mesh convexity and area, obstacle
//!   clearance, springs crossing obstacles, the filter's activity, non-finite state
//!   ([`monitor`]);
//! - the `[leaders]` table of a scenario ([`config`]).
//!
//! It exposes its time-varying domain to layer 3 through [`herd_core::LeaderDomain`].
//!
//! ```
//! use herd_core::rng::{Stream, seeded_stream};
//! use herd_core::{Aabb2, Pose2, ReferencePath, ReferenceTrajectory, Vec2, World};
//! use herd_leaders::{LeaderNetwork, LeadersConfig};
//!
//! let world = World::new(Aabb2::new(Vec2::new(-10.0, -10.0), Vec2::new(30.0, 10.0)), vec![])?;
//! let path = ReferencePath::through(&[Vec2::new(0.0, 0.0), Vec2::new(20.0, 0.0)])?;
//! let gamma = ReferenceTrajectory::new(path, 1.0, 2.0);
//!
//! // Ten leaders at rest on the start of the path, heading along it.
//! let start = Pose2 { position: Vec2::zeros(), heading_rad: 0.0 };
//! let cfg = LeadersConfig::default();
//! let mut leaders = LeaderNetwork::new(&cfg, start, &mut seeded_stream(7, Stream::LeaderInit))?;
//! let dt_s = 1e-3;
//! leaders.check_time_step(dt_s)?; // below the integrator's stability limit
//! for k in 0..5_000 {
//!     leaders.step(&gamma.sample(k as f64 * dt_s), &world, dt_s)?;
//! }
//! let head = leaders.head_center();
//! println!("after 5 s the head is at ({:.2}, {:.2})", head.x, head.y);
//! assert!(head.x > 1.0 && head.y.abs() < 0.1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Boundaries
//! `herd-leaders` depends on `herd-core` only. It must never depend on `herd-planner`,
//! `herd-followers`, `herd-render` or `herd-sim`: it receives the reference as a
//! [`herd_core::ReferenceSample`] and the environment as a [`herd_core::World`], and knows
//! nothing of followers. Everything is `f64`.
#![warn(missing_docs)]

pub mod barrier;
pub mod config;
pub mod error;
pub mod forces;
pub mod monitor;
pub mod network;
pub mod stability;
pub mod topology;

pub use config::{DamperKind, IntegratorKind, LeadersConfig, ObstacleResponse};
pub use error::LeaderError;
pub use forces::{HeadReference, LocalView, NeighbourState, leader_force};
pub use monitor::{EXACT_CONVEXITY_STRAIN, LEMMA_STRAIN_BOUND, NetworkMonitor};
pub use network::LeaderNetwork;
pub use stability::{LinearisedOperators, StabilityLimits};
pub use topology::{Ladder, SpringKind};
