//! Prints the stability limits of the default gains for ladders of 10 to 10⁶ leaders, with the
//! time of one `StabilityLimits::compute` (median of repeated calls; the ladder is built
//! outside the timing), and checks λ_max against a dense symmetric eigen-solver where that is
//! affordable.
//!
//! `cargo run --release -p herd-leaders --example stability_limit [-- --dense-1000]`
//!
//! `-- --count M` computes the ladder of M leaders once, untimed apart from the table (for
//! `valgrind --tool=callgrind`: one call of `StabilityLimits::compute`).

use herd_leaders::{Ladder, LeadersConfig, LinearisedOperators, StabilityLimits};
use std::time::Instant;

fn dense_lambda(ops: &LinearisedOperators, stiffness: bool) -> f64 {
    let (k, c) = ops.dense();
    if stiffness { k } else { c }.symmetric_eigenvalues().max()
}

/// Median wall time of `repeats` (≥ 1) calls, after one warm-up call unless `repeats` is 1,
/// seconds, and the last result.
fn time_compute(ladder: &Ladder, params: &LeadersConfig, repeats: usize) -> (f64, StabilityLimits) {
    if repeats > 1 {
        std::hint::black_box(StabilityLimits::compute(ladder, params));
    }
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        let s = std::hint::black_box(StabilityLimits::compute(std::hint::black_box(ladder), params));
        times.push(t.elapsed().as_secs_f64());
        last = Some(s);
    }
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], last.expect("at least one call"))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dense_1000 = args.iter().any(|a| a == "--dense-1000");
    let single = args
        .iter()
        .position(|a| a == "--count")
        .map(|i| args.get(i + 1).and_then(|m| m.parse::<usize>().ok()).expect("--count takes a number of leaders"));
    let counts = match single {
        Some(m) => vec![m],
        None => vec![10, 100, 1000, 2000, 100_000, 1_000_000],
    };
    println!("| M | λ_K (1/s²) | λ_C (1/s) | semi-implicit Euler (s) | RK4 (s) | compute (median) |");
    println!("|---:|---:|---:|---:|---:|---:|");
    let mut checks = Vec::new();
    for count in counts {
        let cfg = LeadersConfig { count, ..Default::default() };
        let ladder = Ladder::new(count, cfg.spacing_m).expect("valid ladder");
        let repeats = match (single, count) {
            (Some(_), _) => 1,
            (None, 0..=100) => 1001,
            (None, 101..=2000) => 21,
            (None, _) => 5,
        };
        let (seconds, s) = time_compute(&ladder, &cfg, repeats);
        let time =
            if seconds < 1e-3 { format!("{:.1} µs", seconds * 1e6) } else { format!("{:.1} ms", seconds * 1e3) };
        println!(
            "| {count} | {:.6} | {:.6} | {:.7} | {:.7} | {time} |",
            s.lambda_stiffness, s.lambda_damping, s.semi_implicit_euler_s, s.rk4_s
        );
        if single.is_none() && (count <= 100 || (count == 1000 && dense_1000)) {
            let ops = LinearisedOperators::at_rest(&ladder, &cfg);
            let (lk, lc) = (dense_lambda(&ops, true), dense_lambda(&ops, false));
            checks.push(format!(
                "M = {count}: dense λ_K = {lk:.9}, λ_C = {lc:.9}; certified bounds above them by {:.1e}, {:.1e} \
                 (relative)",
                (s.lambda_stiffness - lk) / lk,
                (s.lambda_damping - lc) / lc
            ));
        }
    }
    println!();
    for c in checks {
        println!("{c}");
    }
}
