//! The names a scenario may use for pluggable parts, and what they build: [`Registries`].
//!
//! `Registries::default()` holds the built-ins. A caller registers its own planner or coverage
//! law under a new name, then loads scenarios ([`crate::load_scenario_with`]), builds
//! simulations ([`crate::SimulationBuilder::registries`]) and runs batches
//! ([`crate::BatchOptions::registries`]) with that value: `planner.kind = "<the name>"` or
//! `followers.law = "<the name>"` then selects it, in a scenario file or a sweep.

use herd_followers::LawRegistry;
use herd_planner::PlannerRegistry;

/// The registries a run resolves names with.
#[derive(Clone, Debug, Default)]
pub struct Registries {
    /// Path planners by `planner.kind`.
    pub planners: PlannerRegistry,
    /// Coverage laws by `followers.law`.
    pub laws: LawRegistry,
}
