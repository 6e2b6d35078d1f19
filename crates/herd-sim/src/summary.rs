//! `summary.json`: the outcome of one run (its schema is read by tools outside the project).

use serde::{Deserialize, Serialize};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Head centre within `goal.radius` and every leader slower than `sim.goal_speed_mps`.
    GoalReached,
    /// `sim.t_max_s` elapsed first.
    TimeLimit,
    /// Non-finite state, strain above `sim.abort_strain`, or a mesh turned inside out.
    Diverged,
    /// No progress along the path for `sim.stall_s` (the reason says where and why).
    Stalled,
    /// A robot or spring was inside an obstacle.
    Collided,
}

impl RunStatus {
    /// The string written to files.
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::GoalReached => "goal_reached",
            RunStatus::TimeLimit => "time_limit",
            RunStatus::Diverged => "diverged",
            RunStatus::Stalled => "stalled",
            RunStatus::Collided => "collided",
        }
    }
}

/// The aggregate metrics of a run.
///
/// Tracking and coverage figures aggregate the recorded rows of `metrics.csv`; the strain and
/// clearance figures are taken over every integration step, so a violation between two
/// recorded times is never missed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SummaryMetrics {
    /// Largest E_Γ over the recorded times, metres.
    pub tracking_error_max_m: f64,
    /// E_Γ at the last recorded time, metres.
    pub tracking_error_final_m: f64,
    /// E_c at t = 0 (null without followers).
    pub coverage_error_initial: Option<f64>,
    /// E_c at the last recorded time (null without followers).
    pub coverage_error_final: Option<f64>,
    /// Largest |length/rest − 1| over all springs and all steps.
    pub max_strain: f64,
    /// Smallest leader–obstacle surface distance, metres (null: no obstacles). Exact at every
    /// step while an obstacle is within the leaders' sensing range (their own sensors), and
    /// at every recorded time otherwise.
    pub min_leader_clearance_m: Option<f64>,
    /// Largest number of followers outside the domain at a recorded time.
    pub max_followers_outside: u64,
    /// Largest reference lag ‖Γ(t) − c_x‖ at a recorded time, metres (it sees along-track
    /// lag, which E_Γ cannot).
    pub reference_lag_max_m: f64,
    /// Smallest follower–obstacle signed distance at a recorded time, metres (negative:
    /// inside; null: no followers or no obstacles).
    pub min_follower_clearance_m: Option<f64>,
    /// Deepest any leader, follower or spring was inside an obstacle, metres (0: never).
    pub max_penetration_m: f64,
    /// Whether the largest strain exceeded the Lemma's bound e* ≈ 0.1716 (then the meshes'
    /// convexity is no longer guaranteed, MATH.md §3).
    pub strain_bound_exceeded: bool,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Run name.
    pub name: String,
    /// How it ended.
    pub status: RunStatus,
    /// Why it ended (always set; for `diverged`, the cause and the step).
    pub reason: String,
    /// Simulated time at the end, seconds.
    pub sim_time_s: f64,
    /// Integration steps taken.
    pub steps: u64,
    /// Wall-clock time of the run loop, seconds (the one value that differs between two runs
    /// of the same scenario and seed).
    pub wall_time_s: f64,
    /// `sim.seed`.
    pub seed: u64,
    /// How many times the run replanned (0 with `planner.knowledge = "full"`).
    #[serde(default)]
    pub replans: u64,
    /// How many obstacles the leaders sensed and the planner learnt of (null with
    /// `planner.knowledge = "full"`, which knows every obstacle from the start).
    #[serde(default)]
    pub obstacles_discovered: Option<u64>,
    /// With `planner.knowledge = "sensed"`: when each `world.obstacles[i]` was first sensed,
    /// seconds (null: never). Absent with full knowledge. The figures fade obstacles not yet
    /// sensed at their time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacles_discovered_s: Option<Vec<Option<f64>>>,
    /// Aggregate metrics.
    pub metrics: SummaryMetrics,
}
