//! `block-jacobi`: `p̃̇_i = (I − ∂C_i/∂p_i)⁻¹ K e_i`, the paper's displayed per-agent form.

use super::{CoverageLaw, LawOutcome};
use crate::voronoi::VoronoiCells;
use herd_core::Vec2;

/// The block-Jacobi law `p̃̇_i = (I − J_ii)⁻¹ K e_i`; a block with |det(I − J_ii)| ≤ 1e-12
/// uses Lloyd's `K e_i`. Not monotone from random states (`‖(I − J_ii)⁻¹‖` can be large).
#[derive(Clone, Copy, Debug, Default)]
pub struct BlockJacobi;

impl BlockJacobi {
    /// The `followers.law` name.
    pub const NAME: &'static str = "block-jacobi";
}

impl CoverageLaw for BlockJacobi {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn needs_jacobian(&self) -> bool {
        true
    }

    fn velocities(&mut self, gain: f64, cells: &VoronoiCells, v_virtual: &mut [Vec2]) -> LawOutcome {
        let errors = cells.centroids().iter().zip(cells.generators());
        for (i, (o, (c, p))) in v_virtual.iter_mut().zip(errors).enumerate() {
            let ke = (c - p) * gain;
            let a = nalgebra::Matrix2::identity() - cells.jacobian_diagonal(i);
            *o = if a.determinant().abs() > 1e-12 { a.try_inverse().map(|inv| inv * ke).unwrap_or(ke) } else { ke };
        }
        LawOutcome::default()
    }
}
