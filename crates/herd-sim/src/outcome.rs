//! How a run ended, as a value: [`Outcome`]. `summary.json`'s `status` is
//! [`Outcome::status`] and its `reason` is the outcome's `Display` text.

use crate::summary::RunStatus;
use herd_core::Vec2;
use herd_followers::FollowerError;
use herd_leaders::LeaderError;
use std::fmt;

/// How a run ended.
#[derive(Debug)]
#[non_exhaustive]
pub enum Outcome {
    /// The head centre came within `goal.radius` of the goal with every leader slower than
    /// `sim.goal_speed_mps`.
    GoalReached {
        /// Simulated time, seconds.
        t_s: f64,
        /// Head centre c_x at that time, world frame.
        head: Vec2,
        /// ‖c_x − goal‖, metres.
        distance_m: f64,
        /// `sim.goal_speed_mps`.
        speed_limit_mps: f64,
    },
    /// `sim.t_max_s` elapsed first.
    TimeLimit {
        /// `sim.t_max_s`.
        t_max_s: f64,
    },
    /// The state became unusable; the run stopped at the step that showed it.
    Diverged(Divergence),
}

/// What diverged, where and when. Steps count from 1 (step k ends at t = k·dt).
#[derive(Debug)]
#[non_exhaustive]
pub enum Divergence {
    /// The coverage update at t = 0 failed.
    InitialCoverage {
        /// The follower layer's error.
        error: FollowerError,
    },
    /// The leader step failed (a non-finite state or reference).
    LeaderStep {
        /// Step.
        step: u64,
        /// Time at the end of the step, seconds.
        t_s: f64,
        /// The leader layer's error.
        error: LeaderError,
    },
    /// The largest spring strain exceeded `sim.abort_strain`.
    Strain {
        /// Step.
        step: u64,
        /// Time, seconds.
        t_s: f64,
        /// The largest |length/rest − 1|.
        strain: f64,
        /// `sim.abort_strain`.
        limit: f64,
    },
    /// A mesh's signed area became ≤ 0 or NaN (it turned inside out).
    MeshInverted {
        /// Step.
        step: u64,
        /// Time, seconds.
        t_s: f64,
        /// Mesh number h, 1-based.
        mesh: usize,
        /// Its signed area, m².
        signed_area_m2: f64,
    },
    /// The follower step (advance or coverage update) failed.
    FollowerStep {
        /// Step.
        step: u64,
        /// Time, seconds.
        t_s: f64,
        /// The follower layer's error.
        error: FollowerError,
    },
}

impl Outcome {
    /// The status string class of this outcome.
    pub fn status(&self) -> RunStatus {
        match self {
            Outcome::GoalReached { .. } => RunStatus::GoalReached,
            Outcome::TimeLimit { .. } => RunStatus::TimeLimit,
            Outcome::Diverged(_) => RunStatus::Diverged,
        }
    }

    /// The divergence, when the run diverged.
    pub fn divergence(&self) -> Option<&Divergence> {
        match self {
            Outcome::Diverged(d) => Some(d),
            _ => None,
        }
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Outcome::GoalReached { t_s, distance_m, speed_limit_mps, .. } => write!(
                f,
                "head centre {distance_m:.3} m from the goal, every leader slower than {speed_limit_mps} m/s, \
                 at t = {t_s:.3} s"
            ),
            Outcome::TimeLimit { t_max_s } => write!(f, "t_max_s = {t_max_s} s reached"),
            Outcome::Diverged(d) => d.fmt(f),
        }
    }
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Divergence::InitialCoverage { error } => write!(f, "coverage update at t = 0 failed: {error}"),
            Divergence::LeaderStep { step, t_s, error } => write!(f, "leader step {step} (t = {t_s:.3} s): {error}"),
            Divergence::Strain { step, t_s, strain, limit } => {
                write!(f, "strain {strain:.4} above sim.abort_strain = {limit} at step {step} (t = {t_s:.3} s)")
            }
            Divergence::MeshInverted { step, t_s, mesh, signed_area_m2 } => write!(
                f,
                "mesh {mesh} turned inside out (signed area {signed_area_m2:.3e}) at step {step} (t = {t_s:.3} s)"
            ),
            Divergence::FollowerStep { step, t_s, error } => {
                write!(f, "follower step {step} (t = {t_s:.3} s): {error}")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reasons_are_the_summary_texts() {
        let goal =
            Outcome::GoalReached { t_s: 25.929, head: Vec2::new(1.0, 2.0), distance_m: 0.0641, speed_limit_mps: 0.05 };
        assert_eq!(goal.status().as_str(), "goal_reached");
        assert_eq!(
            goal.to_string(),
            "head centre 0.064 m from the goal, every leader slower than 0.05 m/s, at t = 25.929 s"
        );
        assert_eq!(Outcome::TimeLimit { t_max_s: 40.0 }.to_string(), "t_max_s = 40 s reached");
        let strain = Outcome::Diverged(Divergence::Strain { step: 12, t_s: 0.012, strain: 0.31234, limit: 0.3 });
        assert_eq!(strain.status(), RunStatus::Diverged);
        assert_eq!(strain.to_string(), "strain 0.3123 above sim.abort_strain = 0.3 at step 12 (t = 0.012 s)");
    }
}
