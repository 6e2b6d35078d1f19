//! Post-processing shared by every planner: shortcut, spline fit, clearance check, relaxation.
//!
//! 1. **Shortcut.** From each waypoint, the polyline is followed as far as the straight
//!    segment from that waypoint stays clear ([`World::segment_is_clear`], exact) with
//!    `clearance_m + margin_m/2`; the last such point is the next waypoint. Half the margin is
//!    kept so that the spline, which bows off the shortcut segments, has room to do so.
//! 2. **Fit.** [`ReferencePath::through`] the waypoints: a C² natural cubic spline,
//!    re-parameterised by arc length. It passes through the start and the goal exactly.
//! 3. **Check.** The curve is sampled at arc-length spacing `h` ([`check_spacing_m`]); every
//!    chord between consecutive samples must keep `clearance_m` from every obstacle (exact
//!    segment distance) and every sample must lie inside the bounds. A cubic deviates from
//!    its chord by at most `κ·h²/8` (κ its curvature): below 0.1 mm for `h` = 5 mm and a
//!    curvature radius of 3 cm or more.
//! 4. **Relax.** For every spline segment that fails, the grid point halfway between its two
//!    knots is put back as a knot (if the knots are adjacent grid points, the neighbouring
//!    segments are refined instead), and the spline is refitted. As knots are added the curve
//!    tends to the grid polyline, which keeps `clearance_m + margin_m`. After
//!    `max_smoothing_iterations` refits, or when nothing is left to refine, planning fails
//!    with [`PlanError::Smoothing`].

use crate::config::PlannerConfig;
use herd_core::{PlanError, ReferencePath, SmoothingError, SmoothingStop, Vec2, World};
use std::collections::BTreeSet;

/// The smoothed reference path and how it was obtained.
#[derive(Clone, Debug, PartialEq)]
pub struct SmoothedPath {
    /// The knots of the spline: a subsequence of the grid polyline, start and goal included.
    pub waypoints: Vec<Vec2>,
    /// The C² arc-length path through the waypoints.
    pub path: ReferencePath,
    /// Smallest distance from the checked curve to an obstacle, metres (+∞ without obstacles).
    pub min_clearance_m: f64,
    /// How many times the smoothing was relaxed.
    pub refinements: usize,
}

/// The arc-length spacing of the clearance check: `resolution_m/10`, clamped to [1 mm, 1 cm].
pub fn check_spacing_m(resolution_m: f64) -> f64 {
    (resolution_m / 10.0).clamp(1e-3, 1e-2)
}

/// Where a curve comes too close to an obstacle or leaves the bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveCheck {
    /// Smallest chord-to-obstacle distance, metres (+∞ without obstacles).
    pub min_distance_m: f64,
    /// Arc lengths σ (chord midpoints, or samples outside the bounds) that fail.
    pub violations: Vec<f64>,
}

/// Checks `path` as the polyline of its samples at spacing `spacing_m` (see the module docs).
pub fn curve_clearance(world: &World, path: &ReferencePath, clearance_m: f64, spacing_m: f64) -> CurveCheck {
    let samples = path.sample(spacing_m);
    let bounds = world.bounds();
    let mut min_distance_m = f64::INFINITY;
    let mut violations = Vec::new();
    for (s, q) in &samples {
        if !bounds.contains(*q) {
            violations.push(*s);
        }
    }
    for w in samples.windows(2) {
        let d = world.segment_distance(w[0].1, w[1].1);
        min_distance_m = min_distance_m.min(d);
        if d < clearance_m {
            violations.push(0.5 * (w[0].0 + w[1].0));
        }
    }
    CurveCheck { min_distance_m, violations }
}

/// Indices of the shortcut waypoints into `raw` (first and last included), keeping
/// `clearance_m` ([`World::segment_is_clear`]).
fn shortcut(world: &World, raw: &[Vec2], clearance_m: f64) -> Vec<usize> {
    shortcut_by(raw, |a, b| world.segment_is_clear(a, b, clearance_m))
}

/// Indices of the shortcut waypoints into `raw` (first and last included): from each
/// waypoint, `raw` is followed as long as the straight segment from the waypoint `is_clear`.
pub(crate) fn shortcut_by(raw: &[Vec2], is_clear: impl Fn(Vec2, Vec2) -> bool) -> Vec<usize> {
    let n = raw.len();
    let mut idx = vec![0];
    let mut i = 0;
    while i + 1 < n {
        let mut j = i + 1;
        while j + 1 < n && is_clear(raw[i], raw[j + 1]) {
            j += 1;
        }
        idx.push(j);
        i = j;
    }
    idx
}

/// A knot index between `idx[k]` and `idx[k+1]`, if they are not adjacent.
fn midpoint(idx: &[usize], k: usize) -> Option<usize> {
    let (a, b) = (*idx.get(k)?, *idx.get(k + 1)?);
    (b >= a + 2).then_some((a + b) / 2)
}

/// Shortcuts, fits and checks `grid_path` (the planner's polyline) as the module describes.
pub fn smooth(cfg: &PlannerConfig, world: &World, grid_path: &[Vec2]) -> Result<SmoothedPath, PlanError> {
    cfg.validate_parameters().map_err(crate::config_error)?;
    if let Some(i) = grid_path.iter().position(|p| !(p.x.is_finite() && p.y.is_finite())) {
        return Err(PlanError::Smoothing(SmoothingError::NonFinitePoint { index: i }));
    }
    let mut raw: Vec<Vec2> = Vec::with_capacity(grid_path.len());
    for p in grid_path {
        if raw.last().is_none_or(|q| (p - q).norm() > 1e-9) {
            raw.push(*p);
        }
    }
    if raw.len() < 2 {
        return Err(PlanError::Smoothing(SmoothingError::TooFewPoints { distinct: raw.len() }));
    }
    let clearance_m = cfg.clearance_m;
    let spacing_m = check_spacing_m(cfg.resolution_m);
    let mut idx = shortcut(world, &raw, clearance_m + 0.5 * cfg.margin_m);
    let mut refinements = 0;
    loop {
        let waypoints: Vec<Vec2> = idx.iter().map(|&i| raw[i]).collect();
        let path = ReferencePath::through(&waypoints).map_err(|e| PlanError::Smoothing(SmoothingError::Spline(e)))?;
        let check = curve_clearance(world, &path, clearance_m, spacing_m);
        if check.violations.is_empty() {
            return Ok(SmoothedPath { waypoints, path, min_clearance_m: check.min_distance_m, refinements });
        }
        let worst = check.violations[0];
        let fail = |stop| {
            let q = path.position(worst);
            PlanError::Smoothing(SmoothingError::ClearanceNotReached {
                stop,
                refinements,
                x: q.x,
                y: q.y,
                distance_m: check.min_distance_m,
                clearance_m,
            })
        };
        if refinements >= cfg.max_smoothing_iterations {
            return Err(fail(SmoothingStop::MaxIterations));
        }
        let mut added = BTreeSet::new();
        for &sigma in &check.violations {
            let k = path.spline().segment(path.u_at(sigma));
            let pick = midpoint(&idx, k)
                .or_else(|| k.checked_sub(1).and_then(|k0| midpoint(&idx, k0)))
                .or_else(|| midpoint(&idx, k + 1));
            added.extend(pick);
        }
        if added.is_empty() {
            return Err(fail(SmoothingStop::NothingToRefine));
        }
        idx.extend(added);
        idx.sort_unstable();
        idx.dedup();
        refinements += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{circle, v};
    use herd_core::Aabb2;

    #[test]
    fn shortcut_of_a_straight_staircase_is_its_ends() {
        let world = World::new(Aabb2::new(v(0.0, 0.0), v(10.0, 10.0)), vec![]).unwrap();
        let raw: Vec<Vec2> = (0..20).map(|i| v(i as f64 * 0.1, (i / 2) as f64 * 0.1)).collect();
        assert_eq!(shortcut(&world, &raw, 0.5), vec![0, 19]);
        let cfg = PlannerConfig::default();
        let s = smooth(&cfg, &world, &raw).unwrap();
        assert_eq!(s.waypoints, vec![raw[0], raw[19]]);
        assert_eq!(s.refinements, 0);
    }

    #[test]
    fn smoothed_path_clearance_holds_around_an_obstacle() {
        // A grid-like path hugging a disk at exactly clearance + margin: shortcuts touch the
        // disk's clearance + margin/2, the spline bows, and relaxation must restore clearance.
        let disk = circle(5.0, 0.0, 1.0);
        let world = World::new(Aabb2::new(v(0.0, -5.0), v(10.0, 5.0)), vec![disk]).unwrap();
        let cfg = PlannerConfig { clearance_m: 0.5, ..PlannerConfig::default() };
        let r = 1.0 + cfg.clearance_m + cfg.margin_m;
        let mut raw = vec![v(0.5, 0.0), v(2.0, 0.0)];
        for i in 0..=60 {
            let a = std::f64::consts::PI * (1.0 - i as f64 / 60.0);
            raw.push(v(5.0 + r * a.cos(), r * a.sin()));
        }
        raw.extend([v(8.0, 0.0), v(9.5, 0.0)]);
        let s = smooth(&cfg, &world, &raw).unwrap();
        assert!(s.min_clearance_m >= cfg.clearance_m, "{}", s.min_clearance_m);
        // Independent check at a finer spacing with point distances.
        for (_, q) in s.path.sample(1e-3) {
            assert!(world.distance(q) >= cfg.clearance_m - 1e-4, "{q:?} at {}", world.distance(q));
        }
        assert_eq!(s.path.start(), raw[0]);
        assert_eq!(s.path.end(), *raw.last().unwrap());
    }

    #[test]
    fn a_grid_path_through_an_obstacle_cannot_be_smoothed() {
        let disk = circle(5.0, 0.0, 1.0);
        let world = World::new(Aabb2::new(v(0.0, -5.0), v(10.0, 5.0)), vec![disk]).unwrap();
        let raw: Vec<Vec2> = (0..=10).map(|i| v(i as f64, 0.0)).collect();
        let err = smooth(&PlannerConfig::default(), &world, &raw).unwrap_err();
        assert!(matches!(err, PlanError::Smoothing(SmoothingError::ClearanceNotReached { .. })), "{err}");
        assert!(err.to_string().contains("refine"), "{err}");
        let err = smooth(&PlannerConfig::default(), &world, &[v(1.0, 1.0)]).unwrap_err();
        assert!(matches!(err, PlanError::Smoothing(SmoothingError::TooFewPoints { distinct: 1 })), "{err}");
        let err = smooth(&PlannerConfig::default(), &world, &[v(1.0, 1.0), v(f64::NAN, 0.0)]).unwrap_err();
        assert!(matches!(err, PlanError::Smoothing(SmoothingError::NonFinitePoint { index: 1 })), "{err}");
    }
}
