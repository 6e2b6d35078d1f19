//! How a run ended, as a value: [`Outcome`]. `summary.json`'s `status` is
//! [`Outcome::status`] and its `reason` is the outcome's `Display` text.

use crate::summary::RunStatus;
use herd_core::error::Short;
use herd_core::{ObstacleRef, Vec2};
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
    /// The head centre made no progress along the path for `sim.stall_s`.
    Stalled(Stall),
    /// A robot or a spring was inside an obstacle (`sim.on_collision`): the run stopped at the
    /// first one (`stop`), or went on and ended anyway (`record`; `then` says how).
    Collided {
        /// The first collision.
        first: Collision,
        /// The deepest penetration seen, metres.
        max_penetration_m: f64,
        /// Recorded times with something inside an obstacle.
        times: u64,
        /// With `record`: how the run would have ended otherwise.
        then: Option<Box<Outcome>>,
    },
}

/// Where and why a run stalled.
#[derive(Clone, Debug, PartialEq)]
pub struct Stall {
    /// When it was declared, seconds.
    pub t_s: f64,
    /// `sim.stall_s`.
    pub stall_s: f64,
    /// Head centre, world frame.
    pub head: Vec2,
    /// The head's arc length along the path σ (its nearest point), metres.
    pub sigma_m: f64,
    /// The path's length, metres.
    pub path_length_m: f64,
    /// ‖Γ − c_x‖ then, metres.
    pub reference_lag_m: f64,
    /// Why, as far as the state tells.
    pub cause: StallCause,
}

/// What holds a stalled body.
#[derive(Clone, Debug, PartialEq)]
pub enum StallCause {
    /// The ladder is compressed to (nearly) the strain bound: the passage is narrower than it
    /// can squeeze through within the strain limit.
    TooNarrow {
        /// The passage's width at the narrowest rung, metres.
        width_m: f64,
        /// What the ladder needs: l0·(1 − e*) + 2·`leaders.min_clearance_m`, metres.
        needed_m: f64,
        /// Largest |strain| now.
        strain: f64,
        /// The Lemma's bound e*.
        bound: f64,
        /// The obstacles the leaders are closest to.
        obstacles: Vec<ObstacleRef>,
    },
    /// Leaders are held at an obstacle.
    HeldAt {
        /// The obstacle.
        obstacle: ObstacleRef,
        /// The closest leader's clearance, metres.
        clearance_m: f64,
    },
    /// Nothing obvious: the body does not follow the reference.
    NotFollowing,
    /// Planning online: replanning on what is known found no path to the goal.
    NoPath {
        /// How many obstacles were known.
        known: usize,
        /// The planner's error.
        message: String,
    },
}

/// What was inside an obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    /// When, seconds.
    pub t_s: f64,
    /// Who.
    pub what: Collider,
    /// The obstacle.
    pub obstacle: ObstacleRef,
    /// How deep, metres.
    pub depth_m: f64,
}

/// A robot or a spring.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Collider {
    /// Leader (1-based).
    Leader(usize),
    /// Follower (1-based).
    Follower(usize),
    /// The spring between two leaders (1-based).
    Spring(usize, usize),
}

impl fmt::Display for Collider {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Collider::Leader(i) => write!(f, "leader {i}"),
            Collider::Follower(i) => write!(f, "follower {i}"),
            Collider::Spring(a, b) => write!(f, "the spring between leaders {a} and {b}"),
        }
    }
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
            Outcome::Stalled(_) => RunStatus::Stalled,
            Outcome::Collided { .. } => RunStatus::Collided,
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
            Outcome::TimeLimit { t_max_s } => write!(f, "t_max_s = {} s reached", Short(*t_max_s)),
            Outcome::Diverged(d) => d.fmt(f),
            Outcome::Stalled(s) => s.fmt(f),
            Outcome::Collided { first, max_penetration_m, times, then } => {
                write!(
                    f,
                    "{} inside {} ({} m deep) at t = {:.3} s",
                    first.what,
                    first.obstacle,
                    Short(first.depth_m),
                    first.t_s
                )?;
                if *times > 1 || then.is_some() {
                    write!(f, "; inside at {times} recorded times, {} m deep at most", Short(*max_penetration_m))?;
                }
                if let Some(then) = then {
                    write!(
                        f,
                        "; the run went on (sim.on_collision = \"record\"): {} ({then})",
                        then.status().as_str()
                    )?;
                }
                Ok(())
            }
        }
    }
}

impl fmt::Display for Stall {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "no progress along the path for {} s at t = {:.3} s: head at ({:.2}, {:.2}), {:.2} m of {:.2} m along \
             the path, reference lag {:.2} m; ",
            Short(self.stall_s),
            self.t_s,
            self.head.x,
            self.head.y,
            self.sigma_m,
            self.path_length_m,
            self.reference_lag_m
        )?;
        match &self.cause {
            StallCause::TooNarrow { width_m, needed_m, strain, bound, obstacles } => {
                let list: Vec<String> = obstacles
                    .iter()
                    .map(|o| match o {
                        ObstacleRef::Listed(i) => format!("world.obstacles[{i}]"),
                        wall => wall.to_string(),
                    })
                    .collect();
                write!(
                    f,
                    "the passage there{} is {width_m:.2} m wide, narrower than the {needed_m:.2} m the ladder can \
                     squeeze to within the strain limit (strain now {strain:.4}, bound e* = {bound:.4})",
                    if list.is_empty() { String::new() } else { format!(" (between {})", list.join(" and ")) }
                )
            }
            StallCause::HeldAt { obstacle, clearance_m } => {
                write!(f, "the leaders are held at {obstacle} (clearance {clearance_m:.3} m)")
            }
            StallCause::NotFollowing => f.write_str("the body does not follow the reference"),
            StallCause::NoPath { known, message } => {
                write!(f, "replanning on the {known} obstacles known found no path to the goal: {message}")
            }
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
