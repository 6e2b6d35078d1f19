//! # herd-leaders: layer 2 of swarm herding, the leaders as a mass-spring-damper ladder
//!
//! This crate owns the leader layer of Xu & Diaz-Mercado's scheme (the paper's Section 2,
//! MATH.md §1–§3 and §7):
//!
//! - the ladder topology as a `petgraph` undirected graph: rungs, rails and both diagonals
//!   of every mesh ([`topology`]);
//! - the forces, computed per leader from a local view only: springs and dampers to its
//!   neighbours, friction, tracking and orienting on the head, obstacle sensing ([`forces`]);
//! - the state and its integrators (semi-implicit Euler, RK4), with the time-step limit
//!   derived from the linearised network ([`network`], [`stability`]);
//! - per-step monitors: strains against the Lemma's bound, mesh convexity and area, obstacle
//!   clearance, non-finite state ([`monitor`]);
//! - the `[leaders]` table of a scenario ([`config`]).
//!
//! It exposes its time-varying domain to layer 3 through [`herd_core::LeaderDomain`].
//!
//! ## Boundaries
//! `herd-leaders` depends on `herd-core` only. It must never depend on `herd-planner`,
//! `herd-followers`, `herd-render` or `herd-sim`: it receives the reference as a
//! [`herd_core::ReferenceSample`] and the environment as a [`herd_core::World`], and knows
//! nothing of followers. Everything is `f64`.
#![warn(missing_docs)]

pub mod config;
pub mod error;
pub mod forces;
pub mod monitor;
pub mod network;
pub mod stability;
pub mod topology;

pub use config::{DamperKind, IntegratorKind, LeadersConfig};
pub use error::LeaderError;
pub use forces::{HeadReference, LocalView, NeighbourState, leader_force};
pub use monitor::{EXACT_CONVEXITY_STRAIN, LEMMA_STRAIN_BOUND, NetworkMonitor};
pub use network::LeaderNetwork;
pub use stability::{LinearisedOperators, StabilityLimits};
pub use topology::{Ladder, SpringKind};
