//! The scenario's `[planner]` table.
//!
//! Parsed once by serde (`deny_unknown_fields`, so a misspelt key is an error at its line),
//! then checked by [`PlannerConfig::validate`], whose key paths are relative to `[planner]`.

use crate::registry::PlannerRegistry;
use herd_core::InvalidKey;
use herd_core::error::{
    MAX_COORDINATE_M, Short, require_finite, require_length, require_non_negative, require_positive,
};
use serde::{Deserialize, Serialize};

/// `[planner]`: which planner, its grid, the clearance, and the time law of the reference.
///
/// Every key is optional; a missing key takes the value of [`PlannerConfig::default`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// Registered planner name: `potential-field | dijkstra | a-star | rrt-star | prm` for the
    /// built-in planners, or a kind added to a [`PlannerRegistry`]. Default `"potential-field"`,
    /// the planner of the paper's simulation.
    pub kind: String,
    /// Grid cell size, metres. Default 0.05.
    pub resolution_m: f64,
    /// Minimum distance the reference path keeps from every obstacle, metres (the inflation
    /// radius of the obstacles). Default 0.8. Zero is allowed.
    pub clearance_m: f64,
    /// Extra distance the grid keeps beyond `clearance_m`, metres, so that the smoothed curve
    /// has room to bend around the grid path without entering the clearance. Default 0.03.
    /// Grid cells are blocked when their centre is closer than
    /// `sqrt((clearance_m + margin_m)² + resolution_m²/2)` to an obstacle; then every segment
    /// between two adjacent free cell centres keeps `clearance_m + margin_m`.
    pub margin_m: f64,
    /// Cruise speed V of the trapezoidal time law, m/s (MATH.md §2.3). Default 1.0.
    pub speed_mps: f64,
    /// Ramp time t_r of the time law, seconds (0 = instant start and stop). Default 2.0.
    pub ramp_time_s: f64,
    /// How many times the smoothing may be relaxed (grid points re-inserted between the knots
    /// of an offending spline segment) before planning fails with `PlanError::Smoothing`.
    /// Default 32.
    pub max_smoothing_iterations: usize,
    /// `rrt-star` and `prm`: how many random points the planner draws (free or not) before it
    /// gives up with [`crate::SampleBudgetExhausted`]. Default 3000; 1 to [`MAX_SAMPLES`]
    /// (10⁶).
    pub max_samples: usize,
    /// `rrt-star`: the steer length, metres — how far a new node may be from the tree node it
    /// grows from, and how near the goal a node must be to be joined to it. Default 1.0;
    /// > 0 and at most 10⁶ m.
    pub step_m: f64,
    /// `rrt-star`: how many nearest tree nodes are candidate parents of a new node and are
    /// rewired through it; `prm`: how many nearest milestones each milestone (and the start
    /// and goal) is joined to. Default 30; 1 to [`MAX_NEIGHBOURS`] (64).
    pub neighbours: usize,
    /// `rrt-star`: the probability that a draw is the goal itself instead of a uniform point.
    /// Default 0.05; 0 to 1.
    pub goal_bias: f64,
    /// The seed of the sampling planners' random stream. **Not a scenario key**: set by the
    /// integration crate from `sim.seed` (same seed, same path); 0 when the table is parsed.
    #[serde(skip)]
    pub seed: u64,
    /// What the planner knows of the world: `"full"` (default: every obstacle, planned once
    /// before the run) or `"sensed"` (only the obstacles some leader has sensed; unknown
    /// space is free, and the run replans when what it learns blocks the reference or the
    /// body stalls: MATH.md §10.6). Read by the integration crate, which owns the run.
    pub knowledge: Knowledge,
    /// `[planner.potential_field]`: the potential-field planner's parameters.
    pub potential_field: PotentialFieldConfig,
}

impl Default for PlannerConfig {
    /// The paper-like defaults: a potential field on a 5 cm grid keeping 0.8 m from every
    /// obstacle, cruising at 1 m/s with 2 s ramps.
    fn default() -> Self {
        Self {
            kind: "potential-field".to_owned(),
            resolution_m: 0.05,
            clearance_m: 0.8,
            margin_m: 0.03,
            speed_mps: 1.0,
            ramp_time_s: 2.0,
            max_smoothing_iterations: 32,
            max_samples: 3000,
            step_m: 1.0,
            neighbours: 30,
            goal_bias: 0.05,
            seed: 0,
            knowledge: Knowledge::Full,
            potential_field: PotentialFieldConfig::default(),
        }
    }
}

/// `planner.knowledge`: which obstacles the planner may use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Knowledge {
    /// Every obstacle of the world, known before the run.
    #[default]
    Full,
    /// Only the obstacles the leaders have sensed so far; the rest of the world is assumed free.
    Sensed,
}

/// `[planner.potential_field]`: attractive and repulsive potentials and the escape budget.
///
/// On a free cell centre `p` at distance `d` from the nearest obstacle, with `e = d − clearance_m`:
///
/// `U(p) = attractive_gain·‖p − goal‖ + ½·repulsive_gain·(1/e − 1/influence_m)²` when
/// `e < influence_m`, without the second term otherwise. The goal cell is a sink.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PotentialFieldConfig {
    /// Gain of the conic attractive potential, per metre (> 0). Default 1.0.
    pub attractive_gain: f64,
    /// Gain of the repulsive potential, m (≥ 0; 0 switches repulsion off). Default 0.02.
    pub repulsive_gain: f64,
    /// How far beyond the clearance obstacles repel, metres (≥ 0; 0 switches repulsion off).
    /// Default 1.0.
    pub influence_m: f64,
    /// Escape from a local minimum: how many grid cells the basin-filling search may examine
    /// without finding a cell of lower potential before planning fails with
    /// `PlanError::LocalMinimum`. 0 disables escaping (the first local minimum is an error).
    /// Default 1 000 000.
    pub escape_budget_cells: usize,
}

impl Default for PotentialFieldConfig {
    /// Mild repulsion reaching 1 m beyond the clearance, escape enabled.
    fn default() -> Self {
        Self { attractive_gain: 1.0, repulsive_gain: 0.02, influence_m: 1.0, escape_budget_cells: 1_000_000 }
    }
}

impl PotentialFieldConfig {
    /// Checks the values. Key paths are relative to `[planner.potential_field]`.
    pub fn validate(&self) -> Result<(), InvalidKey> {
        require_positive("attractive_gain", self.attractive_gain)?;
        require_non_negative("repulsive_gain", self.repulsive_gain)?;
        require_non_negative("influence_m", self.influence_m)?;
        require_at_most("influence_m", self.influence_m, MAX_COORDINATE_M)?;
        require_count("escape_budget_cells", self.escape_budget_cells)?;
        Ok(())
    }
}

impl PlannerConfig {
    /// Checks every value, `kind` against the built-in planners
    /// ([`PlannerRegistry::builtin`]). Key paths are relative to `[planner]` (prefix them with
    /// [`InvalidKey::within`]); messages name the offending value.
    pub fn validate(&self) -> Result<(), InvalidKey> {
        self.validate_with(&PlannerRegistry::builtin())
    }

    /// Checks every value, `kind` against the planners of `registry`.
    pub fn validate_with(&self, registry: &PlannerRegistry) -> Result<(), InvalidKey> {
        registry.check_kind(&self.kind)?;
        self.validate_parameters()
    }

    /// Checks everything except `kind` (used by planners built directly, not by name).
    pub fn validate_parameters(&self) -> Result<(), InvalidKey> {
        require_length("resolution_m", self.resolution_m)?;
        require_non_negative("clearance_m", self.clearance_m)?;
        require_at_most("clearance_m", self.clearance_m, MAX_COORDINATE_M)?;
        require_non_negative("margin_m", self.margin_m)?;
        require_at_most("margin_m", self.margin_m, MAX_COORDINATE_M)?;
        require_count("max_smoothing_iterations", self.max_smoothing_iterations)?;
        require_positive("speed_mps", self.speed_mps)?;
        require_non_negative("ramp_time_s", self.ramp_time_s)?;
        require_count_in("max_samples", self.max_samples, 1, MAX_SAMPLES)?;
        require_length("step_m", self.step_m)?;
        require_count_in("neighbours", self.neighbours, 1, MAX_NEIGHBOURS)?;
        require_finite("goal_bias", self.goal_bias)?;
        if !(0.0..=1.0).contains(&self.goal_bias) {
            return Err(InvalidKey::new("goal_bias", format!("must be within [0, 1], got {}", Short(self.goal_bias))));
        }
        self.potential_field.validate().map_err(|e| e.within("potential_field"))
    }
}

/// Fails unless `value` ≤ `max` (a length is limited like a coordinate, `MAX_COORDINATE_M`).
fn require_at_most(key: &str, value: f64, max: f64) -> Result<(), InvalidKey> {
    if value <= max {
        Ok(())
    } else {
        Err(InvalidKey::new(key, format!("must be <= {} m, got {}", Short(max), Short(value))))
    }
}

/// The largest `planner.max_samples`. The sampling planners keep every kept sample: about
/// 60 B each for RRT*, and for PRM 40 B plus 32 B per roadmap edge (up to `neighbours` per
/// milestone), so at most a few GB at both limits.
pub const MAX_SAMPLES: usize = 1_000_000;

/// The largest `planner.neighbours`.
pub const MAX_NEIGHBOURS: usize = 64;

/// Fails unless `lo` ≤ `value` ≤ `hi`.
fn require_count_in(key: &str, value: usize, lo: usize, hi: usize) -> Result<(), InvalidKey> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(InvalidKey::new(key, format!("must be within [{lo}, {hi}], got {value}")))
    }
}

/// Fails unless a count fits the TOML integers the resolved scenario is written with (≤ 2⁶³ − 1).
fn require_count(key: &str, value: usize) -> Result<(), InvalidKey> {
    if i64::try_from(value).is_ok() {
        Ok(())
    } else {
        Err(InvalidKey::new(key, format!("must be <= {}, got {value}", i64::MAX)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use herd_core::PlanError;

    #[test]
    fn defaults_fill_missing_keys() {
        let cfg: PlannerConfig = toml::from_str("kind = \"a-star\"\nresolution_m = 0.1").unwrap();
        assert_eq!(cfg.kind, "a-star");
        assert_eq!(cfg.resolution_m, 0.1);
        assert_eq!(cfg.clearance_m, 0.8);
        assert_eq!(cfg.ramp_time_s, 2.0);
        assert_eq!(cfg.potential_field, PotentialFieldConfig::default());
        assert_eq!(toml::from_str::<PlannerConfig>("").unwrap(), PlannerConfig::default());
        assert!(PlannerConfig::default().validate().is_ok());
    }

    #[test]
    fn unknown_keys_are_rejected_with_their_name() {
        let err = toml::from_str::<PlannerConfig>("resolution = 0.1").unwrap_err();
        assert!(err.to_string().contains("resolution"), "{err}");
        let err = toml::from_str::<PlannerConfig>("[potential_field]\ngain = 1.0").unwrap_err();
        assert!(err.to_string().contains("gain"), "{err}");
    }

    #[test]
    fn unknown_kind_lists_registered_kinds() {
        let cfg = PlannerConfig { kind: "rrt".into(), ..PlannerConfig::default() };
        let err = cfg.validate().unwrap_err();
        assert_eq!(err.key, "kind");
        assert!(err.message.contains("\"rrt\""), "{err}");
        assert_eq!(
            err.message,
            "unknown planner kind \"rrt\"; registered kinds: potential-field, dijkstra, a-star, rrt-star, prm"
        );
        let mut registry = PlannerRegistry::builtin();
        registry.register("rrt", |_| Err(PlanError::Grid(herd_core::GridError::BadResolution { resolution_m: 0.0 })));
        assert!(cfg.validate_with(&registry).is_ok());
        assert!(cfg.validate_with(&PlannerRegistry::empty()).unwrap_err().message.ends_with("registered kinds: "));
    }

    #[test]
    fn bad_values_name_key_and_value() {
        let cfg = PlannerConfig { resolution_m: -0.5, ..PlannerConfig::default() };
        let err = cfg.validate().unwrap_err();
        assert_eq!(err.key, "resolution_m");
        assert!(err.message.contains("-0.5"), "{err}");
        let cfg = PlannerConfig { speed_mps: 0.0, ..PlannerConfig::default() };
        assert_eq!(cfg.validate().unwrap_err().key, "speed_mps");
        let cfg = PlannerConfig { clearance_m: f64::NAN, ..PlannerConfig::default() };
        assert_eq!(cfg.validate().unwrap_err().key, "clearance_m");
        let mut cfg = PlannerConfig::default();
        cfg.potential_field.influence_m = -1.0;
        let err = cfg.validate().unwrap_err().within("planner");
        assert_eq!(err.key, "planner.potential_field.influence_m");
        assert!(err.message.contains("-1"), "{err}");
    }

    #[test]
    fn sampling_keys_are_validated_with_their_bounds() {
        let bad = [
            (
                PlannerConfig { max_samples: 0, ..PlannerConfig::default() },
                "max_samples",
                "must be within [1, 1000000], got 0",
            ),
            (PlannerConfig { max_samples: MAX_SAMPLES + 1, ..PlannerConfig::default() }, "max_samples", "got 1000001"),
            (PlannerConfig { step_m: 0.0, ..PlannerConfig::default() }, "step_m", "must be > 0, got 0"),
            (PlannerConfig { step_m: 2e6, ..PlannerConfig::default() }, "step_m", "got 2e6"),
            (PlannerConfig { step_m: f64::NAN, ..PlannerConfig::default() }, "step_m", "finite"),
            (
                PlannerConfig { neighbours: 0, ..PlannerConfig::default() },
                "neighbours",
                "must be within [1, 64], got 0",
            ),
            (
                PlannerConfig { goal_bias: 1.5, ..PlannerConfig::default() },
                "goal_bias",
                "must be within [0, 1], got 1.5",
            ),
            (PlannerConfig { goal_bias: f64::INFINITY, ..PlannerConfig::default() }, "goal_bias", "finite"),
        ];
        for (cfg, key, message) in bad {
            let err = cfg.validate().unwrap_err();
            assert_eq!(err.key, key);
            assert!(err.message.contains(message), "{err}");
        }
        let cfg: PlannerConfig =
            toml::from_str("kind = \"rrt-star\"\nmax_samples = 500\nstep_m = 0.5\nneighbours = 20\ngoal_bias = 0.1")
                .unwrap();
        assert_eq!((cfg.max_samples, cfg.step_m, cfg.neighbours, cfg.goal_bias), (500, 0.5, 20, 0.1));
        assert!(cfg.validate().is_ok());
    }

    #[test]
    fn the_seed_is_not_a_key_and_is_not_written() {
        // Seeded from `sim.seed` by the integration crate, never from `[planner]`.
        let err = toml::from_str::<PlannerConfig>("seed = 3").unwrap_err();
        assert!(err.to_string().contains("unknown field `seed`"), "{err}");
        let cfg = PlannerConfig { seed: 3, ..PlannerConfig::default() };
        let text = toml::to_string(&cfg).unwrap();
        assert!(!text.contains("seed"), "{text}");
        // New keys follow the old ones, before the potential-field table.
        let order: Vec<usize> =
            ["max_smoothing_iterations", "max_samples", "step_m", "neighbours", "goal_bias", "[potential_field]"]
                .iter()
                .map(|k| text.find(k).unwrap_or_else(|| panic!("{k} in {text}")))
                .collect();
        assert!(order.windows(2).all(|w| w[0] < w[1]), "{text}");
        assert_eq!(toml::from_str::<PlannerConfig>(&text).unwrap(), PlannerConfig::default());
    }
}
