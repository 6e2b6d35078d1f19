//! The linearised operators as block-tridiagonal matrices over the ladder's rows, and the
//! block Cholesky factorisation that decides whether a combination of them is positive
//! definite (see the parent module's docs for why that is all the stability limit needs).
//!
//! Row r holds the four unknowns `(x, y)` of leaders 2r and 2r + 1 (0-based). Every spring
//! joins two leaders of the same row or of consecutive rows, so K and C are block tridiagonal
//! with 4 × 4 blocks; and the ladder is uniform: all interior rows have the same diagonal
//! block, every pair of consecutive rows the same coupling block, and only the head row
//! (head terms, no row in front) and the tail row (no row behind) differ.

use super::LinearisedOperators;
use crate::config::LeadersConfig;
use crate::topology::Ladder;
use nalgebra::{Matrix4, Vector4};

/// One 4 × 4 block.
pub(super) type Block = Matrix4<f64>;
/// The four unknowns of one row.
pub(super) type RowVector = Vector4<f64>;

/// A symmetric block-tridiagonal operator with the ladder's pattern, for any number of rows
/// (at least 2): diagonal block `head` on row 0, `tail` on the last row, `mid` on every row in
/// between, and `off` = A_{r, r+1} between every pair of consecutive rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct RowBlocks {
    /// Diagonal block of row 0.
    pub head: Block,
    /// Diagonal block of rows 1 ..= R − 2.
    pub mid: Block,
    /// Diagonal block of row R − 1.
    pub tail: Block,
    /// Coupling A_{r, r+1} of row r to row r + 1 (A_{r+1, r} is its transpose).
    pub off: Block,
}

impl RowBlocks {
    /// The blocks of K and C (in that order) for every ladder with `params`, read off the
    /// operators of the six-leader ladder (the shortest with an interior row; four leaders
    /// when `count` is 4 — the head and tail blocks are the same either way) by applying them
    /// to unit vectors. So they are, by construction, those of
    /// [`LinearisedOperators::apply_stiffness`] and [`LinearisedOperators::apply_damping`].
    /// The rest directions do not depend on the spacing, so the prototype has spacing 1 m.
    pub fn of_ladder(leader_count: usize, params: &LeadersConfig) -> (Self, Self) {
        let m = if leader_count <= 4 { 4 } else { 6 };
        let ladder = Ladder::new(m, 1.0).expect("a 4- or 6-leader ladder of spacing 1 m is valid");
        let (k, c) = LinearisedOperators::at_rest(&ladder, params).dense();
        let rows = m / 2;
        let pick = |a: &nalgebra::DMatrix<f64>| {
            let block = |r: usize, s: usize| Block::from_fn(|i, j| a[(4 * r + i, 4 * s + j)]);
            Self {
                head: block(0, 0),
                mid: block(rows / 2, rows / 2),
                tail: block(rows - 1, rows - 1),
                off: block(0, 1),
            }
        };
        (pick(&k), pick(&c))
    }

    /// The zero operator.
    pub fn zero() -> Self {
        Self { head: Block::zeros(), mid: Block::zeros(), tail: Block::zeros(), off: Block::zeros() }
    }

    /// Diagonal block of row `r` of `rows`.
    fn diagonal(&self, r: usize, rows: usize) -> &Block {
        if r == 0 {
            &self.head
        } else if r + 1 == rows {
            &self.tail
        } else {
            &self.mid
        }
    }

    /// Gershgorin's bound on the spectrum's magnitude: the largest absolute row sum over
    /// `rows` rows (an upper bound on λ_max); NaN if an entry is not finite.
    pub fn gershgorin(&self, rows: usize) -> f64 {
        if ![self.head, self.mid, self.tail, self.off].iter().all(|b| b.iter().all(|x| x.is_finite())) {
            return f64::NAN;
        }
        let row_sum = |d: &Block, next: bool, prev: bool, i: usize| {
            let mut s: f64 = (0..4).map(|j| d[(i, j)].abs()).sum();
            if next {
                s += (0..4).map(|j| self.off[(i, j)].abs()).sum::<f64>();
            }
            if prev {
                s += (0..4).map(|j| self.off[(j, i)].abs()).sum::<f64>();
            }
            s
        };
        let mut g: f64 = 0.0;
        for i in 0..4 {
            g = g.max(row_sum(&self.head, true, false, i)).max(row_sum(&self.tail, false, true, i));
            if rows > 2 {
                g = g.max(row_sum(&self.mid, true, true, i));
            }
        }
        g
    }

    /// Every block times `f`.
    pub fn scaled(&self, f: f64) -> Self {
        Self { head: self.head * f, mid: self.mid * f, tail: self.tail * f, off: self.off * f }
    }

    /// `xᵀ A x` over `x.len()` rows.
    pub fn quadratic_form(&self, x: &[RowVector]) -> f64 {
        let rows = x.len();
        let mut s = 0.0;
        for r in 0..rows {
            s += x[r].dot(&(self.diagonal(r, rows) * x[r]));
            if r + 1 < rows {
                s += 2.0 * x[r].dot(&(self.off * x[r + 1]));
            }
        }
        s
    }

    /// `a I − b C − c K` with `self` = K and `c_blocks` = C, the identity shifted down by
    /// `margin`.
    pub fn combine(k: &Self, c_blocks: &Self, a: f64, b: f64, c: f64, margin: f64) -> Self {
        let d = |kb: &Block, cb: &Block| Block::identity() * (a - margin) - cb * b - kb * c;
        Self {
            head: d(&k.head, &c_blocks.head),
            mid: d(&k.mid, &c_blocks.mid),
            tail: d(&k.tail, &c_blocks.tail),
            off: -(c_blocks.off * b) - k.off * c,
        }
    }
}

/// The lower Cholesky factor of the symmetric block `a` (its lower triangle is read), or `None`
/// unless every pivot is positive (so also on NaN).
fn cholesky(a: &Block) -> Option<Block> {
    let mut l = Block::zeros();
    for j in 0..4 {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let ljj = d.sqrt();
        l[(j, j)] = ljj;
        let inv = 1.0 / ljj;
        for i in j + 1..4 {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s * inv;
        }
    }
    Some(l)
}

/// `L⁻¹ B` for a lower-triangular `l` with a positive diagonal.
fn lower_solve(l: &Block, b: &Block) -> Block {
    let mut w = *b;
    for col in 0..4 {
        for i in 0..4 {
            let mut s = w[(i, col)];
            for k in 0..i {
                s -= l[(i, k)] * w[(k, col)];
            }
            w[(i, col)] = s / l[(i, i)];
        }
    }
    w
}

/// `D − WᵀW`, symmetric.
fn minus_gram(d: &Block, w: &Block) -> Block {
    let mut out = *d;
    for i in 0..4 {
        for j in 0..=i {
            let s = d[(i, j)] - w.column(i).dot(&w.column(j));
            out[(i, j)] = s;
            out[(j, i)] = s;
        }
    }
    out
}

/// Whether the `rows`-row matrix `a` is positive definite, by block Cholesky (`A = L Lᵀ`,
/// L block lower bidiagonal) without storing the factor: O(rows) time, O(1) memory.
pub(super) fn is_positive_definite(a: &RowBlocks, rows: usize) -> bool {
    let mut d = a.head;
    for r in 0..rows {
        let Some(l) = cholesky(&d) else { return false };
        if r + 1 == rows {
            break;
        }
        let w = lower_solve(&l, &a.off);
        d = minus_gram(a.diagonal(r + 1, rows), &w);
    }
    true
}

/// The block Cholesky factor of a positive definite block-tridiagonal matrix, kept for
/// solves: the diagonal factors `L_r` and the sub-diagonal blocks `W_r = L_r⁻¹ A_{r, r+1}`
/// (so that `A = L Lᵀ` with `L_{r+1, r} = W_rᵀ`).
#[derive(Clone, Debug, Default)]
pub(super) struct Factor {
    l: Vec<Block>,
    w: Vec<Block>,
}

impl Factor {
    /// Factors `a` (`rows` rows) into `self`; false, leaving `self` unusable, unless `a` is
    /// positive definite.
    pub fn factor(&mut self, a: &RowBlocks, rows: usize) -> bool {
        self.l.clear();
        self.w.clear();
        let mut d = a.head;
        for r in 0..rows {
            let Some(l) = cholesky(&d) else { return false };
            self.l.push(l);
            if r + 1 == rows {
                break;
            }
            let w = lower_solve(&l, &a.off);
            d = minus_gram(a.diagonal(r + 1, rows), &w);
            self.w.push(w);
        }
        true
    }

    /// `x ← A⁻¹ x` (forward then backward substitution).
    pub fn solve(&self, x: &mut [RowVector]) {
        let rows = self.l.len();
        debug_assert_eq!(x.len(), rows);
        for r in 0..rows {
            if r > 0 {
                x[r] -= self.w[r - 1].tr_mul(&x[r - 1]);
            }
            x[r] = lower_vector_solve(&self.l[r], &x[r]);
        }
        for r in (0..rows).rev() {
            if r + 1 < rows {
                x[r] -= self.w[r] * x[r + 1];
            }
            x[r] = upper_vector_solve(&self.l[r], &x[r]);
        }
    }
}

/// `L⁻¹ v`.
fn lower_vector_solve(l: &Block, v: &RowVector) -> RowVector {
    let mut z = *v;
    for i in 0..4 {
        for k in 0..i {
            z[i] -= l[(i, k)] * z[k];
        }
        z[i] /= l[(i, i)];
    }
    z
}

/// `L⁻ᵀ v`.
fn upper_vector_solve(l: &Block, v: &RowVector) -> RowVector {
    let mut z = *v;
    for i in (0..4).rev() {
        for k in i + 1..4 {
            z[i] -= l[(k, i)] * z[k];
        }
        z[i] /= l[(i, i)];
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::DamperKind;
    use nalgebra::DMatrix;

    fn dense_of_blocks(a: &RowBlocks, rows: usize) -> DMatrix<f64> {
        let n = 4 * rows;
        let mut out = DMatrix::zeros(n, n);
        for r in 0..rows {
            out.view_mut((4 * r, 4 * r), (4, 4)).copy_from(a.diagonal(r, rows));
            if r + 1 < rows {
                out.view_mut((4 * r, 4 * r + 4), (4, 4)).copy_from(&a.off);
                out.view_mut((4 * r + 4, 4 * r), (4, 4)).copy_from(&a.off.transpose());
            }
        }
        out
    }

    #[test]
    fn row_blocks_are_the_linearised_operators_of_every_ladder_length() {
        for damper in [DamperKind::Isotropic, DamperKind::Axial] {
            for (count, spacing_m) in [(4, 1.0), (6, 0.3), (8, 2.0), (10, 1.0), (30, 7.5)] {
                let params = LeadersConfig { count, spacing_m, damper, orienting_gain: 35.0, ..Default::default() };
                let (k, c) = RowBlocks::of_ladder(count, &params);
                let ops = LinearisedOperators::at_rest(&Ladder::new(count, spacing_m).unwrap(), &params);
                for (blocks, stiffness) in [(k, true), (c, false)] {
                    let (dense_k, dense_c) = ops.dense();
                    let want = if stiffness { dense_k } else { dense_c };
                    let got = dense_of_blocks(&blocks, count / 2);
                    let err = (&want - &got).abs().max();
                    assert!(err <= 1e-12 * want.abs().max(), "M = {count}, {damper:?}, K: {stiffness}: {err}");
                }
            }
        }
    }

    #[test]
    fn factor_solves_and_decides_definiteness() {
        let (k, _) = RowBlocks::of_ladder(10, &LeadersConfig::default());
        let rows = 7;
        let lambda = dense_of_blocks(&k, rows).symmetric_eigenvalues().max();
        let shifted = |s: f64| RowBlocks::combine(&k, &RowBlocks::zero(), s, 0.0, 1.0, 0.0);
        assert!(is_positive_definite(&shifted(lambda * (1.0 + 1e-12)), rows));
        assert!(!is_positive_definite(&shifted(lambda * (1.0 - 1e-12)), rows));
        let a = shifted(1.5 * lambda);
        let mut f = Factor::default();
        assert!(f.factor(&a, rows));
        let b: Vec<RowVector> = (0..rows).map(|r| RowVector::new(1.0, r as f64, -0.5, 2.0)).collect();
        let mut x = b.clone();
        f.solve(&mut x);
        let dense = dense_of_blocks(&a, rows);
        let xv = DMatrix::from_iterator(4 * rows, 1, x.iter().flat_map(|v| v.iter().copied()));
        let bv = DMatrix::from_iterator(4 * rows, 1, b.iter().flat_map(|v| v.iter().copied()));
        assert!((dense * xv - bv).abs().max() < 1e-9);
        assert!(!f.factor(&shifted(0.5 * lambda), rows));
        assert!(!is_positive_definite(&shifted(f64::NAN), rows));
    }
}
