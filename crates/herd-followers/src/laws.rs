//! Coverage laws in the static virtual rectangle (MATH.md §5.3).
//!
//! With `e = C̃ − p̃` stacked and `J = ∂C̃/∂p̃` from [`VoronoiCells`]:
//!
//! * `lloyd`: `p̃̇ = K e`;
//! * `tvd-d1`: `p̃̇_i = K e_i + Σ_{j ∈ N_i ∪ {i}} J_ij K e_j` (one-hop, the paper's decentralised law);
//! * `tvd-c`: `(I − J) p̃̇ = K e` solved by faer's sparse LU. The 2-norm condition number
//!   σ_max/σ_min of A = I − J is estimated with a few power iterations: σ_max² on AᵀA (sparse
//!   products with the Jacobian blocks) and 1/σ_min² on A⁻¹A⁻ᵀ (solves with the LU factors and
//!   their transpose, started from the solution itself, which A⁻¹ has already tilted towards the
//!   smallest singular direction). Both are lower bounds that are usually tight. When the
//!   estimate exceeds [`TVD_C_MAX_CONDITION`], the factorisation fails or the solution is not
//!   finite, the law falls back to `tvd-d1` for that step and says so in [`LawOutcome`];
//! * `block-jacobi`: `p̃̇_i = (I − J_ii)⁻¹ K e_i` (Lloyd for a block with |det| < 1e-12).

use crate::config::LawKind;
use crate::voronoi::VoronoiCells;
use faer::linalg::solvers::SolveCore;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut};
use herd_core::Vec2;

/// cond₁(I − J) above which `tvd-c` falls back to `tvd-d1` (MATH.md §5.3).
pub const TVD_C_MAX_CONDITION: f64 = 1e3;

/// What the law did in one evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LawOutcome {
    /// `tvd-c` only: the conditioning estimate of I − J (None when the LU failed).
    pub condition_estimate: Option<f64>,
    /// `tvd-c` only: true when the step fell back to `tvd-d1`.
    pub fell_back: bool,
}

/// Reusable buffers for the laws.
#[derive(Debug, Default)]
pub struct LawSolver {
    ke: Vec<Vec2>,
    triplets: Vec<Triplet<usize, usize, f64>>,
    rhs: Vec<f64>,
    work: Vec<f64>,
    x: Vec<f64>,
}

impl LawSolver {
    /// Empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Virtual velocities `out[i]` of the generators `cells.generators()` under `law` with gain
    /// `gain`. `cells` must have a Jacobian for every law except `lloyd`.
    pub fn apply(&mut self, law: LawKind, gain: f64, cells: &VoronoiCells, out: &mut [Vec2]) -> LawOutcome {
        let n = cells.len().min(out.len());
        self.ke.clear();
        self.ke.extend(cells.centroids().iter().zip(cells.generators()).take(n).map(|(c, p)| (c - p) * gain));
        let mut outcome = LawOutcome::default();
        match law {
            LawKind::Lloyd => out[..n].copy_from_slice(&self.ke),
            LawKind::TvdD1 => self.d1(cells, &mut out[..n]),
            LawKind::BlockJacobi => {
                for i in 0..n {
                    let a = nalgebra::Matrix2::identity() - cells.jacobian_diagonal(i);
                    out[i] = if a.determinant().abs() > 1e-12 {
                        a.try_inverse().map(|inv| inv * self.ke[i]).unwrap_or(self.ke[i])
                    } else {
                        self.ke[i]
                    };
                }
            }
            LawKind::TvdC => {
                outcome = self.centralised(cells, &mut out[..n]);
                if outcome.fell_back {
                    self.d1(cells, &mut out[..n]);
                }
            }
        }
        outcome
    }

    /// Power-iteration estimate of cond₂(A), A = I − J, from its LU factors.
    fn condition_2<S: SolveCore<f64>>(&mut self, lu: &S, cells: &VoronoiCells, dim: usize) -> f64 {
        const ITERATIONS: usize = 8;
        // σ_min: power iteration on A⁻¹A⁻ᵀ from the solution x = A⁻¹ K e.
        self.rhs.clear();
        self.rhs.extend_from_slice(&self.x);
        let mut lambda_inv = 0.0f64;
        for _ in 0..ITERATIONS {
            let nrm = self.rhs.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(nrm > 0.0 && nrm.is_finite()) {
                break;
            }
            self.rhs.iter_mut().for_each(|v| *v /= nrm);
            lu.solve_transpose_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(&mut self.rhs, dim, 1));
            lambda_inv = lambda_inv.max(self.rhs.iter().map(|v| v * v).sum::<f64>());
            lu.solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(&mut self.rhs, dim, 1));
        }
        // σ_max: power iteration on AᵀA.
        self.rhs.clear();
        self.rhs.extend((0..dim).map(|k| 1.0 + 0.1 * ((k * 7919) % 13) as f64));
        let mut sigma_max2 = 0.0f64;
        for _ in 0..ITERATIONS {
            let nrm = self.rhs.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(nrm > 0.0 && nrm.is_finite()) {
                break;
            }
            self.rhs.iter_mut().for_each(|v| *v /= nrm);
            apply_a(cells, &self.rhs, &mut self.work, false);
            sigma_max2 = sigma_max2.max(self.work.iter().map(|v| v * v).sum::<f64>());
            apply_a(cells, &self.work, &mut self.rhs, true);
        }
        if lambda_inv.is_finite() { (sigma_max2 * lambda_inv).sqrt() } else { f64::INFINITY }
    }

    fn d1(&self, cells: &VoronoiCells, out: &mut [Vec2]) {
        for &i in cells.storage_order() {
            let i = i as usize;
            let mut v = self.ke[i] + cells.jacobian_diagonal(i) * self.ke[i];
            for (j, b) in cells.neighbours(i) {
                v += b * self.ke[j];
            }
            out[i] = v;
        }
    }

    fn centralised(&mut self, cells: &VoronoiCells, out: &mut [Vec2]) -> LawOutcome {
        let n = out.len();
        let dim = 2 * n;
        self.triplets.clear();
        for i in 0..n {
            let d = nalgebra::Matrix2::identity() - cells.jacobian_diagonal(i);
            for (a, b) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                self.triplets.push(Triplet::new(2 * i + a, 2 * i + b, d[(a, b)]));
            }
            for (j, blk) in cells.neighbours(i) {
                for (a, b) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                    self.triplets.push(Triplet::new(2 * i + a, 2 * j + b, -blk[(a, b)]));
                }
            }
        }
        let fail = LawOutcome { condition_estimate: None, fell_back: true };
        let Ok(mat) = SparseColMat::<usize, f64>::try_new_from_triplets(dim, dim, &self.triplets) else {
            return fail;
        };
        let Ok(lu) = mat.sp_lu() else { return fail };
        // Solve (I − J) x = K e.
        self.x.clear();
        self.x.extend(self.ke.iter().flat_map(|v| [v.x, v.y]));
        lu.solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(&mut self.x, dim, 1));
        if self.x.iter().any(|v| !v.is_finite()) {
            return fail;
        }
        let cond = self.condition_2(&lu, cells, dim);
        let outcome = LawOutcome {
            condition_estimate: Some(cond),
            fell_back: !(cond.is_finite() && cond <= TVD_C_MAX_CONDITION),
        };
        if !outcome.fell_back {
            for (i, o) in out.iter_mut().enumerate() {
                *o = Vec2::new(self.x[2 * i], self.x[2 * i + 1]);
            }
        }
        outcome
    }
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
