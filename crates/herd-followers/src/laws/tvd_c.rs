//! `tvd-c`: `(I − ∂C/∂p) p̃̇ = K e` by faer's sparse LU, with a conditioning safeguard.
//!
//! The 2-norm condition number σ_max/σ_min of A = I − J is estimated with a few power
//! iterations: σ_max² on AᵀA (sparse products with the Jacobian blocks) and 1/σ_min² on
//! A⁻¹A⁻ᵀ (solves with the LU factors and their transpose, started from the solution itself,
//! which A⁻¹ has already tilted towards the smallest singular direction). Both are lower bounds
//! that are usually tight. When the estimate exceeds [`TVD_C_MAX_CONDITION`], the factorisation
//! fails or the solution is not finite, the law falls back to `tvd-d1` for that step and says so
//! in [`LawOutcome`]. A is assembled directly in compressed sparse columns; its pattern, faer's
//! symbolic analysis (redone only when the pattern changes), the numeric factors and faer's
//! work space are kept in [`TvdC`], so a step with an unchanged pattern does not allocate on
//! faer's simplicial path (its supernodal numeric factorisation still does).

use super::{CoverageLaw, LawOutcome, TvdD1, gained_errors};
use crate::voronoi::VoronoiCells;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::lu::{LuRef, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};
use herd_core::Vec2;

/// The 2-norm condition number cond₂(I − J) = σ_max/σ_min (as estimated by power iterations)
/// above which `tvd-c` falls back to `tvd-d1` (MATH.md §5.3).
pub const TVD_C_MAX_CONDITION: f64 = 1e3;

/// The centralised law: `(I − J) p̃̇ = K e` by a sparse LU solve, falling back to `tvd-d1`
/// for a step whose estimated cond₂(I − J) exceeds [`TVD_C_MAX_CONDITION`]. Keeps the
/// sparsity pattern, faer's symbolic analysis, the numeric factors and the work space.
#[derive(Debug, Default)]
pub struct TvdC {
    ke: Vec<Vec2>,
    rhs: Vec<f64>,
    work: Vec<f64>,
    x: Vec<f64>,
    lu: SparseLu,
    fallback: TvdD1,
}

/// A = I − J in compressed sparse columns and its LU factors, all kept across steps: the
/// symbolic analysis is redone only when the sparsity pattern changes, and the numeric factors
/// and the solves reuse their storage.
#[derive(Debug, Default)]
struct SparseLu {
    /// Column pointers, row indices (ascending within each column) and values of A.
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    val: Vec<f64>,
    /// The pattern `symbolic` was computed for.
    symbolic_col_ptr: Vec<usize>,
    symbolic_row_idx: Vec<usize>,
    symbolic: Option<SymbolicLu<usize>>,
    numeric: NumericLu<usize, f64>,
    scratch: Scratch,
    /// Assembly scratch, per block column: start, fill position, last block row seen.
    block_ptr: Vec<usize>,
    block_pos: Vec<usize>,
    block_mark: Vec<usize>,
}

/// faer's work space, grown when a factorisation or a solve needs more.
#[derive(Default)]
struct Scratch(Option<MemBuffer>);

impl std::fmt::Debug for Scratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("Scratch").field(&self.0.as_ref().map_or(0, |b| b.len())).finish()
    }
}

impl Scratch {
    /// A stack that holds `req`, or None when it cannot be allocated.
    fn stack(&mut self, req: StackReq) -> Option<&mut MemStack> {
        if !self.0.as_mut().is_some_and(|b| MemStack::new(b).can_hold(req)) {
            self.0 = None;
            self.0 = Some(MemBuffer::try_new(req).ok()?);
        }
        self.0.as_mut().map(|b| MemStack::new(b))
    }
}

impl SparseLu {
    /// Fills the CSC arrays with A = I − J for the first `n` generators. False when a
    /// neighbour index is out of range.
    fn assemble(&mut self, cells: &VoronoiCells, n: usize) -> bool {
        const NONE: usize = usize::MAX;
        // Block pattern: block row i holds columns {i} ∪ N(i); duplicates are summed.
        self.block_ptr.clear();
        self.block_ptr.resize(n + 1, 0);
        self.block_mark.clear();
        self.block_mark.resize(n, NONE);
        for i in 0..n {
            for j in std::iter::once(i).chain(cells.neighbours(i).map(|(j, _)| j)) {
                if j >= n {
                    return false;
                }
                if self.block_mark[j] != i {
                    self.block_mark[j] = i;
                    self.block_ptr[j + 1] += 1;
                }
            }
        }
        for j in 0..n {
            self.block_ptr[j + 1] += self.block_ptr[j];
        }
        let nnz = 4 * self.block_ptr[n];
        self.col_ptr.clear();
        for j in 0..n {
            let (start, len) = (self.block_ptr[j], self.block_ptr[j + 1] - self.block_ptr[j]);
            self.col_ptr.extend([4 * start, 4 * start + 2 * len]);
        }
        self.col_ptr.push(nnz);
        self.row_idx.resize(nnz, 0);
        self.val.resize(nnz, 0.0);
        self.block_pos.clear();
        self.block_pos.extend_from_slice(&self.block_ptr[..n]);
        self.block_mark.fill(NONE);
        // Rows are visited in ascending order, so every column comes out sorted.
        for i in 0..n {
            let diag = nalgebra::Matrix2::identity() - cells.jacobian_diagonal(i);
            let entries = std::iter::once((i, diag)).chain(cells.neighbours(i).map(|(j, b)| (j, -b)));
            for (j, blk) in entries {
                let duplicate = self.block_mark[j] == i;
                if !duplicate {
                    self.block_mark[j] = i;
                    self.block_pos[j] += 1;
                }
                let (start, len) = (self.block_ptr[j], self.block_ptr[j + 1] - self.block_ptr[j]);
                let local = self.block_pos[j] - 1 - start;
                for b in 0..2 {
                    let at = 4 * start + 2 * len * b + 2 * local;
                    for a in 0..2 {
                        self.row_idx[at + a] = 2 * i + a;
                        if duplicate {
                            self.val[at + a] += blk[(a, b)];
                        } else {
                            self.val[at + a] = blk[(a, b)];
                        }
                    }
                }
            }
        }
        true
    }

    /// Redoes the symbolic analysis unless the pattern is the one it was computed for.
    fn analyse(&mut self, dim: usize) -> bool {
        let same =
            self.symbolic.is_some() && self.col_ptr == self.symbolic_col_ptr && self.row_idx == self.symbolic_row_idx;
        if !same {
            self.symbolic = None;
            // Fresh numeric storage: faer grows it but never shrinks it, and its simplicial
            // factors assert that the column pointers are exactly dim + 1 long.
            self.numeric = NumericLu::new();
            self.symbolic_col_ptr.clone_from(&self.col_ptr);
            self.symbolic_row_idx.clone_from(&self.row_idx);
            let pattern = SymbolicSparseColMatRef::new_checked(dim, dim, &self.col_ptr, None, &self.row_idx);
            self.symbolic = factorize_symbolic_lu(pattern, Default::default()).ok();
        }
        self.symbolic.is_some()
    }
}

impl TvdC {
    /// The `followers.law` name.
    pub const NAME: &'static str = "tvd-c";

    /// Empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    fn centralised(&mut self, gain: f64, cells: &VoronoiCells, out: &mut [Vec2]) -> LawOutcome {
        let n = out.len();
        let dim = 2 * n;
        let fail = LawOutcome { condition_estimate: None, fell_back: true };
        let Self { ke, rhs, work, x, lu, .. } = self;
        gained_errors(cells, gain, n, ke);
        if !lu.assemble(cells, n) || !lu.analyse(dim) {
            return fail;
        }
        let SparseLu { col_ptr, row_idx, val, symbolic: Some(symbolic), numeric, scratch, .. } = lu else {
            return fail;
        };
        let par = faer::get_global_parallelism();
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_lu_scratch::<f64>(par, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, par),
            symbolic.solve_transpose_in_place_scratch::<f64>(1, par),
        ]);
        let Some(stack) = scratch.stack(req) else { return fail };
        let a = SparseColMatRef::new(SymbolicSparseColMatRef::new_checked(dim, dim, col_ptr, None, row_idx), val);
        let Ok(lu) = symbolic.factorize_numeric_lu(numeric, a, par, stack, Default::default()) else {
            return fail;
        };
        // Solve (I − J) x = K e.
        x.clear();
        x.extend(ke.iter().flat_map(|v| [v.x, v.y]));
        lu.solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(x, dim, 1), par, stack);
        if x.iter().any(|v| !v.is_finite()) {
            return fail;
        }
        let cond = condition_2(lu, par, stack, cells, x, rhs, work);
        let outcome = LawOutcome {
            condition_estimate: Some(cond),
            fell_back: !(cond.is_finite() && cond <= TVD_C_MAX_CONDITION),
        };
        if !outcome.fell_back {
            for (i, o) in out.iter_mut().enumerate() {
                *o = Vec2::new(x[2 * i], x[2 * i + 1]);
            }
        }
        outcome
    }
}

impl CoverageLaw for TvdC {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn needs_jacobian(&self) -> bool {
        true
    }

    fn velocities(&mut self, gain: f64, cells: &VoronoiCells, v_virtual: &mut [Vec2]) -> LawOutcome {
        let n = cells.len().min(v_virtual.len());
        let outcome = self.centralised(gain, cells, &mut v_virtual[..n]);
        if outcome.fell_back {
            self.fallback.apply(gain, cells, &mut v_virtual[..n]);
        }
        outcome
    }
}

/// Power-iteration estimate of cond₂(A), A = I − J, from its LU factors; `x` = A⁻¹ K e.
fn condition_2(
    lu: LuRef<'_, usize, f64>,
    par: Par,
    stack: &mut MemStack,
    cells: &VoronoiCells,
    x: &[f64],
    rhs: &mut Vec<f64>,
    work: &mut Vec<f64>,
) -> f64 {
    const ITERATIONS: usize = 8;
    let dim = x.len();
    // σ_min: power iteration on A⁻¹A⁻ᵀ from the solution x = A⁻¹ K e.
    rhs.clear();
    rhs.extend_from_slice(x);
    let mut lambda_inv = 0.0f64;
    for _ in 0..ITERATIONS {
        if !normalise(rhs) {
            break;
        }
        lu.solve_transpose_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(rhs, dim, 1), par, stack);
        lambda_inv = lambda_inv.max(rhs.iter().map(|v| v * v).sum::<f64>());
        lu.solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(rhs, dim, 1), par, stack);
    }
    // σ_max: power iteration on AᵀA.
    rhs.clear();
    rhs.extend((0..dim).map(|k| 1.0 + 0.1 * ((k * 7919) % 13) as f64));
    let mut sigma_max2 = 0.0f64;
    for _ in 0..ITERATIONS {
        if !normalise(rhs) {
            break;
        }
        apply_a(cells, rhs, work, false);
        sigma_max2 = sigma_max2.max(work.iter().map(|v| v * v).sum::<f64>());
        apply_a(cells, work, rhs, true);
    }
    if lambda_inv.is_finite() { (sigma_max2 * lambda_inv).sqrt() } else { f64::INFINITY }
}

/// Scales `v` to unit 2-norm; false (and `v` unchanged) when its norm is zero or not finite.
fn normalise(v: &mut [f64]) -> bool {
    let nrm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(nrm > 0.0 && nrm.is_finite()) {
        return false;
    }
    v.iter_mut().for_each(|x| *x /= nrm);
    true
}

/// `out = A x` (or `Aᵀ x`) for A = I − ∂C/∂p, stacked (u, v) per generator.
fn apply_a(cells: &VoronoiCells, x: &[f64], out: &mut Vec<f64>, transpose: bool) {
    let n = cells.len();
    out.clear();
    out.extend_from_slice(x);
    let get = |v: &[f64], i: usize| Vec2::new(v[2 * i], v[2 * i + 1]);
    for i in 0..n {
        let xi = get(x, i);
        let d = cells.jacobian_diagonal(i);
        let di = if transpose { d.transpose() * xi } else { d * xi };
        out[2 * i] -= di.x;
        out[2 * i + 1] -= di.y;
        for (j, b) in cells.neighbours(i) {
            if transpose {
                // (Aᵀ x)_j −= J_ijᵀ x_i
                let t = b.transpose() * xi;
                out[2 * j] -= t.x;
                out[2 * j + 1] -= t.y;
            } else {
                let t = b * get(x, j);
                out[2 * i] -= t.x;
                out[2 * i + 1] -= t.y;
            }
        }
    }
}
