//! The metrics of a run: one [`MetricsRow`] per recorded time (a row of `metrics.csv`) and
//! the aggregates that `summary.json` reports ([`MetricsTally`]). Definitions, frames and
//! units: `docs/MATH.md` §6.

use crate::summary::SummaryMetrics;
use herd_leaders::NetworkMonitor;

/// The metrics at one recorded time, all from the state at that time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MetricsRow {
    /// t, seconds.
    pub t_s: f64,
    /// E_Γ: distance from the head centre c_x to the reference path as a set, metres.
    pub tracking_error_m: f64,
    /// E_c = Σ‖C̃_i − p̃_i‖ in the virtual rectangle (None without followers, or when the cells
    /// could not be computed at this time).
    pub coverage_error: Option<f64>,
    /// Largest |length/rest − 1| over all springs now.
    pub max_strain: f64,
    /// Smallest distance from any leader to any obstacle surface, metres (+∞ without obstacles).
    pub min_clearance_m: f64,
    /// Followers outside the leaders' domain.
    pub followers_outside: usize,
    /// ‖Γ(t) − c_x‖: distance from the head centre to the reference point now, metres.
    pub reference_lag_m: f64,
    /// Smallest signed distance from any follower to any obstacle, metres (negative inside;
    /// +∞ without followers or obstacles).
    pub min_follower_clearance_m: f64,
    /// Deepest any leader, follower or spring is inside an obstacle now, metres (0: none).
    pub max_penetration_m: f64,
}

/// Running aggregates over every step and every recorded row.
#[derive(Clone, Debug)]
pub(crate) struct MetricsTally {
    /// Largest strain over every step.
    pub max_strain: f64,
    /// Smallest leader clearance: the leaders' own sensing at every step (within range) and
    /// the true distance at every recorded time.
    pub min_clearance_m: f64,
    /// Largest number of followers outside at a recorded time.
    pub max_outside: usize,
    /// Largest E_Γ at a recorded time.
    pub tracking_max_m: f64,
    /// Largest reference lag at a recorded time.
    pub lag_max_m: f64,
    /// Smallest follower clearance at a recorded time.
    pub min_follower_clearance_m: f64,
    /// Deepest penetration at a recorded time or step.
    pub max_penetration_m: f64,
    /// The first and the latest recorded rows.
    pub first: Option<MetricsRow>,
    pub last: Option<MetricsRow>,
}

impl MetricsTally {
    /// The tally before the first step.
    pub fn new(monitor: &NetworkMonitor) -> Self {
        Self {
            max_strain: monitor.max_abs_strain(),
            min_clearance_m: monitor.min_obstacle_distance_m(),
            max_outside: 0,
            tracking_max_m: 0.0,
            lag_max_m: 0.0,
            min_follower_clearance_m: f64::INFINITY,
            max_penetration_m: 0.0,
            first: None,
            last: None,
        }
    }

    /// Takes in the monitor after a step.
    pub fn step(&mut self, monitor: &NetworkMonitor) {
        self.max_strain = self.max_strain.max(monitor.max_abs_strain());
        self.min_clearance_m = self.min_clearance_m.min(monitor.min_obstacle_distance_m());
    }

    /// Takes in a recorded row.
    pub fn row(&mut self, row: MetricsRow) {
        self.min_clearance_m = self.min_clearance_m.min(row.min_clearance_m);
        self.max_outside = self.max_outside.max(row.followers_outside);
        self.tracking_max_m = self.tracking_max_m.max(row.tracking_error_m);
        self.lag_max_m = self.lag_max_m.max(row.reference_lag_m);
        self.min_follower_clearance_m = self.min_follower_clearance_m.min(row.min_follower_clearance_m);
        self.max_penetration_m = self.max_penetration_m.max(row.max_penetration_m);
        if self.first.is_none() {
            self.first = Some(row);
        }
        self.last = Some(row);
    }

    /// The `metrics` object of `summary.json`.
    pub fn summary(&self, with_followers: bool) -> SummaryMetrics {
        let coverage = |r: Option<MetricsRow>| r.filter(|_| with_followers).and_then(|r| r.coverage_error);
        SummaryMetrics {
            tracking_error_max_m: self.tracking_max_m,
            tracking_error_final_m: self.last.map_or(0.0, |r| r.tracking_error_m),
            coverage_error_initial: coverage(self.first).filter(|e| e.is_finite()),
            coverage_error_final: coverage(self.last).filter(|e| e.is_finite()),
            max_strain: self.max_strain,
            min_leader_clearance_m: self.min_clearance_m.is_finite().then_some(self.min_clearance_m),
            max_followers_outside: self.max_outside as u64,
            reference_lag_max_m: self.lag_max_m,
            min_follower_clearance_m: self
                .min_follower_clearance_m
                .is_finite()
                .then_some(self.min_follower_clearance_m),
            max_penetration_m: self.max_penetration_m,
            strain_bound_exceeded: self.max_strain > herd_leaders::LEMMA_STRAIN_BOUND,
        }
    }
}
