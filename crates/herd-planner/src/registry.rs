//! The planner registry: `planner.kind` → constructor.
//!
//! Adding a planner is one `impl PathPlanner` with a `from_config(&PlannerConfig)`
//! constructor and ONE line in [`PLANNERS`].

use crate::config::PlannerConfig;
use crate::config_error;
use crate::potential::PotentialFieldPlanner;
use crate::search::{AStarPlanner, DijkstraPlanner};
use herd_core::{InvalidKey, PathPlanner, PlanError};

/// Builds a planner from the `[planner]` table.
pub type PlannerConstructor = fn(&PlannerConfig) -> Result<Box<dyn PathPlanner>, PlanError>;

/// The registry: `planner.kind` → constructor. One line per planner.
pub const PLANNERS: &[(&str, PlannerConstructor)] = &[
    (PotentialFieldPlanner::KIND, |c| Ok(Box::new(PotentialFieldPlanner::from_config(c)?))),
    (DijkstraPlanner::KIND, |c| Ok(Box::new(DijkstraPlanner::from_config(c)?))),
    (AStarPlanner::KIND, |c| Ok(Box::new(AStarPlanner::from_config(c)?))),
];

/// The registered `planner.kind` names, in registry order.
pub fn planner_kinds() -> Vec<&'static str> {
    PLANNERS.iter().map(|(k, _)| *k).collect()
}

/// The planner named by `cfg.kind`, built from `cfg` (validated first).
pub fn planner_from_config(cfg: &PlannerConfig) -> Result<Box<dyn PathPlanner>, PlanError> {
    cfg.validate().map_err(config_error)?;
    let (_, build) = PLANNERS
        .iter()
        .find(|(k, _)| *k == cfg.kind)
        .ok_or_else(|| config_error(InvalidKey::new("kind", format!("unknown planner kind {:?}", cfg.kind))))?;
    build(cfg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registered_kind_builds_a_planner_of_that_kind() {
        assert_eq!(planner_kinds(), vec!["potential-field", "dijkstra", "a-star"]);
        for kind in planner_kinds() {
            let cfg = PlannerConfig { kind: kind.to_owned(), ..PlannerConfig::default() };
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
    }
}
