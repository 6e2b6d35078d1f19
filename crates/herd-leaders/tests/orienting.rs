//! The orienting couple at large misalignment (MATH.md §2.5): started 90° off a straight
//! reference, the network turns the short way to align with τ, and no spring strains beyond
//! the Lemma's bound e* on the way (the paper's couple compresses the head rung by 21 % there
//! and, with the reference at rest, does not turn it at all).

mod common;
use common::*;
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{Pose2, Vec2};
use herd_leaders::{LEMMA_STRAIN_BOUND, LeaderNetwork, LeadersConfig};

/// What a run started `heading_rad` off the +x reference did.
struct Turn {
    peak_strain: f64,
    /// First time the head rung's heading is within 45° of τ.
    head_half_way_s: Option<f64>,
    /// First time the head rung's heading is within 0.1 rad of τ.
    head_aligned_s: Option<f64>,
    /// First time every rung's heading is within 0.1 rad of τ.
    body_aligned_s: Option<f64>,
    /// Smallest head heading seen (negative: it turned past τ).
    min_head_heading_rad: f64,
    final_rung_cosine: f64,
    non_convex_steps: u64,
}

/// Heading of row r (0-based): its rung x_{2r} − x_{2r+1} turned by +90°, radians.
fn row_heading(net: &LeaderNetwork, row: usize) -> f64 {
    let r = net.positions()[2 * row] - net.positions()[2 * row + 1];
    r.x.atan2(-r.y)
}

/// `moving`: the straight 60 m reference at 1 m/s; otherwise a reference at rest at the start.
fn turn_from(count: usize, heading_rad: f64, moving: bool, duration_s: f64) -> Turn {
    let cfg = LeadersConfig { count, ..Default::default() };
    let traj = straight(60.0);
    let start = Pose2 { position: Vec2::zeros(), heading_rad };
    let mut net = LeaderNetwork::new(&cfg, start, &mut seeded_stream(7, Stream::LeaderInit)).unwrap();
    let world = empty_world();
    let dt = 1e-3;
    let (mut head_half_way_s, mut head_aligned_s, mut body_aligned_s) = (None, None, None);
    let mut min_head = f64::INFINITY;
    let mut sample = still_reference(v(0.0, 0.0), v(1.0, 0.0));
    for i in 0..(duration_s / dt).round() as usize {
        let t = (i + 1) as f64 * dt;
        if moving {
            sample = traj.sample(i as f64 * dt);
        }
        net.step(&sample, &world, dt).unwrap();
        let head = row_heading(&net, 0);
        min_head = min_head.min(head);
        if head_half_way_s.is_none() && head.abs() < std::f64::consts::FRAC_PI_4 {
            head_half_way_s = Some(t);
        }
        if head_aligned_s.is_none() && head.abs() < 0.1 {
            head_aligned_s = Some(t);
        }
        if body_aligned_s.is_none() && (0..count / 2).all(|r| row_heading(&net, r).abs() < 0.1) {
            body_aligned_s = Some(t);
        }
    }
    let m = net.monitor();
    let out = Turn {
        peak_strain: m.peak_abs_strain(),
        head_half_way_s,
        head_aligned_s,
        body_aligned_s,
        min_head_heading_rad: min_head,
        final_rung_cosine: rung_cosine(&net, sample.tangent),
        non_convex_steps: m.non_convex_steps(),
    };
    eprintln!(
        "M = {count}, {:.0}° off, {}: peak |strain| {:.4} (e* = {:.4}); head within 45° after {:?} s, \
         within 0.1 rad after {:?} s; every rung within 0.1 rad after {:?} s; min head heading {:.3} rad; \
         final head rung |cos| {:.1e}",
        heading_rad.to_degrees(),
        if moving { "moving reference" } else { "reference at rest" },
        out.peak_strain,
        LEMMA_STRAIN_BOUND,
        out.head_half_way_s,
        out.head_aligned_s,
        out.body_aligned_s,
        out.min_head_heading_rad,
        out.final_rung_cosine
    );
    out
}

#[test]
fn orienting_at_90_degrees_turns_the_short_way_with_strain_below_lemma_bound() {
    // The body aligns by being towed: each row follows the head onto the path, so the whole
    // ladder is aligned after about three body lengths of travel (l0 (M/2 − 1) each).
    for count in [10, 20, 30] {
        let t = turn_from(count, std::f64::consts::FRAC_PI_2, true, 70.0);
        assert!(t.peak_strain < LEMMA_STRAIN_BOUND, "M = {count}: peak strain {}", t.peak_strain);
        assert_eq!(t.non_convex_steps, 0, "M = {count}");
        // The head rung is half way within a few seconds...
        let half = t.head_half_way_s.expect("the head must turn");
        assert!(half < 4.0, "M = {count}: within 45° only after {half} s");
        // ... and the whole body aligned after a few body lengths of travel.
        let body_length_m = (count / 2 - 1) as f64;
        let head = t.head_aligned_s.expect("the head must align");
        let body = t.body_aligned_s.expect("the body must align");
        assert!(head <= body && body < 5.0 + 3.5 * body_length_m, "M = {count}: aligned after {body} s");
        assert!(t.final_rung_cosine < 1e-2, "M = {count}: {}", t.final_rung_cosine);
        // The short way: from +90° down to 0, never more than a few degrees past it.
        assert!(t.min_head_heading_rad > -0.1, "M = {count}: {}", t.min_head_heading_rad);
    }
}

#[test]
fn orienting_turns_the_head_with_the_reference_at_rest() {
    // With Γ at rest the paper's couple exerts no torque at 90° (its force is along the
    // rung): the ladder would stay 90° off. This one turns the head rung, bending the body.
    for count in [10, 30] {
        let t = turn_from(count, std::f64::consts::FRAC_PI_2, false, 10.0);
        assert!(t.peak_strain < LEMMA_STRAIN_BOUND, "M = {count}: peak strain {}", t.peak_strain);
        assert!(t.head_half_way_s.is_some_and(|s| s < 10.0), "M = {count}");
        assert!(t.min_head_heading_rad > 0.0);
    }
}
