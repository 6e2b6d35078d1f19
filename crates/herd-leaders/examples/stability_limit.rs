//! Prints the stability limits of the default gains for several ladder lengths, and checks
//! λ_max against a dense symmetric eigen-solver where that is affordable.
//!
//! `cargo run --release -p herd-leaders --example stability_limit [-- --dense-1000]`

use herd_core::Vec2;
use herd_leaders::{Ladder, LeadersConfig, LinearisedOperators, StabilityLimits};
use nalgebra::DMatrix;
use std::time::Instant;

fn dense_lambda(ops: &LinearisedOperators, stiffness: bool) -> f64 {
    let m = ops.leader_count();
    let n = 2 * m;
    let mut a = DMatrix::zeros(n, n);
    let mut u = vec![Vec2::zeros(); m];
    let mut out = vec![Vec2::zeros(); m];
    for j in 0..n {
        u.iter_mut().for_each(|x| *x = Vec2::zeros());
        u[j / 2][j % 2] = 1.0;
        if stiffness {
            ops.apply_stiffness(&u, &mut out);
        } else {
            ops.apply_damping(&u, &mut out);
        }
        for i in 0..n {
            a[(i, j)] = out[i / 2][i % 2];
        }
    }
    a.symmetric_eigenvalues().max()
}

fn main() {
    let dense_1000 = std::env::args().any(|a| a == "--dense-1000");
    for count in [10usize, 100, 1000] {
        let cfg = LeadersConfig { count, ..Default::default() };
        let ladder = Ladder::new(count, cfg.spacing_m).expect("valid ladder");
        let params = cfg;
        let t = Instant::now();
        let s = StabilityLimits::compute(&ladder, &params);
        let elapsed = t.elapsed();
        println!(
            "M = {count:5}: λ_K = {:.6} 1/s², λ_C = {:.6} 1/s, semi-implicit Euler {:.6} s, RK4 {:.6} s ({:.1} ms)",
            s.lambda_stiffness,
            s.lambda_damping,
            s.semi_implicit_euler_s,
            s.rk4_s,
            elapsed.as_secs_f64() * 1e3
        );
        if count <= 100 || dense_1000 {
            let ops = LinearisedOperators::at_rest(&ladder, &params);
            let (lk, lc) = (dense_lambda(&ops, true), dense_lambda(&ops, false));
            println!(
                "          dense: λ_K = {lk:.6}, λ_C = {lc:.6}; relative gaps {:.1e}, {:.1e}",
                (lk - s.lambda_stiffness) / lk,
                (lc - s.lambda_damping) / lc
            );
        }
    }
}
