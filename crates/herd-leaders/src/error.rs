//! The error enum of the leader layer.

use herd_core::InvalidKey;
use herd_core::error::Short;

/// What can go wrong building or stepping a [`crate::LeaderNetwork`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LeaderError {
    /// A `[leaders]` key failed validation (the key is relative to `[leaders]`).
    #[error("invalid [leaders] configuration: {0}")]
    Config(#[from] InvalidKey),
    /// `dt_s` is above the linear stability limit of the chosen integrator. The message is
    /// complete for a user: the caller only names the key that set `dt_s`.
    #[error(
        "{dt_s} s is above the stability limit {} s of this leader network and integrator \
         (see leaders.stiffness, leaders.damping, leaders.mass_kg, leaders.integrator)",
        Short(*limit_s)
    )]
    TimeStepTooLarge {
        /// The requested step, seconds.
        dt_s: f64,
        /// The stability limit, seconds (see [`crate::stability`]).
        limit_s: f64,
    },
    /// The stability analysis of the network gave no usable limit (NaN or ≤ 0): the
    /// parameters overflow or underflow (e.g. `mass_kg = 1e-308`).
    #[error(
        "the stability limit of this leader network is not a finite positive number ({limit_s} s): \
         leaders.mass_kg, leaders.stiffness or leaders.damping is out of range"
    )]
    StabilityUndefined {
        /// What the analysis gave, seconds.
        limit_s: f64,
    },
    /// `dt_s` is not a finite, strictly positive number.
    #[error("time step dt_s must be finite and > 0, got {dt_s}")]
    InvalidTimeStep {
        /// The requested step.
        dt_s: f64,
    },
    /// A mesh of the initial (or given) state is not strictly convex and counter-clockwise.
    #[error(
        "mesh {mesh} (leaders {corners:?}, 1-based) is not strictly convex counter-clockwise: \
         min corner cross = {} m², signed area = {} m²",
        herd_core::error::Short(*min_corner_cross),
        herd_core::error::Short(*signed_area)
    )]
    NonConvexMesh {
        /// Mesh number h, 1-based.
        mesh: usize,
        /// Corner leaders, 1-based as in the paper.
        corners: [usize; 4],
        /// Smallest corner cross product, m².
        min_corner_cross: f64,
        /// Signed area, m².
        signed_area: f64,
    },
    /// A state slice has the wrong number of leaders.
    #[error("expected {expected} leader {what}, got {got}")]
    WrongLength {
        /// What the slice holds (`positions`, `velocities`).
        what: &'static str,
        /// Number of leaders of the network.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A leader index out of range.
    #[error("leader index {index} is out of range for {count} leaders (indices are 0-based)")]
    LeaderIndex {
        /// The offending index.
        index: usize,
        /// Number of leaders.
        count: usize,
    },
    /// A caller's input for a leader is NaN or infinite.
    #[error("leader {leader} (0-based): the {what} is not finite")]
    NonFiniteInput {
        /// First offending leader, 0-based.
        leader: usize,
        /// What (`external force`).
        what: &'static str,
    },
    /// A position or velocity is NaN or infinite.
    #[error("leader {leader} (0-based) has a non-finite {what} after {steps} steps")]
    NonFiniteState {
        /// First offending leader, 0-based.
        leader: usize,
        /// `position` or `velocity`.
        what: &'static str,
        /// Steps taken so far.
        steps: u64,
    },
    /// The reference sample holds a NaN or infinite value.
    #[error("reference sample at t = {t_s} s has a non-finite {what}")]
    NonFiniteReference {
        /// Time stamp of the sample.
        t_s: f64,
        /// Which field.
        what: &'static str,
    },
    /// The start pose holds a NaN or infinite value.
    #[error("start pose must be finite, got position ({x}, {y}), heading {heading_rad} rad")]
    NonFiniteStart {
        /// x of the head centre.
        x: f64,
        /// y of the head centre.
        y: f64,
        /// heading, radians.
        heading_rad: f64,
    },
}
