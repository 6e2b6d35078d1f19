//! `[safety]`: the robot–robot safety filter's scenario table, shared by the layers whose
//! robots it keeps apart (the followers filter their own commands against followers, leaders
//! and obstacles; see `herd_followers::safety`).

use crate::InvalidKey;
use crate::error::{Short, require_finite, require_non_negative};
use serde::{Deserialize, Serialize};

/// `safety.mode`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SafetyMode {
    /// No robot–robot filter (the default): robots are kept out of obstacles only.
    #[default]
    None,
    /// Every follower's command is minimally changed by a discrete-time barrier so that no
    /// two robots come closer than the sum of their radii plus `margin_m`.
    Barrier,
}

/// `[safety]`.
///
/// `Default` (also exactly what an empty table parses to): `mode = "none"`,
/// `margin_m = 0.01`, `gamma = 0.5`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyConfig {
    /// `none` (default) or `barrier`.
    #[serde(default)]
    pub mode: SafetyMode,
    /// The gap kept between two robots' bodies (and between a body and an obstacle), metres
    /// (finite, ≥ 0); default 0.01.
    #[serde(default = "SafetyConfig::default_margin")]
    pub margin_m: f64,
    /// γ of the discrete-time barrier h(t + dt) ≥ (1 − γ) h(t), per step, in (0, 1];
    /// default 0.5. Smaller is more cautious (a pair closes at most the fraction γ of its
    /// remaining barrier value per step).
    #[serde(default = "SafetyConfig::default_gamma")]
    pub gamma: f64,
}

impl SafetyConfig {
    /// Default `margin_m`, m.
    pub const DEFAULT_MARGIN_M: f64 = 0.01;
    /// Default `gamma` (per step).
    pub const DEFAULT_GAMMA: f64 = 0.5;

    fn default_margin() -> f64 {
        Self::DEFAULT_MARGIN_M
    }
    fn default_gamma() -> f64 {
        Self::DEFAULT_GAMMA
    }

    /// True when the robot–robot filter is on.
    pub fn is_barrier(&self) -> bool {
        self.mode == SafetyMode::Barrier
    }

    /// Checks every value; key paths are relative to `[safety]` (`margin_m`, `gamma`).
    pub fn validate(&self) -> Result<(), InvalidKey> {
        require_non_negative("margin_m", self.margin_m)?;
        require_finite("gamma", self.gamma)?;
        if !(self.gamma > 0.0 && self.gamma <= 1.0) {
            return Err(InvalidKey::new("gamma", format!("must be in (0, 1], got {}", Short(self.gamma))));
        }
        Ok(())
    }
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self { mode: SafetyMode::None, margin_m: Self::DEFAULT_MARGIN_M, gamma: Self::DEFAULT_GAMMA }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_table_parses_to_defaults_and_round_trips() {
        let cfg: SafetyConfig = toml::from_str("").unwrap();
        assert_eq!(cfg, SafetyConfig::default());
        assert!(cfg.validate().is_ok() && !cfg.is_barrier());
        let on: SafetyConfig = toml::from_str("mode = \"barrier\"\nmargin_m = 0.005\ngamma = 1.0").unwrap();
        assert!(on.is_barrier() && on.validate().is_ok());
        assert_eq!(toml::from_str::<SafetyConfig>(&toml::to_string(&on).unwrap()).unwrap(), on);
        assert!(toml::from_str::<SafetyConfig>("mode = \"magic\"").is_err());
        assert!(toml::from_str::<SafetyConfig>("margin = 0.1").is_err());
    }

    #[test]
    fn validation_names_the_key() {
        for (margin_m, gamma, key, text) in [
            (-0.1, 0.5, "margin_m", "must be >= 0, got -0.1"),
            (f64::INFINITY, 0.5, "margin_m", "finite"),
            (0.0, 0.0, "gamma", "must be in (0, 1], got 0"),
            (0.0, 1.5, "gamma", "must be in (0, 1], got 1.5"),
            (0.0, f64::NAN, "gamma", "finite"),
        ] {
            let e = SafetyConfig { mode: SafetyMode::Barrier, margin_m, gamma }.validate().unwrap_err();
            assert_eq!(e.key, key);
            assert!(e.message.contains(text), "{e}");
        }
    }
}
