//! The follower layer's error type.

use herd_core::InvalidKey;
use herd_core::error::Short;

/// Everything that can go wrong in the follower layer. Every variant carries the offending
/// values; nothing in this crate panics on bad input.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FollowerError {
    /// A `[followers]` key failed validation (key path relative to `[followers]`).
    #[error("invalid [followers] configuration: {0}")]
    Config(#[from] InvalidKey),
    /// A `[safety]` key failed validation (key path relative to `[safety]`).
    #[error("invalid [safety] configuration: {0}")]
    Safety(InvalidKey),
    /// The leaders' body radius given to [`crate::Coverage::advance_among`] is negative or
    /// not finite.
    #[error("the leaders' radius must be finite and >= 0, got {0} m")]
    BadLeaderRadius(f64),
    /// The leader domain has no mesh (fewer than 4 leaders).
    #[error("the leader domain has no meshes ({leaders} leaders; at least 4 are needed)")]
    NoMeshes {
        /// Number of leader positions given.
        leaders: usize,
    },
    /// A mesh names a leader index that does not exist.
    #[error("mesh {mesh} names leader index {index}, but only {leaders} leaders exist")]
    BadMeshIndex {
        /// Mesh number (1-based).
        mesh: usize,
        /// Offending 0-based leader index.
        index: usize,
        /// Number of leaders.
        leaders: usize,
    },
    /// Meshes must be numbered 1, 2, ... in slice order (head first).
    #[error("mesh at position {position} has number {number}, expected {expected}")]
    MeshOrder {
        /// 0-based position in the mesh slice.
        position: usize,
        /// The number it carries.
        number: usize,
        /// The number it should carry.
        expected: usize,
    },
    /// Leader velocities and positions differ in length.
    #[error("{velocities} leader velocities given for {positions} leader positions")]
    VelocityCount {
        /// Number of positions.
        positions: usize,
        /// Number of velocities.
        velocities: usize,
    },
    /// A leader position or velocity is NaN or infinite.
    #[error("leader {index} has a non-finite position ({px}, {py}) or velocity ({vx}, {vy})")]
    NonFiniteLeader {
        /// 0-based leader index.
        index: usize,
        /// Position x.
        px: f64,
        /// Position y.
        py: f64,
        /// Velocity x.
        vx: f64,
        /// Velocity y.
        vy: f64,
    },
    /// The domain's spacing, which sizes the virtual rectangle, is not finite and positive.
    #[error("the domain's spacing_m must be finite and > 0, got {0}")]
    BadSpacing(f64),
    /// Three corners of a mesh are (nearly) collinear: no perspective map exists.
    #[error("mesh {mesh} is degenerate: three corners are collinear (relative measure {measure:e})")]
    DegenerateMesh {
        /// Mesh number (1-based; 0 for a quadrilateral given directly).
        mesh: usize,
        /// The smallest relative projective-basis coefficient found.
        measure: f64,
    },
    /// The rectangle given to the Voronoi routine is not finite and positive.
    #[error("the coverage rectangle must have finite positive sides, got {width} x {height}")]
    BadRectangle {
        /// Width.
        width: f64,
        /// Height.
        height: f64,
    },
    /// A generator given to the Voronoi routine lies outside its rectangle or is not finite.
    #[error("generator {index} = ({x}, {y}) is not finite or lies outside [0, {width}] x [0, {height}]")]
    GeneratorOutside {
        /// Index of the generator.
        index: usize,
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// Rectangle width.
        width: f64,
        /// Rectangle height.
        height: f64,
    },
    /// No generators were given.
    #[error("the Voronoi routine needs at least one generator")]
    NoGenerators,
    /// More followers than the index type supports.
    #[error("{0} followers requested; at most 10 000 000 are supported")]
    TooMany(usize),
    /// spade refused a point (too large, too small or NaN).
    #[error("Delaunay triangulation failed")]
    Triangulation(#[from] spade::InsertionError),
    /// spade's bulk load returned a triangulation that misses a vertex or has a triangle that
    /// is not strictly counter-clockwise (an internal check; never seen).
    #[error("spade returned an incomplete or inverted triangulation ({vertices} vertices expected)")]
    TriangulationIncomplete {
        /// Vertices (generators and ghosts) the triangulation should hold.
        vertices: usize,
    },
    /// Coincident generators could not be separated.
    #[error("{count} generators remain coincident after separation attempts")]
    Coincident {
        /// How many generators were still missing from the triangulation.
        count: usize,
    },
    /// A follower position became non-finite (e.g. from non-finite leader velocities).
    #[error("follower {index} has a non-finite position ({x}, {y})")]
    NonFiniteFollower {
        /// Follower index.
        index: usize,
        /// x.
        x: f64,
        /// y.
        y: f64,
    },
    /// `advance` was given a negative or non-finite time step.
    #[error("dt_s must be finite and >= 0, got {0}")]
    BadTimeStep(f64),
    /// `advance` was given a step longer than the safety filter's barrier allows:
    /// `barrier_rate · dt_s > 1` (see [`crate::check_time_step`]).
    #[error(
        "followers.barrier_rate = {} 1/s times dt_s = {} s is {}, above 1: the followers' safety filter needs \
         barrier_rate · dt_s <= 1 (lower followers.barrier_rate or shorten the step)",
        Short(*barrier_rate),
        Short(*dt_s),
        Short(barrier_rate * dt_s)
    )]
    BarrierStep {
        /// `followers.barrier_rate`, 1/s.
        barrier_rate: f64,
        /// The step given, s.
        dt_s: f64,
    },
    /// [`crate::Coverage::set_commands`] was given the wrong number of velocities.
    #[error("{given} follower commands given, expected {expected}")]
    CommandCount {
        /// Given.
        given: usize,
        /// Expected (the number of followers).
        expected: usize,
    },
    /// [`crate::Coverage::set_commands`] was given a NaN or infinite velocity.
    #[error("follower command {index} is not finite: ({vx}, {vy})")]
    NonFiniteCommand {
        /// Follower index.
        index: usize,
        /// vx.
        vx: f64,
        /// vy.
        vy: f64,
    },
    /// The number of world positions given does not match.
    #[error("{given} follower positions given, expected {expected}")]
    PositionCount {
        /// Given.
        given: usize,
        /// Expected.
        expected: usize,
    },
}
