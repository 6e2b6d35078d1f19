//! `[followers]`: the scenario table of the follower layer.
//!
//! Parsed once by serde (`deny_unknown_fields` everywhere), then [`FollowersConfig::validate`]
//! checks values and names the offending key relative to `[followers]`
//! (e.g. `density.components[1].sigma`).

use herd_core::InvalidKey;
use herd_core::error::{
    Short, require_coordinate, require_finite, require_length, require_non_negative, require_positive,
};
use serde::{Deserialize, Serialize};

use crate::laws::{LawRegistry, check_law_name};

/// Upper limit on `count` (follower ids are stored as `u32`).
pub const MAX_FOLLOWERS: usize = 10_000_000;

/// How followers are placed at t = 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitKind {
    /// Uniform in the virtual rectangle Q̃, mapped to the world by the mesh maps.
    #[default]
    RandomInDomain,
    /// A near-square grid of cell centres in Q̃, mapped to the world.
    Grid,
    /// `positions = [[x, y], ...]`, world frame; exactly `count` of them.
    Explicit,
}

/// The map between a physical mesh and its virtual square.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TransformKind {
    /// Piecewise perspective (homography) maps, as in the paper.
    #[default]
    Perspective,
    /// Piecewise bilinear maps: continuous across rungs, inverse by Newton's method.
    Bilinear,
}

/// `density.kind`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DensityKind {
    /// φ ≡ 1.
    #[default]
    Uniform,
    /// φ(q) = Σ_k weight_k · N(q; mean_k, sigma_k² I) (normalised isotropic Gaussians).
    GaussianMixture,
}

/// One `density.components` entry (virtual-domain coordinates).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaussianComponentConfig {
    /// Mean `[u, v]` in the virtual rectangle, metres.
    #[serde(deserialize_with = "herd_core::exact::pair")]
    pub mean: [f64; 2],
    /// Standard deviation, metres (> 0).
    pub sigma: f64,
    /// Mixture weight (> 0); default 1.
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

/// `[followers.density]`: the virtual-domain density φ.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DensityConfig {
    /// `uniform` (default) or `gaussian-mixture`.
    #[serde(default)]
    pub kind: DensityKind,
    /// Components of a `gaussian-mixture`; must be empty for `uniform`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub components: Vec<GaussianComponentConfig>,
}

/// `[followers]`.
///
/// `Default` (also exactly what an empty table parses to):
/// `count = 20`, `init = "random-in-domain"`, `law = "tvd-d1"`, `gain = 2.0`,
/// `transform = "perspective"`, `max_speed_mps = 3.0`, `update_period_s = 0.005`,
/// uniform density, `sensing_range_m = 1.0`, `min_clearance_m = 0.05`, `barrier_rate = 20.0`,
/// `radius_m = 0`, `model = "point"`, [`UnicycleConfig::default`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FollowersConfig {
    /// Number of followers N (1..=10 000 000).
    #[serde(default = "FollowersConfig::default_count")]
    pub count: usize,
    /// Initial placement.
    #[serde(default)]
    pub init: InitKind,
    /// World-frame positions, required exactly when `init = "explicit"`.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "herd_core::exact::opt_pairs")]
    pub positions: Option<Vec<[f64; 2]>>,
    /// Coverage law: the name a [`crate::CoverageLaw`] is registered under in a
    /// [`crate::LawRegistry`]. The built-ins are `lloyd`, `tvd-d1` (default), `tvd-c` and
    /// `block-jacobi` (MATH.md §5.3).
    #[serde(default = "FollowersConfig::default_law")]
    pub law: String,
    /// Coverage gain K, 1/s (> 0).
    #[serde(default = "FollowersConfig::default_gain")]
    pub gain: f64,
    /// Mesh map.
    #[serde(default)]
    pub transform: TransformKind,
    /// World speed limit of every follower, m/s (> 0); default 3.0. `inf` (TOML's infinity)
    /// means no limit.
    #[serde(default = "FollowersConfig::default_max_speed")]
    pub max_speed_mps: f64,
    /// Zero-order-hold period between coverage updates, seconds (> 0). Used by the
    /// integration crate to decide when to call [`crate::Coverage::update`].
    #[serde(default = "FollowersConfig::default_update_period")]
    pub update_period_s: f64,
    /// Virtual-domain density.
    #[serde(default)]
    pub density: DensityConfig,
    /// Each follower senses the obstacles closer than this, metres (> 0); default 1.0. Its
    /// safety filter ([`crate::safety`]) sees only those.
    #[serde(default = "FollowersConfig::default_sensing_range")]
    pub sensing_range_m: f64,
    /// The clearance d_min the safety filter keeps from every obstacle, metres
    /// (0 ≤ d_min < `sensing_range_m`); default 0.05.
    #[serde(default = "FollowersConfig::default_min_clearance")]
    pub min_clearance_m: f64,
    /// The barrier rate α, 1/s (> 0); default 20: a follower at distance d approaches an
    /// obstacle at most at α (d − d_min). Needs α · dt ≤ 1 for every step dt
    /// ([`check_time_step`]).
    #[serde(default = "FollowersConfig::default_barrier_rate")]
    pub barrier_rate: f64,
    /// Every follower's body radius r, metres (finite, ≥ 0); default 0: point robots, as
    /// before the key existed. Initial placement keeps bodies apart (centre distance ≥ 2r),
    /// the obstacle filter keeps the centre `radius_m + min_clearance_m` from every obstacle,
    /// and the robot–robot filter (`[safety]`, [`crate::safety::pairs`]) adds r to every
    /// pair's distance. Not written when 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub radius_m: f64,
    /// The motion model: `point` (default: a single integrator with `max_speed_mps`) or
    /// `unicycle` (`[followers.unicycle]`, [`crate::Unicycle`]). Not written when `point`.
    #[serde(default, skip_serializing_if = "ModelKind::is_point")]
    pub model: ModelKind,
    /// The unicycle's parameters (used when `model = "unicycle"`). Not written when default.
    #[serde(default, skip_serializing_if = "UnicycleConfig::is_default")]
    pub unicycle: UnicycleConfig,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// `followers.model`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// ṗ = u, limited to `max_speed_mps` ([`crate::SingleIntegrator`]).
    #[default]
    Point,
    /// A differential-drive robot steered through a point ahead of it ([`crate::Unicycle`]).
    Unicycle,
}

impl ModelKind {
    fn is_point(&self) -> bool {
        *self == Self::Point
    }
}

/// `[followers.unicycle]`: a unicycle steered by its projection point p + l (cos θ, sin θ).
///
/// `Default` (GRITSbot-like): `projection_distance_m = 0.05`, `max_linear_mps = 0.2`,
/// `max_angular_radps = 3.6`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnicycleConfig {
    /// l, the distance of the steered point ahead of the centre, metres (finite, > 0).
    #[serde(default = "UnicycleConfig::default_projection_distance")]
    pub projection_distance_m: f64,
    /// |v| limit, m/s (finite, > 0).
    #[serde(default = "UnicycleConfig::default_max_linear")]
    pub max_linear_mps: f64,
    /// |ω| limit, rad/s (finite, > 0).
    #[serde(default = "UnicycleConfig::default_max_angular")]
    pub max_angular_radps: f64,
}

impl UnicycleConfig {
    /// Default l, m.
    pub const DEFAULT_PROJECTION_DISTANCE_M: f64 = 0.05;
    /// Default linear speed limit, m/s.
    pub const DEFAULT_MAX_LINEAR_MPS: f64 = 0.2;
    /// Default angular speed limit, rad/s.
    pub const DEFAULT_MAX_ANGULAR_RADPS: f64 = 3.6;

    fn default_projection_distance() -> f64 {
        Self::DEFAULT_PROJECTION_DISTANCE_M
    }
    fn default_max_linear() -> f64 {
        Self::DEFAULT_MAX_LINEAR_MPS
    }
    fn default_max_angular() -> f64 {
        Self::DEFAULT_MAX_ANGULAR_RADPS
    }
    fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks every value; keys relative to `[followers]` (`unicycle.max_linear_mps`, …).
    pub fn validate(&self) -> Result<(), InvalidKey> {
        require_length("unicycle.projection_distance_m", self.projection_distance_m)?;
        require_positive("unicycle.max_linear_mps", self.max_linear_mps)?;
        require_positive("unicycle.max_angular_radps", self.max_angular_radps)
    }
}

impl Default for UnicycleConfig {
    fn default() -> Self {
        Self {
            projection_distance_m: Self::DEFAULT_PROJECTION_DISTANCE_M,
            max_linear_mps: Self::DEFAULT_MAX_LINEAR_MPS,
            max_angular_radps: Self::DEFAULT_MAX_ANGULAR_RADPS,
        }
    }
}

/// Checks that the safety filter's guarantee holds for steps of `dt_s`: `barrier_rate · dt_s
/// ≤ 1` (MATH.md, followers' safety filter). [`crate::Coverage::advance`] refuses longer
/// steps; an integration crate calls this once at start-up with its time step. The key is
/// relative to `[followers]`.
pub fn check_time_step(cfg: &FollowersConfig, dt_s: f64) -> Result<(), InvalidKey> {
    let product = cfg.barrier_rate * dt_s;
    if product <= 1.0 {
        return Ok(());
    }
    Err(InvalidKey::new(
        "barrier_rate",
        format!(
            "barrier_rate · dt = {} 1/s · {} s = {} must be <= 1 for the followers' safety filter; \
             lower barrier_rate to at most {} or shorten the time step",
            Short(cfg.barrier_rate),
            Short(dt_s),
            Short(product),
            Short(1.0 / dt_s)
        ),
    ))
}

impl FollowersConfig {
    /// Default follower count (the paper's figure caption).
    pub const DEFAULT_COUNT: usize = 20;
    /// Default gain K, 1/s.
    pub const DEFAULT_GAIN: f64 = 2.0;
    /// Default speed limit used by `Default`, m/s.
    pub const DEFAULT_MAX_SPEED_MPS: f64 = 3.0;
    /// Default ZOH period, s.
    pub const DEFAULT_UPDATE_PERIOD_S: f64 = 0.005;

    /// Default coverage law.
    pub const DEFAULT_LAW: &'static str = "tvd-d1";
    /// Default sensing range of a follower, m.
    pub const DEFAULT_SENSING_RANGE_M: f64 = 1.0;
    /// Default clearance kept by the safety filter, m.
    pub const DEFAULT_MIN_CLEARANCE_M: f64 = 0.05;
    /// Default barrier rate α, 1/s.
    pub const DEFAULT_BARRIER_RATE: f64 = 20.0;

    fn default_count() -> usize {
        Self::DEFAULT_COUNT
    }
    fn default_law() -> String {
        Self::DEFAULT_LAW.to_owned()
    }
    fn default_gain() -> f64 {
        Self::DEFAULT_GAIN
    }
    fn default_max_speed() -> f64 {
        Self::DEFAULT_MAX_SPEED_MPS
    }

    fn default_update_period() -> f64 {
        Self::DEFAULT_UPDATE_PERIOD_S
    }
    fn default_sensing_range() -> f64 {
        Self::DEFAULT_SENSING_RANGE_M
    }
    fn default_min_clearance() -> f64 {
        Self::DEFAULT_MIN_CLEARANCE_M
    }
    fn default_barrier_rate() -> f64 {
        Self::DEFAULT_BARRIER_RATE
    }

    /// Checks every value, and that `law` names a built-in law; key paths are relative to
    /// `[followers]`. A caller with laws of its own uses [`Self::validate_with`].
    pub fn validate(&self) -> Result<(), InvalidKey> {
        self.validate_parameters()?;
        check_law_name(&self.law, LawRegistry::BUILT_IN)
    }

    /// Like [`Self::validate`], with `law` checked against `registry`.
    pub fn validate_with(&self, registry: &LawRegistry) -> Result<(), InvalidKey> {
        self.validate_parameters()?;
        registry.check(&self.law)
    }

    /// Checks every value except the law's name (for callers that resolve it themselves).
    pub fn validate_parameters(&self) -> Result<(), InvalidKey> {
        if self.count == 0 || self.count > MAX_FOLLOWERS {
            return Err(InvalidKey::new("count", format!("must be in 1..={MAX_FOLLOWERS}, got {}", self.count)));
        }
        match (self.init, &self.positions) {
            (InitKind::Explicit, None) => {
                return Err(InvalidKey::new("positions", "missing: init = \"explicit\" needs it"));
            }
            (InitKind::Explicit, Some(pts)) => {
                if pts.len() != self.count {
                    return Err(InvalidKey::new(
                        "positions",
                        format!("{} positions given, but count = {}", pts.len(), self.count),
                    ));
                }
                for (i, p) in pts.iter().enumerate() {
                    require_finite(&format!("positions[{i}][0]"), p[0])?;
                    require_finite(&format!("positions[{i}][1]"), p[1])?;
                }
            }
            (other, Some(_)) => {
                let name = match other {
                    InitKind::Grid => "grid",
                    _ => "random-in-domain",
                };
                return Err(InvalidKey::new(
                    "positions",
                    format!("not used by init = \"{name}\" (only init = \"explicit\" takes positions)"),
                ));
            }
            (_, None) => {}
        }
        require_positive("gain", self.gain)?;
        if self.max_speed_mps.is_nan() || self.max_speed_mps <= 0.0 {
            return Err(InvalidKey::new(
                "max_speed_mps",
                format!("must be > 0 (or inf for no limit), got {}", Short(self.max_speed_mps)),
            ));
        }
        require_positive("update_period_s", self.update_period_s)?;
        require_length("sensing_range_m", self.sensing_range_m)?;
        require_non_negative("min_clearance_m", self.min_clearance_m)?;
        if self.min_clearance_m >= self.sensing_range_m {
            return Err(InvalidKey::new(
                "min_clearance_m",
                format!(
                    "must be below sensing_range_m = {} m (a follower must sense an obstacle before it is that close), \
                     got {} m",
                    Short(self.sensing_range_m),
                    Short(self.min_clearance_m)
                ),
            ));
        }
        require_positive("barrier_rate", self.barrier_rate)?;
        require_non_negative("radius_m", self.radius_m)?;
        require_coordinate("radius_m", self.radius_m)?;
        if self.radius_m + self.min_clearance_m >= self.sensing_range_m {
            return Err(InvalidKey::new(
                "radius_m",
                format!(
                    "radius_m + min_clearance_m = {} m must be below sensing_range_m = {} m (a follower must sense \
                     an obstacle before its body is that close), got radius_m = {} m",
                    Short(self.radius_m + self.min_clearance_m),
                    Short(self.sensing_range_m),
                    Short(self.radius_m)
                ),
            ));
        }
        self.unicycle.validate()?;
        match self.density.kind {
            DensityKind::Uniform => {
                if !self.density.components.is_empty() {
                    return Err(InvalidKey::new(
                        "density.components",
                        format!(
                            "{} components given, but kind = \"uniform\" takes none",
                            self.density.components.len()
                        ),
                    ));
                }
            }
            DensityKind::GaussianMixture => {
                if self.density.components.is_empty() {
                    return Err(InvalidKey::new(
                        "density.components",
                        "missing: kind = \"gaussian-mixture\" needs at least one component",
                    ));
                }
                for (i, c) in self.density.components.iter().enumerate() {
                    let at = format!("density.components[{i}]");
                    require_finite(&format!("{at}.mean[0]"), c.mean[0])?;
                    require_finite(&format!("{at}.mean[1]"), c.mean[1])?;
                    require_positive(&format!("{at}.sigma"), c.sigma)?;
                    require_positive(&format!("{at}.weight"), c.weight)?;
                }
            }
        }
        Ok(())
    }
}

impl Default for FollowersConfig {
    fn default() -> Self {
        Self {
            count: Self::DEFAULT_COUNT,
            init: InitKind::RandomInDomain,
            positions: None,
            law: Self::DEFAULT_LAW.to_owned(),
            gain: Self::DEFAULT_GAIN,
            transform: TransformKind::Perspective,
            max_speed_mps: Self::DEFAULT_MAX_SPEED_MPS,
            update_period_s: Self::DEFAULT_UPDATE_PERIOD_S,
            density: DensityConfig::default(),
            sensing_range_m: Self::DEFAULT_SENSING_RANGE_M,
            min_clearance_m: Self::DEFAULT_MIN_CLEARANCE_M,
            barrier_rate: Self::DEFAULT_BARRIER_RATE,
            radius_m: 0.0,
            model: ModelKind::Point,
            unicycle: UnicycleConfig::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_table_parses_to_defaults() {
        let cfg: FollowersConfig = toml::from_str("").unwrap();
        assert_eq!(cfg, FollowersConfig::default());
        assert!(cfg.validate().is_ok());
        assert_eq!(cfg.max_speed_mps, 3.0);
        assert_eq!((cfg.sensing_range_m, cfg.min_clearance_m, cfg.barrier_rate), (1.0, 0.05, 20.0));
        let unlimited: FollowersConfig = toml::from_str("max_speed_mps = inf").unwrap();
        assert!(unlimited.validate().is_ok() && unlimited.max_speed_mps.is_infinite());
        let text = toml::to_string(&unlimited).unwrap();
        assert_eq!(toml::from_str::<FollowersConfig>(&text).unwrap(), unlimited);
    }

    #[test]
    fn full_table_round_trips() {
        let text = r#"
            count = 3
            init = "explicit"
            positions = [[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]]
            law = "tvd-c"
            gain = 1.5
            transform = "bilinear"
            max_speed_mps = 2.0
            update_period_s = 0.01
            sensing_range_m = 0.8
            min_clearance_m = 0.1
            barrier_rate = 5.0
            [density]
            kind = "gaussian-mixture"
            components = [{ mean = [1.0, 0.5], sigma = 0.3, weight = 2.0 }, { mean = [3.0, 0.5], sigma = 0.4 }]
        "#;
        let cfg: FollowersConfig = toml::from_str(text).unwrap();
        cfg.validate().unwrap();
        assert_eq!(cfg.law, "tvd-c");
        assert_eq!(cfg.transform, TransformKind::Bilinear);
        assert_eq!(cfg.density.components[1].weight, 1.0);
        assert_eq!((cfg.sensing_range_m, cfg.min_clearance_m, cfg.barrier_rate), (0.8, 0.1, 5.0));
        let back: FollowersConfig = toml::from_str(&toml::to_string(&cfg).unwrap()).unwrap();
        assert_eq!(back, cfg);
    }

    #[test]
    fn the_time_step_must_keep_barrier_rate_times_dt_at_most_one() {
        let cfg = FollowersConfig::default();
        assert!(check_time_step(&cfg, 0.001).is_ok());
        assert!(check_time_step(&cfg, 0.05).is_ok());
        let e = check_time_step(&cfg, 0.051).unwrap_err();
        assert_eq!(e.key, "barrier_rate");
        assert_eq!(
            e.message,
            "barrier_rate · dt = 20 1/s · 0.051 s = 1.02 must be <= 1 for the followers' safety filter; lower \
             barrier_rate to at most 19.6078 or shorten the time step"
        );
        assert!(check_time_step(&cfg, f64::NAN).is_err());
    }

    #[test]
    fn unknown_keys_are_rejected() {
        assert!(toml::from_str::<FollowersConfig>("cuont = 3").is_err());
        assert!(toml::from_str::<FollowersConfig>("[density]\nkind = \"uniform\"\nsigma = 1").is_err());
    }

    #[test]
    fn an_unknown_law_is_named_with_the_registered_ones() {
        let cfg: FollowersConfig = toml::from_str("law = \"magic\"").unwrap();
        let e = cfg.validate().unwrap_err();
        assert_eq!(e.key, "law");
        assert_eq!(e.message, "unknown coverage law \"magic\"; registered laws: lloyd, tvd-d1, tvd-c, block-jacobi");
        assert!(cfg.validate_parameters().is_ok());
        let mut registry = LawRegistry::default();
        registry.register("magic", |c: &FollowersConfig| {
            LawRegistry::default().build(&FollowersConfig { law: "lloyd".into(), ..c.clone() })
        });
        assert!(cfg.validate_with(&registry).is_ok());
        assert!(cfg.validate_with(&LawRegistry::empty()).is_err());
    }

    #[test]
    fn validation_names_the_offending_key() {
        let mut cfg = FollowersConfig {
            density: DensityConfig {
                kind: DensityKind::GaussianMixture,
                components: vec![
                    GaussianComponentConfig { mean: [1.0, 0.5], sigma: 0.3, weight: 1.0 },
                    GaussianComponentConfig { mean: [2.0, 0.5], sigma: -0.1, weight: 1.0 },
                ],
            },
            ..FollowersConfig::default()
        };
        let e = cfg.validate().unwrap_err();
        assert_eq!(e.key, "density.components[1].sigma");
        assert!(e.message.contains("-0.1"), "{e}");
        cfg.density = DensityConfig::default();
        cfg.init = InitKind::Explicit;
        assert_eq!(cfg.validate().unwrap_err().key, "positions");
        cfg.positions = Some(vec![[0.0, 0.0]; 3]);
        let e = cfg.validate().unwrap_err();
        assert!(e.message.contains("3 positions given, but count = 20"), "{e}");
        cfg.init = InitKind::Grid;
        assert_eq!(cfg.validate().unwrap_err().key, "positions");
        cfg.positions = None;
        cfg.gain = 0.0;
        assert_eq!(cfg.validate().unwrap_err().key, "gain");
        cfg.gain = 2.0;
        cfg.count = 0;
        assert_eq!(cfg.validate().unwrap_err().key, "count");
        cfg.count = 5;
        cfg.max_speed_mps = f64::NAN;
        assert_eq!(cfg.validate().unwrap_err().key, "max_speed_mps");
        cfg.max_speed_mps = -1.0;
        assert_eq!(cfg.validate().unwrap_err().key, "max_speed_mps");
        cfg.max_speed_mps = f64::INFINITY;
        cfg.update_period_s = -1.0;
        assert_eq!(cfg.validate().unwrap_err().key, "update_period_s");
        cfg.update_period_s = 0.005;
        for (sensing, clearance, rate, key, text) in [
            (0.0, 0.0, 20.0, "sensing_range_m", "must be > 0, got 0"),
            (f64::INFINITY, 0.0, 20.0, "sensing_range_m", "must be a finite number"),
            (1.0, -0.1, 20.0, "min_clearance_m", "must be >= 0, got -0.1"),
            (1.0, 1.0, 20.0, "min_clearance_m", "must be below sensing_range_m = 1 m"),
            (1.0, 0.05, 0.0, "barrier_rate", "must be > 0, got 0"),
            (1.0, 0.05, f64::NAN, "barrier_rate", "must be a finite number"),
        ] {
            let bad = FollowersConfig {
                sensing_range_m: sensing,
                min_clearance_m: clearance,
                barrier_rate: rate,
                ..cfg.clone()
            };
            let e = bad.validate().unwrap_err();
            assert_eq!(e.key, key);
            assert!(e.message.contains(text), "{e}");
        }
        assert!(FollowersConfig { min_clearance_m: 0.0, ..cfg.clone() }.validate().is_ok());
        cfg.density.components.push(GaussianComponentConfig { mean: [0.0, 0.0], sigma: 1.0, weight: 1.0 });
        assert_eq!(cfg.validate().unwrap_err().key, "density.components");
    }
}
