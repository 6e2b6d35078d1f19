//! How followers move: the [`FollowerModel`] seam between the coverage layer's desired world
//! velocities and the robots, the built-in [`SingleIntegrator`] (`followers.model = "point"`)
//! and [`Unicycle`] (`followers.model = "unicycle"`), and [`built_in_model`].

use crate::config::{FollowersConfig, ModelKind, UnicycleConfig};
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

    /// How far the controlled point (the one in `positions_world`) can be from the robot's
    /// body centre, m: 0 (the default) when it is the centre; a unicycle's projection
    /// distance. The safety filters add it to the body radius, which keeps the bodies apart.
    fn body_offset_m(&self) -> f64 {
        0.0
    }

    /// Each robot's heading θ, rad in (−π, π], for models that have one (the default: none).
    fn headings_rad(&self) -> Option<&[f64]> {
        None
    }

    /// Each robot's angular velocity ω over the last advance, rad/s, for models that have one.
    fn angular_velocities_radps(&self) -> Option<&[f64]> {
        None
    }

    /// Each robot's body centre, world frame, m, when it differs from the controlled point.
    fn body_centres_world(&self) -> Option<&[Vec2]> {
        None
    }
}

/// The built-in motion model `cfg.model` names: a [`SingleIntegrator`] with
/// `cfg.max_speed_mps`, or a [`Unicycle`] from `cfg.unicycle` whose robots all start along
/// `start_heading_rad` (world frame, rad; the leaders' start heading, say).
pub fn built_in_model(cfg: &FollowersConfig, start_heading_rad: f64) -> Box<dyn FollowerModel> {
    match cfg.model {
        ModelKind::Point => Box::new(SingleIntegrator::from_config(cfg)),
        ModelKind::Unicycle => Box::new(Unicycle::new(&cfg.unicycle, start_heading_rad)),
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

/// A unicycle (differential drive) steered through its projection point (MATH: the
/// near-identity diffeomorphism).
///
/// State per robot: body centre c, heading θ. The controlled point, the one in
/// `positions_world` that coverage and the safety filters see, is `p = c + l e(θ)`,
/// `e(θ) = (cos θ, sin θ)`, l = `projection_distance_m`. Since `ṗ = v e(θ) + l ω e⊥(θ)`, a
/// desired velocity u of p is met exactly by
///
/// ```text
/// v = cos θ u_x + sin θ u_y,        ω = (−sin θ u_x + cos θ u_y) / l,
/// ```
///
/// then both are scaled by one factor `s = min(1, v_max/|v|, ω_max/|ω|)` (so ṗ = s u keeps
/// u's direction: a safety constraint `n·u ≥ b` with `b ≤ 0` still holds). Over a step the
/// centre moves exactly along the arc of constant (v, ω): `θ' = θ + ω dt`,
/// `c' = c + v dt sinc(ω dt / 2) e(θ + ω dt / 2)`, so its velocity is `v e(θ(t))`, along its
/// heading, at every instant. The velocity reported for the step is `(p' − p)/dt`.
///
/// *What the safety filters guarantee for it.* They act on p with radius `r + l` (the body is
/// within `l + r` of p); p moves at most `dt ‖s u‖ ≤ dt ‖u‖` (its speed `√(v² + l²ω²)` is
/// constant along the arc), so the neighbour ranges hold exactly. The displacement differs
/// from `dt s u` by the arc's curvature, at most `dt² |ω| (|v| + l |ω|) / 2` (≈ 1.7e-5 m
/// at the defaults and dt = 5 ms), so the bodies keep `margin_m` up to that much per step
/// (not re-accumulated: each step's barrier starts from the true state).
#[derive(Clone, Debug, PartialEq)]
pub struct Unicycle {
    /// l, m (> 0).
    pub projection_distance_m: f64,
    /// |v| limit, m/s (> 0).
    pub max_linear_mps: f64,
    /// |ω| limit, rad/s (> 0).
    pub max_angular_radps: f64,
    start_heading_rad: f64,
    headings_rad: Vec<f64>,
    angular_radps: Vec<f64>,
    linear_mps: Vec<f64>,
    centres_world: Vec<Vec2>,
}

impl Unicycle {
    /// The name in reports.
    pub const NAME: &'static str = "unicycle";

    /// From `[followers.unicycle]`; every robot starts along `start_heading_rad`.
    pub fn new(cfg: &UnicycleConfig, start_heading_rad: f64) -> Self {
        Self {
            projection_distance_m: cfg.projection_distance_m,
            max_linear_mps: cfg.max_linear_mps,
            max_angular_radps: cfg.max_angular_radps,
            start_heading_rad,
            headings_rad: Vec::new(),
            angular_radps: Vec::new(),
            linear_mps: Vec::new(),
            centres_world: Vec::new(),
        }
    }

    /// The fastest the projection point can move, m/s: `√(v_max² + (l ω_max)²)`.
    pub fn point_speed_limit_mps(&self) -> f64 {
        self.max_linear_mps.hypot(self.projection_distance_m * self.max_angular_radps)
    }

    /// Each robot's linear speed v over the last advance, m/s (signed: < 0 backwards).
    pub fn linear_velocities_mps(&self) -> &[f64] {
        &self.linear_mps
    }

    /// (v, ω) for the projection-point velocity `u_world` at heading `heading_rad`, scaled
    /// into the limits by one common factor.
    #[inline]
    pub fn wheel_command(&self, heading_rad: f64, u_world: Vec2) -> (f64, f64) {
        let (sin, cos) = heading_rad.sin_cos();
        let v = cos * u_world.x + sin * u_world.y;
        let w = (-sin * u_world.x + cos * u_world.y) / self.projection_distance_m;
        let mut scale: f64 = 1.0;
        if v.abs() > self.max_linear_mps {
            scale = scale.min(self.max_linear_mps / v.abs());
        }
        if w.abs() > self.max_angular_radps {
            scale = scale.min(self.max_angular_radps / w.abs());
        }
        if scale < 1.0 { (v * scale, w * scale) } else { (v, w) }
    }
}

/// The heading in (−π, π].
fn wrap_rad(theta: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if theta > -PI && theta <= PI {
        return theta;
    }
    let t = (theta + PI).rem_euclid(TAU) - PI;
    if t <= -PI { t + TAU } else { t }
}

/// sin(x)/x, 1 at 0.
#[inline]
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 { 1.0 - x * x / 6.0 } else { x.sin() / x }
}

impl FollowerModel for Unicycle {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn init(&mut self, positions_world: &[Vec2]) -> Result<(), FollowerError> {
        let n = positions_world.len();
        let theta = wrap_rad(self.start_heading_rad);
        let e = Vec2::new(theta.cos(), theta.sin());
        self.headings_rad = vec![theta; n];
        self.angular_radps = vec![0.0; n];
        self.linear_mps = vec![0.0; n];
        self.centres_world = positions_world.iter().map(|p| p - e * self.projection_distance_m).collect();
        Ok(())
    }

    fn command(&mut self, _positions_world: &[Vec2], desired_world: &[Vec2], velocities_world: &mut [Vec2]) -> usize {
        let limit = self.point_speed_limit_mps();
        let mut saturated = 0;
        for (v, &desired) in velocities_world.iter_mut().zip(desired_world) {
            let mut w = desired;
            if !(w.x.is_finite() && w.y.is_finite()) {
                w = Vec2::zeros();
            }
            let s = w.norm();
            if s > limit {
                w *= limit / s;
                saturated += 1;
            }
            *v = w;
        }
        saturated
    }

    fn advance(&mut self, positions_world: &mut [Vec2], velocities_world: &mut [Vec2], dt_s: f64) {
        let l = self.projection_distance_m;
        for i in 0..positions_world.len() {
            let theta = self.headings_rad[i];
            let (v, w) = self.wheel_command(theta, velocities_world[i]);
            let half = 0.5 * w * dt_s;
            let mid = theta + half;
            let chord = v * dt_s * sinc(half);
            let c = self.centres_world[i] + Vec2::new(mid.cos(), mid.sin()) * chord;
            let theta_end = wrap_rad(theta + w * dt_s);
            let p = c + Vec2::new(theta_end.cos(), theta_end.sin()) * l;
            if dt_s > 0.0 {
                velocities_world[i] = (p - positions_world[i]) / dt_s;
            }
            positions_world[i] = p;
            self.centres_world[i] = c;
            self.headings_rad[i] = theta_end;
            self.angular_radps[i] = w;
            self.linear_mps[i] = v;
        }
    }

    fn speed_limit_mps(&self) -> Option<f64> {
        Some(self.point_speed_limit_mps())
    }

    fn body_offset_m(&self) -> f64 {
        self.projection_distance_m
    }

    fn headings_rad(&self) -> Option<&[f64]> {
        Some(&self.headings_rad)
    }

    fn angular_velocities_radps(&self) -> Option<&[f64]> {
        Some(&self.angular_radps)
    }

    fn body_centres_world(&self) -> Option<&[Vec2]> {
        Some(&self.centres_world)
    }
}
