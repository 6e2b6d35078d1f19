//! The planner registry: `planner.kind` → constructor.
//!
//! [`PlannerRegistry::builtin`] holds the planners of this crate; a caller adds its own with
//! [`PlannerRegistry::register`] and plans with [`crate::plan_reference_in`]:
//!
//! ```
//! use herd_core::{PathPlanner, PlanError, PlanningProblem, Vec2};
//! use herd_planner::{PlannerConfig, PlannerRegistry};
//!
//! /// A planner that goes straight to the goal (fine in an empty world).
//! #[derive(Debug)]
//! struct Straight;
//!
//! impl PathPlanner for Straight {
//!     fn kind(&self) -> &str {
//!         "straight"
//!     }
//!     fn plan(&self, problem: &PlanningProblem<'_>) -> Result<Vec<Vec2>, PlanError> {
//!         Ok(vec![problem.start, problem.goal])
//!     }
//! }
//!
//! let mut registry = PlannerRegistry::builtin();
//! registry.register("straight", |_cfg: &PlannerConfig| Ok(Box::new(Straight)));
//! assert_eq!(registry.kinds(), ["potential-field", "dijkstra", "a-star", "rrt-star", "prm", "straight"]);
//!
//! let cfg = PlannerConfig { kind: "straight".into(), ..PlannerConfig::default() };
//! assert!(cfg.validate().is_err()); // not a built-in kind
//! cfg.validate_with(&registry).unwrap();
//! assert_eq!(registry.build(&cfg).unwrap().kind(), "straight");
//! ```

use crate::config::PlannerConfig;
use crate::config_error;
use crate::potential::PotentialFieldPlanner;
use crate::prm::PrmPlanner;
use crate::rrt::RrtStarPlanner;
use crate::search::{GridSearchPlanner, Heuristic};
use herd_core::{InvalidKey, PathPlanner, PlanError};
use std::fmt;
use std::sync::Arc;

/// Builds a planner from the `[planner]` table.
pub type PlannerConstructor = Arc<dyn Fn(&PlannerConfig) -> Result<Box<dyn PathPlanner>, PlanError> + Send + Sync>;

/// The planners that `planner.kind` can name, in registration order.
///
/// Cheap to clone (the constructors are shared). [`Default`] is [`PlannerRegistry::builtin`].
#[derive(Clone)]
pub struct PlannerRegistry {
    entries: Vec<(String, PlannerConstructor)>,
}

impl PlannerRegistry {
    /// A registry without any planner.
    pub fn empty() -> Self {
        Self { entries: Vec::new() }
    }

    /// The planners of this crate: `potential-field`, `dijkstra`, `a-star`, `rrt-star`, `prm`.
    pub fn builtin() -> Self {
        let mut r = Self::empty();
        r.register(PotentialFieldPlanner::KIND, |c| Ok(Box::new(PotentialFieldPlanner::from_config(c)?)));
        for heuristic in [Heuristic::Zero, Heuristic::Octile] {
            r.register(heuristic.kind(), move |c| Ok(Box::new(GridSearchPlanner::from_config(c, heuristic)?)));
        }
        r.register(RrtStarPlanner::KIND, |c| Ok(Box::new(RrtStarPlanner::from_config(c)?)));
        r.register(PrmPlanner::KIND, |c| Ok(Box::new(PrmPlanner::from_config(c)?)));
        r
    }

    /// Registers `constructor` under `kind`. A kind registered before keeps its place in
    /// [`PlannerRegistry::kinds`] and gets the new constructor.
    pub fn register(
        &mut self,
        kind: impl Into<String>,
        constructor: impl Fn(&PlannerConfig) -> Result<Box<dyn PathPlanner>, PlanError> + Send + Sync + 'static,
    ) -> &mut Self {
        let kind = kind.into();
        let constructor: PlannerConstructor = Arc::new(constructor);
        match self.entries.iter_mut().find(|(k, _)| *k == kind) {
            Some(entry) => entry.1 = constructor,
            None => self.entries.push((kind, constructor)),
        }
        self
    }

    /// The registered kinds, in registration order.
    pub fn kinds(&self) -> Vec<&str> {
        self.entries.iter().map(|(k, _)| k.as_str()).collect()
    }

    /// True when `kind` is registered.
    pub fn contains(&self, kind: &str) -> bool {
        self.entries.iter().any(|(k, _)| k == kind)
    }

    /// Fails unless `kind` is registered, with a message naming it and listing the
    /// registered kinds (key `kind`, relative to `[planner]`).
    pub fn check_kind(&self, kind: &str) -> Result<(), InvalidKey> {
        if self.contains(kind) {
            return Ok(());
        }
        Err(InvalidKey::new(
            "kind",
            format!("unknown planner kind {kind:?}; registered kinds: {}", self.kinds().join(", ")),
        ))
    }

    /// The planner named by `cfg.kind`, built from `cfg` (validated against this registry
    /// first).
    pub fn build(&self, cfg: &PlannerConfig) -> Result<Box<dyn PathPlanner>, PlanError> {
        cfg.validate_with(self).map_err(config_error)?;
        let (_, constructor) = self
            .entries
            .iter()
            .find(|(k, _)| *k == cfg.kind)
            .expect("validate_with checked that the kind is registered");
        constructor(cfg)
    }
}

impl Default for PlannerRegistry {
    /// [`PlannerRegistry::builtin`].
    fn default() -> Self {
        Self::builtin()
    }
}

impl fmt::Debug for PlannerRegistry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("PlannerRegistry").field("kinds", &self.kinds()).finish()
    }
}

/// The built-in planner named by `cfg.kind`, built from `cfg` (validated first).
pub fn planner_from_config(cfg: &PlannerConfig) -> Result<Box<dyn PathPlanner>, PlanError> {
    PlannerRegistry::builtin().build(cfg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registered_kind_builds_a_planner_of_that_kind() {
        let registry = PlannerRegistry::default();
        assert_eq!(registry.kinds(), vec!["potential-field", "dijkstra", "a-star", "rrt-star", "prm"]);
        for kind in registry.kinds() {
            let cfg = PlannerConfig { kind: kind.to_owned(), ..PlannerConfig::default() };
            assert_eq!(registry.build(&cfg).unwrap().kind(), kind);
            assert_eq!(planner_from_config(&cfg).unwrap().kind(), kind);
        }
    }

    #[test]
    fn unknown_kind_is_an_error_listing_the_kinds() {
        let cfg = PlannerConfig { kind: "rrt".into(), ..PlannerConfig::default() };
        let err = planner_from_config(&cfg).unwrap_err().to_string();
        assert!(
            err.contains("[planner]")
                && err.contains("key `kind`")
                && err.contains("a-star")
                && err.contains("\"rrt\""),
            "{err}"
        );
        assert!(PlannerRegistry::empty().build(&PlannerConfig::default()).is_err());
    }

    #[test]
    fn registering_a_known_kind_replaces_its_constructor_in_place() {
        let mut registry = PlannerRegistry::builtin();
        registry.register("dijkstra", |c| Ok(Box::new(GridSearchPlanner::from_config(c, Heuristic::Octile)?)));
        assert_eq!(registry.kinds(), PlannerRegistry::builtin().kinds());
        let cfg = PlannerConfig { kind: "dijkstra".into(), ..PlannerConfig::default() };
        assert_eq!(registry.build(&cfg).unwrap().kind(), "a-star");
        assert!(registry.contains("dijkstra") && !registry.contains("rrt"));
        assert_eq!(
            format!("{registry:?}"),
            r#"PlannerRegistry { kinds: ["potential-field", "dijkstra", "a-star", "rrt-star", "prm"] }"#
        );
    }
}
