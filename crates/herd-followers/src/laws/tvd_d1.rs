//! `tvd-d1`: `p̃̇ = (I + ∂C/∂p) K e`, the paper's decentralised one-hop law.

use super::{CoverageLaw, LawOutcome, gained_errors};
use crate::parallel::min_split;
use crate::voronoi::VoronoiCells;
use herd_core::Vec2;
use rayon::prelude::*;

/// The one-hop law `p̃̇_i = K e_i + Σ_{j ∈ N_i ∪ {i}} J_ij K e_j`. Keeps its buffers.
#[derive(Clone, Debug, Default)]
pub struct TvdD1 {
    ke: Vec<Vec2>,
    /// K e and the result in the cells' slot order.
    ke_slot: Vec<Vec2>,
    v_slot: Vec<Vec2>,
}

impl TvdD1 {
    /// The `followers.law` name.
    pub const NAME: &'static str = "tvd-d1";

    /// Empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// TVD-D1, row by row in the cells' slot (Morton) order, so that the neighbours' K e read
    /// memory that is close together; then scattered back to generator ids.
    pub(crate) fn apply(&mut self, gain: f64, cells: &VoronoiCells, out: &mut [Vec2]) {
        let n = cells.len().min(out.len());
        let out = &mut out[..n];
        gained_errors(cells, gain, n, &mut self.ke);
        let ids = cells.slot_ids();
        let diag = cells.slot_diagonal();
        self.ke_slot.clear();
        self.ke_slot.extend(ids.iter().map(|&i| self.ke.get(i.index()).copied().unwrap_or_else(Vec2::zeros)));
        self.v_slot.resize(ids.len(), Vec2::zeros());
        let ke = &self.ke_slot;
        let row = |(k, o): (usize, &mut Vec2)| {
            let (js, blocks) = cells.slot_row(k);
            let mut v = ke[k] + diag.get(k).map_or_else(Vec2::zeros, |d| d * ke[k]);
            for (&j, b) in js.iter().zip(blocks) {
                v += b * ke[j.index()];
            }
            *o = v;
        };
        self.v_slot.par_iter_mut().enumerate().with_min_len(min_split(out.len(), 1024)).for_each(row);
        for (&i, v) in ids.iter().zip(&self.v_slot) {
            if let Some(o) = out.get_mut(i.index()) {
                *o = *v;
            }
        }
    }
}

impl CoverageLaw for TvdD1 {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn needs_jacobian(&self) -> bool {
        true
    }

    fn velocities(&mut self, gain: f64, cells: &VoronoiCells, v_virtual: &mut [Vec2]) -> LawOutcome {
        self.apply(gain, cells, v_virtual);
        LawOutcome::default()
    }
}
