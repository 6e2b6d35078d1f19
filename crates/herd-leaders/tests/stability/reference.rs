//! Reference values for the stability limit, computed independently of the crate's method:
//! dense symmetric eigen-solves (small M) and the Lanczos process with regula falsi in h that
//! the crate used before (any M; slow, O(M²)), both on the sufficient condition
//! `λ_max(h² K + 2h C) < 4` itself.

use herd_core::Vec2;
use herd_leaders::LinearisedOperators;
use nalgebra::DMatrix;

/// Dense K and C (2M × 2M) from the sparse operators.
pub fn dense(ops: &LinearisedOperators) -> (DMatrix<f64>, DMatrix<f64>) {
    ops.dense()
}

/// (λ_max(K), λ_max(C), the largest h with λ_max(h²K + 2hC) < 4) from dense eigen-solves,
/// the last by bisection in h to 1e-15 relative.
pub fn dense_limits(k: &DMatrix<f64>, c: &DMatrix<f64>) -> (f64, f64, f64) {
    let lk = k.clone().symmetric_eigenvalues().max();
    let lc = c.clone().symmetric_eigenvalues().max();
    let f = |h: f64| (k * (h * h) + c * (2.0 * h)).symmetric_eigenvalues().max() - 4.0;
    let h = root_of_increasing(f, lk, lc);
    (lk, lc, h)
}

/// The root of an increasing f on the bracket `4/(λ_C + √(λ_C² + 4λ_K)) ≤ h ≤
/// min(2/√λ_K, 2/λ_C)`, by bisection.
fn root_of_increasing(mut f: impl FnMut(f64) -> f64, lk: f64, lc: f64) -> f64 {
    let mut lo = 4.0 / (lc + (lc * lc + 4.0 * lk).sqrt());
    let mut hi = f64::INFINITY;
    if lk > 0.0 {
        hi = hi.min(2.0 / lk.sqrt());
    }
    if lc > 0.0 {
        hi = hi.min(2.0 / lc);
    }
    lo *= 1.0 - 1e-12;
    hi *= 1.0 + 1e-12;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if hi - lo <= 1e-15 * hi || mid <= lo || mid >= hi {
            break;
        }
        if f(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

/// (λ_max(K), λ_max(C), the semi-implicit Euler limit) by the Lanczos process (Ritz values
/// converged to 1e-14 relative) and regula falsi in h (Illinois): the crate's former method.
pub fn lanczos_limits(ops: &LinearisedOperators) -> (f64, f64, f64) {
    let lk = lanczos_max(ops, 1.0, 0.0);
    let lc = lanczos_max(ops, 0.0, 1.0);
    let f = |h: f64| lanczos_max(ops, h * h, 2.0 * h) - 4.0;
    let mut lo = 4.0 / (lc + (lc * lc + 4.0 * lk).sqrt());
    let mut hi = (2.0 / lk.sqrt()).min(2.0 / lc);
    let (mut f_lo, mut f_hi) = (f(lo), f(hi).max(0.0));
    let mut side = 0;
    for _ in 0..200 {
        if !(f_lo < 0.0 && hi - lo > 1e-13 * hi) {
            break;
        }
        let h = match (lo * f_hi - hi * f_lo) / (f_hi - f_lo) {
            h if h > lo && h < hi => h,
            _ => 0.5 * (lo + hi),
        };
        let fh = f(h);
        if fh < 0.0 {
            (lo, f_lo) = (h, fh);
            if side == -1 {
                f_hi *= 0.5;
            }
            side = -1;
        } else {
            (hi, f_hi) = (h, fh);
            if side == 1 {
                f_lo *= 0.5;
            }
            side = 1;
        }
    }
    (lk, lc, lo)
}

fn dot(u: &[Vec2], w: &[Vec2]) -> f64 {
    u.iter().zip(w).map(|(x, y)| x.dot(y)).sum()
}

/// λ_max(a K + b C) by the unrestarted Lanczos process.
fn lanczos_max(ops: &LinearisedOperators, a: f64, b: f64) -> f64 {
    let m = ops.leader_count();
    let max_steps = 2 * m + 16;
    let mut q: Vec<Vec2> = (0..m)
        .map(|k| {
            let t = k as f64;
            Vec2::new((1.0 + 0.7548776662 * t).sin() + 0.3, (2.0 + 0.5698402910 * t).cos() - 0.2)
        })
        .collect();
    let nq = dot(&q, &q).sqrt();
    q.iter_mut().for_each(|x| *x /= nq);
    let mut q_prev = vec![Vec2::zeros(); m];
    let (mut w, mut tmp) = (vec![Vec2::zeros(); m], vec![Vec2::zeros(); m]);
    let (mut alpha, mut beta) = (Vec::new(), Vec::new());
    let mut beta_prev = 0.0;
    let (mut theta, mut stable) = (f64::NEG_INFINITY, 0);
    for j in 0..max_steps {
        ops.apply_stiffness(&q, &mut w);
        ops.apply_damping(&q, &mut tmp);
        for (o, t) in w.iter_mut().zip(&tmp) {
            *o = a * *o + b * t;
        }
        let al = dot(&q, &w);
        for i in 0..m {
            w[i] -= al * q[i] + beta_prev * q_prev[i];
        }
        let be = dot(&w, &w).sqrt();
        alpha.push(al);
        let last = j + 1 == max_steps || !be.is_finite() || be <= 1e-13 * al.abs().max(beta_prev);
        if j % 16 == 15 || last {
            let t = tridiagonal_max(&alpha, &beta);
            stable = if (t - theta).abs() <= 1e-14 * t.abs() { stable + 1 } else { 0 };
            theta = t;
            if stable >= 2 || last {
                break;
            }
        }
        beta.push(be);
        beta_prev = be;
        std::mem::swap(&mut q_prev, &mut q);
        for i in 0..m {
            q[i] = w[i] / be;
        }
    }
    theta.max(0.0)
}

/// Largest eigenvalue of the symmetric tridiagonal matrix (diagonal `a`, off-diagonal `b`), by
/// bisection on the Sturm count.
fn tridiagonal_max(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len();
    let off = |i: usize| if i + 1 < n { b[i].abs() } else { 0.0 };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        let r = off(i) + if i > 0 { off(i - 1) } else { 0.0 };
        lo = lo.min(a[i] - r);
        hi = hi.max(a[i] + r);
    }
    let below = |x: f64| {
        let (mut count, mut d) = (0, 1.0);
        for i in 0..n {
            d = a[i] - x - if i > 0 { b[i - 1] * b[i - 1] / d } else { 0.0 };
            if d == 0.0 {
                d = -f64::MIN_POSITIVE.sqrt();
            }
            if d < 0.0 {
                count += 1;
            }
        }
        count
    };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi || hi - lo <= 1e-16 * hi.abs() {
            break;
        }
        if below(mid) == n { hi = mid } else { lo = mid }
    }
    hi
}
