//! Coverage laws in the static virtual rectangle (MATH.md §5.3), behind the [`CoverageLaw`]
//! seam, and the [`LawRegistry`] that builds one from `followers.law`.
//!
//! With `e = C̃ − p̃` stacked and `J = ∂C̃/∂p̃` from [`VoronoiCells`], the built-ins are
//!
//! * [`Lloyd`] (`lloyd`): `p̃̇ = K e`;
//! * [`TvdD1`] (`tvd-d1`): `p̃̇_i = K e_i + Σ_{j ∈ N_i ∪ {i}} J_ij K e_j` (one-hop, the paper's
//!   decentralised law);
//! * [`TvdC`] (`tvd-c`): `(I − J) p̃̇ = K e` solved by faer's sparse LU, with a conditioning
//!   safeguard that falls back to `tvd-d1` (see [`TVD_C_MAX_CONDITION`]);
//! * [`BlockJacobi`] (`block-jacobi`): `p̃̇_i = (I − J_ii)⁻¹ K e_i` (Lloyd for a block with
//!   |det| < 1e-12).
//!
//! Each law owns its scratch buffers, so that a warm step allocates nothing (except `tvd-c`
//! inside faer's supernodal factorisation).

mod block_jacobi;
mod lloyd;
mod registry;
mod tvd_c;
mod tvd_d1;

pub use block_jacobi::BlockJacobi;
pub use lloyd::Lloyd;
pub use registry::{LawConstructor, LawRegistry};
pub(crate) use registry::{built_in, check_law_name};
pub use tvd_c::{TVD_C_MAX_CONDITION, TvdC};
pub use tvd_d1::TvdD1;

use crate::voronoi::VoronoiCells;
use herd_core::Vec2;

/// What a law did in one evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LawOutcome {
    /// `tvd-c` only: the conditioning estimate of I − J (None when the LU failed).
    pub condition_estimate: Option<f64>,
    /// `tvd-c` only: true when the step fell back to `tvd-d1`.
    pub fell_back: bool,
}

/// A coverage law: virtual-frame velocities of the generators from their Voronoi cells.
///
/// Object-safe; [`crate::Coverage`] holds one as `Box<dyn CoverageLaw>`, built by a
/// [`LawRegistry`] from `followers.law` or supplied by the caller. A law is called once per
/// coverage update and should keep its buffers between calls (a warm step of the built-ins
/// `lloyd`, `tvd-d1` and `block-jacobi` allocates nothing).
///
/// A law of one's own, registered under a new name:
///
/// ```
/// use herd_core::Vec2;
/// use herd_followers::{CoverageLaw, FollowersConfig, LawOutcome, LawRegistry, VoronoiCells};
///
/// /// Lloyd at half the gain.
/// #[derive(Debug)]
/// struct HalfLloyd;
///
/// impl CoverageLaw for HalfLloyd {
///     fn name(&self) -> &str {
///         "half-lloyd"
///     }
///     fn needs_jacobian(&self) -> bool {
///         false
///     }
///     fn velocities(&mut self, gain: f64, cells: &VoronoiCells, v_virtual: &mut [Vec2]) -> LawOutcome {
///         for ((v, c), p) in v_virtual.iter_mut().zip(cells.centroids()).zip(cells.generators()) {
///             *v = (c - p) * (0.5 * gain);
///         }
///         LawOutcome::default()
///     }
/// }
///
/// let mut laws = LawRegistry::default();
/// laws.register("half-lloyd", |_: &FollowersConfig| Ok(Box::new(HalfLloyd) as Box<dyn CoverageLaw>));
/// let cfg = FollowersConfig { law: "half-lloyd".into(), ..FollowersConfig::default() };
/// cfg.validate_with(&laws).unwrap();
/// assert!(cfg.validate().is_err(), "not a built-in");
/// assert_eq!(laws.build(&cfg).unwrap().name(), "half-lloyd");
/// assert_eq!(laws.names().collect::<Vec<_>>(), ["lloyd", "tvd-d1", "tvd-c", "block-jacobi", "half-lloyd"]);
/// ```
pub trait CoverageLaw: Send + Sync + std::fmt::Debug {
    /// The `followers.law` name it is registered under.
    fn name(&self) -> &str;

    /// Whether it reads ∂C/∂p (the Voronoi pass then computes the Jacobian); Lloyd does not.
    fn needs_jacobian(&self) -> bool;

    /// Virtual-frame velocities `v_virtual[i]` of the generators `cells.generators()` (for
    /// `i < min(cells.len(), v_virtual.len())`) with gain K = `gain`. When
    /// [`Self::needs_jacobian`] is true, `cells` holds ∂C/∂p.
    fn velocities(&mut self, gain: f64, cells: &VoronoiCells, v_virtual: &mut [Vec2]) -> LawOutcome;
}

/// `ke[i] = K (C̃_i − p̃_i)` for the first `n` generators, into a reused buffer.
fn gained_errors(cells: &VoronoiCells, gain: f64, n: usize, ke: &mut Vec<Vec2>) {
    ke.clear();
    ke.extend(cells.centroids().iter().zip(cells.generators()).take(n).map(|(c, p)| (c - p) * gain));
}
