//! How followers move: the [`FollowerModel`] seam between the coverage layer's desired world
//! velocities and the robots, and the built-in [`SingleIntegrator`].

use crate::config::FollowersConfig;
use crate::error::FollowerError;
use herd_core::Vec2;

/// The robots' motion model: turns the coverage layer's desired world velocities into held
/// commands, and moves the robots with them.
///
/// Object-safe; [`crate::Coverage`] holds one as `Box<dyn FollowerModel>`. Any per-robot
/// state (a unicycle's headings, say) belongs to the model: [`Self::init`] is called once
/// with the initial positions, before any other method. Neither [`Self::command`] nor
/// [`Self::advance`] may allocate once warm (they run every step).
pub trait FollowerModel: Send + Sync + std::fmt::Debug {
    /// A short name for reports (`single-integrator`).
    fn name(&self) -> &str;

    /// Prepares the model's state for robots at `positions_world` (called once, by the
    /// [`crate::Coverage`] constructors). The default does nothing.
    fn init(&mut self, positions_world: &[Vec2]) -> Result<(), FollowerError> {
        let _ = positions_world;
        Ok(())
    }

    /// Turns `desired_world` (same length as `positions_world`) into the held commands
    /// `velocities_world` (e.g. saturated); returns how many were limited.
    fn command(&mut self, positions_world: &[Vec2], desired_world: &[Vec2], velocities_world: &mut [Vec2]) -> usize;

    /// Moves the robots by `dt_s` (finite, ≥ 0) with `velocities_world`: this step's
    /// velocities, i.e. the held commands after the safety filter ([`crate::safety`]). The
    /// model may change them (e.g. to what a unicycle's heading allows); what it leaves there
    /// is what [`crate::Coverage::applied_velocities_world`] reports. The held commands
    /// themselves are not passed and stay unchanged. The filter's guarantee (no robot closer
    /// than `min_clearance_m` to an obstacle) is proved for `p += dt_s · v`, which is what the
    /// [`SingleIntegrator`] does; its bookkeeping assumes that no robot moves farther than
    /// `‖v‖ · dt_s` with the velocity `v` it is given. A model that moves otherwise carries its
    /// own proof.
    fn advance(&mut self, positions_world: &mut [Vec2], velocities_world: &mut [Vec2], dt_s: f64);

    /// The robots' largest world speed, m/s, or `None` (the default) for no limit. The safety
    /// filter scales the velocities it changes down to it (which keeps the guarantee, see
    /// [`crate::safety`]); a velocity it leaves alone is the held command, which `command`
    /// has limited.
    fn speed_limit_mps(&self) -> Option<f64> {
        None
    }
}

/// ṗ = u: the command is the desired velocity, limited to `max_speed_mps` (none when
/// `None`); a non-finite command becomes zero; positions move by explicit Euler `p += dt·v`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SingleIntegrator {
    /// World speed limit, m/s (finite, > 0), or no limit.
    pub max_speed_mps: Option<f64>,
}

impl SingleIntegrator {
    /// The name in reports.
    pub const NAME: &'static str = "single-integrator";

    /// A single integrator with the given speed limit.
    pub fn new(max_speed_mps: Option<f64>) -> Self {
        Self { max_speed_mps }
    }

    /// From `followers.max_speed_mps` (`inf` = no limit).
    pub fn from_config(cfg: &FollowersConfig) -> Self {
        Self::new(cfg.max_speed_mps.is_finite().then_some(cfg.max_speed_mps))
    }
}

impl FollowerModel for SingleIntegrator {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn command(&mut self, _positions_world: &[Vec2], desired_world: &[Vec2], velocities_world: &mut [Vec2]) -> usize {
        let mut saturated = 0;
        for (v, &desired) in velocities_world.iter_mut().zip(desired_world) {
            let mut w = desired;
            if let Some(vmax) = self.max_speed_mps {
                let s = w.norm();
                if s > vmax {
                    w *= vmax / s;
                    saturated += 1;
                }
            }
            if !(w.x.is_finite() && w.y.is_finite()) {
                w = Vec2::zeros();
            }
            *v = w;
        }
        saturated
    }

    fn advance(&mut self, positions_world: &mut [Vec2], velocities_world: &mut [Vec2], dt_s: f64) {
        for (p, v) in positions_world.iter_mut().zip(velocities_world.iter()) {
            *p += v * dt_s;
        }
    }

    fn speed_limit_mps(&self) -> Option<f64> {
        self.max_speed_mps
    }
}
