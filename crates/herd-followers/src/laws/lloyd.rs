//! `lloyd`: `p̃̇ = K (C̃ − p̃)`.

use super::{CoverageLaw, LawOutcome};
use crate::voronoi::VoronoiCells;
use herd_core::Vec2;

/// Lloyd's law `p̃̇ = K e`: every generator moves towards its centroid. Needs no Jacobian.
#[derive(Clone, Copy, Debug, Default)]
pub struct Lloyd;

impl Lloyd {
    /// The `followers.law` name.
    pub const NAME: &'static str = "lloyd";
}

impl CoverageLaw for Lloyd {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn needs_jacobian(&self) -> bool {
        false
    }

    fn velocities(&mut self, gain: f64, cells: &VoronoiCells, v_virtual: &mut [Vec2]) -> LawOutcome {
        for ((o, c), p) in v_virtual.iter_mut().zip(cells.centroids()).zip(cells.generators()) {
            *o = (c - p) * gain;
        }
        LawOutcome::default()
    }
}
