//! The `[leaders]` table of a scenario.

use herd_core::error::{Short, require_finite, require_non_negative, require_positive};
use herd_core::{InvalidKey, ReferenceMode};
use serde::{Deserialize, Serialize};

/// Largest accepted `count` (a guard against absurd allocations from a typo).
pub const MAX_LEADERS: usize = 1_000_000;

/// Smallest accepted `spacing_m`, metres: below it the meshes' corner cross products
/// (spacing²) approach the round-off of positions of a world ±10⁶ m wide.
pub const MIN_SPACING_M: f64 = 1e-3;

/// Largest accepted `spacing_m`, metres: a ladder of [`MAX_LEADERS`] is then at most 5·10⁹ m
/// long, and every position and product of positions the monitors form stays finite.
pub const MAX_SPACING_M: f64 = 1e4;

/// Accepted range of `mass_kg`, kg. With the gain bounds below, every rate of the linearised
/// network (κ/m, c/m, k3/m, k4/m: at most 10¹⁸; k_v, k_v k2: at most 10¹²; κ/m at least
/// 10⁻¹²) is a normal f64, so both stability limits are finite and positive. Outside it,
/// `mass_kg = 1e-308` for instance, κ/m overflows and the stability analysis gives NaN.
pub const MASS_RANGE_KG: (f64, f64) = (1e-6, 1e6);

/// Smallest accepted `stiffness`, N/m (a smaller κ/m could underflow to 0, and the limit
/// become infinite).
pub const MIN_STIFFNESS: f64 = 1e-6;

/// Largest accepted `stiffness`, `damping`, `friction` and `orienting_gain` (N/m or N·s/m).
pub const MAX_FORCE_GAIN: f64 = 1e12;

/// Largest accepted `tracking_servo` and `tracking_gain`, 1/s.
pub const MAX_RATE_GAIN: f64 = 1e6;

/// How the dashpot of each edge acts (MATH.md §2.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DamperKind {
    /// `d_kl = −c (ẋ_k − ẋ_l)`: the paper's damper, on the full relative velocity. It also
    /// resists rigid rotation of the body.
    #[default]
    Isotropic,
    /// `d_kl = −c ((ẋ_k − ẋ_l)·n_kl) n_kl`: a dashpot along the edge only.
    Axial,
}

/// Time integrator of the leader dynamics (MATH.md §7).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// `v ← v + dt a(x, v); x ← x + dt v` (symplectic Euler), `"semi-implicit-euler"`.
    #[default]
    SemiImplicitEuler,
    /// Classical fourth-order Runge–Kutta, `"rk4"`.
    Rk4,
}

/// How the leaders respond to obstacles (MATH.md §2.6, §2.6a).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObstacleResponse {
    /// `"barrier"`: the paper's sensing force, and after each step's velocity update a
    /// safety filter on every leader's velocity, `v·n ≥ −α (d − d_min)` for every obstacle
    /// it senses ([`crate::barrier`]). No leader that starts at least `min_clearance_m` from
    /// every obstacle ever comes closer, whatever the other forces.
    #[default]
    Barrier,
    /// `"capped"`: the paper's sensing force only, saturated at `max_sensing_force`; a
    /// tracking push larger than that can drive a leader into an obstacle.
    Capped,
}

/// Largest accepted `barrier_rate`, 1/s (with `barrier_rate · dt_s ≤ 1` checked per run).
pub const MAX_BARRIER_RATE: f64 = 1e6;

/// `[leaders]`: the ladder and its gains.
///
/// Every key is optional; a missing key takes the value of [`LeadersConfig::default`],
/// which is MATH.md §7's table. Unknown keys are an error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LeadersConfig {
    /// Number of leaders M (even, ≥ 4); M/2 rows, M/2 − 1 meshes. Default 10.
    pub count: usize,
    /// Rest spacing l0 of rails and rungs, metres (diagonals rest at √2·l0), at most 10⁴.
    /// Default 1.0.
    pub spacing_m: f64,
    /// Mass m of each leader, kg, from 10⁻⁶ to 10⁶. Default 1.0.
    pub mass_kg: f64,
    /// Spring stiffness κ, N/m, from 10⁻⁶ to 10¹². Default 200.
    pub stiffness: f64,
    /// Damping constant c, N·s/m, at most 10¹². Default 4.
    pub damping: f64,
    /// Damper model, `"isotropic"` (paper) or `"axial"`. Default isotropic.
    pub damper: DamperKind,
    /// Friction k3, N·s/m, on every leader, at most 10¹². Default 0.5.
    pub friction: f64,
    /// Head velocity-servo gain k_v, 1/s, at most 10⁶. Default 5.
    pub tracking_servo: f64,
    /// Position feedback k2 in `v_ref = Γ̇ + k2 (Γ − c_x)`, 1/s, at most 10⁶. Default 1.
    pub tracking_gain: f64,
    /// Orienting stiffness k4, N/m (with the unit tangent τ), at most 10¹². Default 50.
    pub orienting_gain: f64,
    /// Sensing gain k1, N·m². Default 0.5.
    pub sensing_gain: f64,
    /// Safe distance δ, metres; the sensing force saturates at `max_sensing_force` for d ≤ δ.
    /// Default 0.2.
    pub safe_distance_m: f64,
    /// Sensing range R_s, metres (> δ); obstacles farther away exert no force. Default 1.0.
    pub sensing_range_m: f64,
    /// Saturation F_max of the sensing force, N. Default 20 (≈ 0.1 κ l0).
    pub max_sensing_force: f64,
    /// `"semi-implicit-euler"` (default) or `"rk4"`.
    pub integrator: IntegratorKind,
    /// Initial perturbation, metres: each leader's rest position is offset by a seeded random
    /// vector drawn **uniformly from the disk of this radius** (so this is the maximum offset,
    /// not a standard deviation). Default 0 (start exactly at rest).
    pub init_perturbation_m: f64,
    /// How the reference advances: `"governed"` (default; Γ waits for the body, MATH.md §2.3a)
    /// or `"timed"` (the paper's Γ(t)).
    pub reference: ReferenceMode,
    /// e₀ of the governed reference, metres: the reference runs at its planned pace while
    /// ‖Γ − c_x‖ ≤ e₀, slows down linearly beyond and waits from 2e₀ on. Default 1.5 (the
    /// head servo then pushes hard enough to squeeze a 1 m ladder through a 1 m gate).
    pub reference_lag_m: f64,
    /// `"barrier"` (default: sensing force plus the safety filter) or `"capped"` (the
    /// paper's sensing force only).
    pub obstacle_response: ObstacleResponse,
    /// d_min, metres: the clearance the safety filter keeps from every obstacle, ≥ 0 and (with
    /// `"barrier"`) < `safe_distance_m`. Default 0.05.
    pub min_clearance_m: f64,
    /// α, 1/s: the safety filter lets a leader approach an obstacle at most at
    /// `α (d − d_min)`; > 0, at most 10⁶, and `barrier_rate · dt_s ≤ 1` is required
    /// ([`crate::LeaderNetwork::check_time_step`]). Default 20.
    pub barrier_rate: f64,
}

impl Default for LeadersConfig {
    /// MATH.md §7: M = 10, l0 = 1 m, m = 1 kg, κ = 200 N/m, c = 4 N·s/m (isotropic),
    /// k3 = 0.5, k_v = 5, k2 = 1, k4 = 50, k1 = 0.5, δ = 0.2 m, R_s = 1 m, F_max = 20 N,
    /// semi-implicit Euler, no initial perturbation; the safety filter on, with d_min = 0.05 m
    /// and α = 20 1/s (so `dt_s ≤ 0.05 s`, above the stability limit 0.039 s).
    fn default() -> Self {
        Self {
            count: 10,
            spacing_m: 1.0,
            mass_kg: 1.0,
            stiffness: 200.0,
            damping: 4.0,
            damper: DamperKind::Isotropic,
            friction: 0.5,
            tracking_servo: 5.0,
            tracking_gain: 1.0,
            orienting_gain: 50.0,
            sensing_gain: 0.5,
            safe_distance_m: 0.2,
            sensing_range_m: 1.0,
            max_sensing_force: 20.0,
            integrator: IntegratorKind::SemiImplicitEuler,
            init_perturbation_m: 0.0,
            reference: ReferenceMode::Governed,
            reference_lag_m: 1.5,
            obstacle_response: ObstacleResponse::Barrier,
            min_clearance_m: 0.05,
            barrier_rate: 20.0,
        }
    }
}

impl LeadersConfig {
    /// Checks every key; errors name the key relative to `[leaders]` and the offending value.
    ///
    /// Gains may be 0 (which switches their term off, e.g. for the homogeneous system of
    /// Proposition 1); `spacing_m`, `mass_kg`, `stiffness` and `sensing_range_m` must be > 0.
    /// The keys that enter the stability limit are bounded so that it is always a finite
    /// positive number ([`MAX_SPACING_M`], [`MASS_RANGE_KG`], [`MIN_STIFFNESS`],
    /// [`MAX_FORCE_GAIN`], [`MAX_RATE_GAIN`]). `min_clearance_m` and `barrier_rate` are
    /// checked with either `obstacle_response`; `min_clearance_m < safe_distance_m` only with
    /// `"barrier"` (so a `"capped"` table that was valid before stays valid).
    pub fn validate(&self) -> Result<(), InvalidKey> {
        if self.count < 4 || !self.count.is_multiple_of(2) {
            return Err(InvalidKey::new("count", format!("must be even and >= 4, got {}", self.count)));
        }
        if self.count > MAX_LEADERS {
            return Err(InvalidKey::new("count", format!("must be <= {MAX_LEADERS}, got {}", self.count)));
        }
        require_positive("spacing_m", self.spacing_m)?;
        if self.spacing_m < MIN_SPACING_M {
            return Err(InvalidKey::new(
                "spacing_m",
                format!("must be >= {} m, got {}", Short(MIN_SPACING_M), Short(self.spacing_m)),
            ));
        }
        require_at_most("spacing_m", self.spacing_m, MAX_SPACING_M, "m")?;
        require_positive("mass_kg", self.mass_kg)?;
        let (lightest, heaviest) = MASS_RANGE_KG;
        if !(lightest..=heaviest).contains(&self.mass_kg) {
            return Err(InvalidKey::new(
                "mass_kg",
                format!(
                    "must be between {} and {} kg, or the stability limit overflows, got {}",
                    Short(lightest),
                    Short(heaviest),
                    Short(self.mass_kg)
                ),
            ));
        }
        require_positive("stiffness", self.stiffness)?;
        if self.stiffness < MIN_STIFFNESS {
            return Err(InvalidKey::new(
                "stiffness",
                format!("must be >= {} N/m, got {}", Short(MIN_STIFFNESS), Short(self.stiffness)),
            ));
        }
        require_at_most("stiffness", self.stiffness, MAX_FORCE_GAIN, "N/m")?;
        for (key, value, max, unit) in [
            ("damping", self.damping, MAX_FORCE_GAIN, "N·s/m"),
            ("friction", self.friction, MAX_FORCE_GAIN, "N·s/m"),
            ("tracking_servo", self.tracking_servo, MAX_RATE_GAIN, "1/s"),
            ("tracking_gain", self.tracking_gain, MAX_RATE_GAIN, "1/s"),
            ("orienting_gain", self.orienting_gain, MAX_FORCE_GAIN, "N/m"),
        ] {
            require_non_negative(key, value)?;
            require_at_most(key, value, max, unit)?;
        }
        require_non_negative("sensing_gain", self.sensing_gain)?;
        require_non_negative("safe_distance_m", self.safe_distance_m)?;
        require_positive("sensing_range_m", self.sensing_range_m)?;
        require_non_negative("max_sensing_force", self.max_sensing_force)?;
        require_positive("reference_lag_m", self.reference_lag_m)?;
        require_at_most("reference_lag_m", self.reference_lag_m, 1e6, "m")?;
        require_finite("init_perturbation_m", self.init_perturbation_m)?;
        require_non_negative("init_perturbation_m", self.init_perturbation_m)?;
        if self.safe_distance_m >= self.sensing_range_m {
            return Err(InvalidKey::new(
                "safe_distance_m",
                format!(
                    "must be < sensing_range_m ({}), got {}",
                    Short(self.sensing_range_m),
                    Short(self.safe_distance_m)
                ),
            ));
        }
        require_non_negative("min_clearance_m", self.min_clearance_m)?;
        if self.obstacle_response == ObstacleResponse::Barrier && self.min_clearance_m >= self.safe_distance_m {
            return Err(InvalidKey::new(
                "min_clearance_m",
                format!(
                    "must be < safe_distance_m ({}) with obstacle_response = \"barrier\", got {}",
                    Short(self.safe_distance_m),
                    Short(self.min_clearance_m)
                ),
            ));
        }
        require_positive("barrier_rate", self.barrier_rate)?;
        require_at_most("barrier_rate", self.barrier_rate, MAX_BARRIER_RATE, "1/s")?;
        Ok(())
    }

    /// Fails unless the safety filter's discrete condition holds for `dt_s`:
    /// `barrier_rate · dt_s ≤ 1` (MATH.md §2.6a; above it a leader could overshoot d_min
    /// in one step). Always `Ok` with `obstacle_response = "capped"`. The error names
    /// `barrier_rate` (relative to `[leaders]`) and says which `dt_s` would do.
    pub fn check_barrier_time_step(&self, dt_s: f64) -> Result<(), InvalidKey> {
        if self.obstacle_response == ObstacleResponse::Capped || self.barrier_rate * dt_s <= 1.0 {
            return Ok(());
        }
        Err(InvalidKey::new(
            "barrier_rate",
            format!(
                "barrier_rate × sim.dt_s must be <= 1 for the safety filter, got {} 1/s × {} s = {}: \
                 lower leaders.barrier_rate to at most {} 1/s or sim.dt_s to at most {} s",
                Short(self.barrier_rate),
                Short(dt_s),
                Short(self.barrier_rate * dt_s),
                Short(1.0 / dt_s),
                Short(1.0 / self.barrier_rate)
            ),
        ))
    }
}

/// Fails unless `value ≤ max` (a finite `value` is checked before).
fn require_at_most(key: &str, value: f64, max: f64, unit: &str) -> Result<(), InvalidKey> {
    if value <= max {
        Ok(())
    } else {
        Err(InvalidKey::new(key, format!("must be <= {} {unit}, got {}", Short(max), Short(value))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_matches_math_table() {
        let c = LeadersConfig::default();
        c.validate().unwrap();
        assert_eq!((c.count, c.stiffness, c.damping, c.max_sensing_force), (10, 200.0, 4.0, 20.0));
        assert_eq!((c.obstacle_response, c.min_clearance_m, c.barrier_rate), (ObstacleResponse::Barrier, 0.05, 20.0));
    }

    #[test]
    fn capped_keeps_todays_validation_and_skips_the_barrier_time_step() {
        // With "capped", d_min need not be below δ (δ = 0 was, and stays, valid).
        let capped = LeadersConfig {
            obstacle_response: ObstacleResponse::Capped,
            safe_distance_m: 0.0,
            min_clearance_m: 0.05,
            ..Default::default()
        };
        capped.validate().unwrap();
        capped.check_barrier_time_step(1.0).unwrap();
        let barrier = LeadersConfig { obstacle_response: ObstacleResponse::Barrier, ..capped };
        assert_eq!(barrier.validate().unwrap_err().key, "min_clearance_m");
        // α dt ≤ 1 exactly at the limit; above it the message names both keys.
        let d = LeadersConfig::default();
        d.check_barrier_time_step(0.05).unwrap();
        let err = d.check_barrier_time_step(0.1).unwrap_err();
        assert_eq!(err.key, "barrier_rate");
        assert!(err.message.contains("sim.dt_s") && err.message.contains("20 1/s × 0.1 s = 2"), "{err}");
        assert!(err.message.contains("at most 10 1/s or sim.dt_s to at most 0.05 s"), "{err}");
    }

    #[test]
    fn bad_values_name_their_key() {
        let cases: Vec<(LeadersConfig, &str, &str)> = vec![
            (LeadersConfig { count: 7, ..Default::default() }, "count", "must be even and >= 4, got 7"),
            (LeadersConfig { count: 2, ..Default::default() }, "count", "got 2"),
            (LeadersConfig { spacing_m: 0.0, ..Default::default() }, "spacing_m", "got 0"),
            (LeadersConfig { mass_kg: f64::NAN, ..Default::default() }, "mass_kg", "finite"),
            (LeadersConfig { stiffness: -1.0, ..Default::default() }, "stiffness", "got -1"),
            (LeadersConfig { damping: -0.1, ..Default::default() }, "damping", "got -0.1"),
            (LeadersConfig { friction: -2.0, ..Default::default() }, "friction", "got -2"),
            (LeadersConfig { sensing_range_m: 0.0, ..Default::default() }, "sensing_range_m", "got 0"),
            (
                LeadersConfig { safe_distance_m: 1.5, ..Default::default() },
                "safe_distance_m",
                "must be < sensing_range_m (1), got 1.5",
            ),
            (LeadersConfig { max_sensing_force: -3.0, ..Default::default() }, "max_sensing_force", "got -3"),
            (
                LeadersConfig { init_perturbation_m: f64::INFINITY, ..Default::default() },
                "init_perturbation_m",
                "finite",
            ),
            (LeadersConfig { orienting_gain: -50.0, ..Default::default() }, "orienting_gain", "got -50"),
            (LeadersConfig { spacing_m: 1e308, ..Default::default() }, "spacing_m", "must be <= 10000 m, got 1e308"),
            (
                LeadersConfig { mass_kg: 1e-308, ..Default::default() },
                "mass_kg",
                "must be between 1e-6 and 1e6 kg, or the stability limit overflows, got 1e-308",
            ),
            (LeadersConfig { mass_kg: 1e7, ..Default::default() }, "mass_kg", "got 1e7"),
            (LeadersConfig { stiffness: 1e308, ..Default::default() }, "stiffness", "must be <= 1e12 N/m, got 1e308"),
            (LeadersConfig { stiffness: 1e-9, ..Default::default() }, "stiffness", "must be >= 1e-6 N/m, got 1e-9"),
            (LeadersConfig { damping: 1e308, ..Default::default() }, "damping", "must be <= 1e12 N·s/m, got 1e308"),
            (LeadersConfig { friction: 2e12, ..Default::default() }, "friction", "got 2e12"),
            (
                LeadersConfig { tracking_servo: 1e7, ..Default::default() },
                "tracking_servo",
                "must be <= 1e6 1/s, got 1e7",
            ),
            (LeadersConfig { tracking_gain: 1e300, ..Default::default() }, "tracking_gain", "got 1e300"),
            (LeadersConfig { orienting_gain: 1e13, ..Default::default() }, "orienting_gain", "<= 1e12 N/m"),
            (LeadersConfig { min_clearance_m: -0.01, ..Default::default() }, "min_clearance_m", "must be >= 0"),
            (LeadersConfig { min_clearance_m: f64::NAN, ..Default::default() }, "min_clearance_m", "finite"),
            (
                LeadersConfig { min_clearance_m: 0.2, ..Default::default() },
                "min_clearance_m",
                "must be < safe_distance_m (0.2) with obstacle_response = \"barrier\", got 0.2",
            ),
            (LeadersConfig { barrier_rate: 0.0, ..Default::default() }, "barrier_rate", "must be > 0, got 0"),
            (LeadersConfig { barrier_rate: f64::INFINITY, ..Default::default() }, "barrier_rate", "finite"),
            (LeadersConfig { barrier_rate: 2e6, ..Default::default() }, "barrier_rate", "must be <= 1e6 1/s"),
        ];
        for (cfg, key, msg) in cases {
            let err = cfg.validate().unwrap_err();
            assert_eq!(err.key, key, "{err}");
            assert!(err.message.contains(msg), "{err}");
        }
    }
}
