//! The world a run may change between steps: the [`WorldModel`] seam.
//!
//! The simulation asks its world model before every step whether the world changed; the
//! leaders sense, and the metrics measure clearance against, the world it returns. Today's
//! scenarios are static ([`StaticWorld`]); moving obstacles and worlds discovered online are
//! new implementations of this trait, not edits to the run loop.

use herd_core::World;

/// A world that may change between steps.
pub trait WorldModel: Send + std::fmt::Debug {
    /// The world as it is now.
    fn world(&self) -> &World;

    /// Brings the world to time `t_s` (the start of the next step). Returns true when it
    /// changed. Called once per step, so it must be cheap when nothing moves.
    fn advance_to(&mut self, t_s: f64) -> bool;
}

/// A world that never changes: the scenario's `[world]`.
#[derive(Clone, Debug)]
pub struct StaticWorld(pub World);

impl WorldModel for StaticWorld {
    fn world(&self) -> &World {
        &self.0
    }

    fn advance_to(&mut self, _t_s: f64) -> bool {
        false
    }
}
