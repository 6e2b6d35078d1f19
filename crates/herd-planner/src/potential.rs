//! `kind = "potential-field"`: the planner of the paper's simulation (Section 4).
//!
//! An attractive potential pulls towards the goal and obstacles within an influence radius
//! push away (see [`PotentialFieldConfig`] for `U`). The planner descends `U` on the
//! occupancy grid: from the current cell it steps to the free 8-neighbour with the steepest
//! descent `(U(n) − U(c)) / step length`, so it only ever moves through free cells, and `U`
//! strictly decreases along the descent.
//!
//! **Local minima.** When no neighbour is lower, the current cell is a local minimum. The
//! planner then escapes by *basin filling* (best-first planning, Barraquand & Latombe): a
//! search over free cells in increasing order of `U`, starting at the minimum, until it takes
//! a cell of lower potential than the minimum (or the goal, a sink) off its queue; the path
//! along the search tree joins the descent, and descent resumes there. If the search examines
//! more than `escape_budget_cells` cells without finding one, planning fails with
//! [`PlanError::LocalMinimum`]; if it runs out of cells, the goal is unreachable.
//!
//! **Termination.** Every descent step and every escape ends at a strictly lower potential,
//! so no cell is the current cell twice, and the run takes at most one step per grid cell.
//! Loops that an escape path makes through earlier cells are cut out of the result.

use crate::config::{PlannerConfig, PotentialFieldConfig};
use crate::grid::{Cell, OccupancyGrid};
use crate::search::{GridParams, polyline};
use herd_core::{PathPlanner, PlanError, PlanningProblem, Vec2, World};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// The potential-field planner.
#[derive(Clone, Debug, PartialEq)]
pub struct PotentialFieldPlanner {
    params: GridParams,
    field: PotentialFieldConfig,
}

/// What one potential-field run did, for tests and diagnostics.
#[derive(Clone, Debug, PartialEq)]
pub struct PotentialFieldRun {
    /// The polyline the planner returns: start, cell centres, goal.
    pub polyline: Vec<Vec2>,
    /// The grid cells of the path (after loop removal).
    pub cells: Vec<Cell>,
    /// Descent steps taken.
    pub descent_steps: usize,
    /// Local minima escaped by basin filling.
    pub escapes: usize,
    /// Cells examined by all escapes together.
    pub escape_cells: usize,
}

struct Field<'a> {
    world: &'a World,
    grid: &'a OccupancyGrid,
    goal: Vec2,
    goal_index: usize,
    clearance_m: f64,
    cfg: &'a PotentialFieldConfig,
    cache: HashMap<usize, f64>,
}

impl Field<'_> {
    fn potential(&mut self, index: usize) -> f64 {
        if index == self.goal_index {
            return f64::NEG_INFINITY;
        }
        if let Some(u) = self.cache.get(&index) {
            return *u;
        }
        let p = self.grid.center(self.grid.cell(index));
        let mut u = self.cfg.attractive_gain * (p - self.goal).norm();
        let rho = self.cfg.influence_m;
        if self.cfg.repulsive_gain > 0.0 && rho > 0.0 {
            let mut d = f64::INFINITY;
            self.world.for_each_within(p, self.clearance_m + rho, |c| d = d.min(c.distance));
            // Free cells keep more than the clearance; the floor only guards round-off.
            let e = (d - self.clearance_m).max(1e-9);
            if e < rho {
                let k = 1.0 / e - 1.0 / rho;
                u += 0.5 * self.cfg.repulsive_gain * k * k;
            }
        }
        self.cache.insert(index, u);
        u
    }
}

/// Orders f64 keys totally (for the min-heap of the basin-filling search).
fn order_key(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | (1 << 63) }
}

/// Cuts every loop out of a cell sequence (keeps the first visit, jumps past the last).
fn remove_loops(cells: &[Cell]) -> Vec<Cell> {
    let mut out: Vec<Cell> = Vec::with_capacity(cells.len());
    let mut at: HashMap<Cell, usize> = HashMap::with_capacity(cells.len());
    for &c in cells {
        if let Some(&k) = at.get(&c) {
            for removed in out.drain(k + 1..) {
                at.remove(&removed);
            }
        } else {
            at.insert(c, out.len());
            out.push(c);
        }
    }
    out
}

impl PotentialFieldPlanner {
    /// The registered name.
    pub const KIND: &'static str = "potential-field";

    /// Built from `[planner]` (`resolution_m`, `margin_m`, `[planner.potential_field]`).
    pub fn from_config(cfg: &PlannerConfig) -> Result<Self, PlanError> {
        Ok(Self { params: GridParams::from_config(cfg)?, field: cfg.potential_field.clone() })
    }

    /// Plans and reports what the descent did.
    pub fn run(&self, problem: &PlanningProblem<'_>) -> Result<PotentialFieldRun, PlanError> {
        let (grid, start, goal) = self.params.prepare(problem)?;
        let mut field = Field {
            world: problem.world,
            grid: &grid,
            goal: problem.goal,
            goal_index: grid.index(goal),
            clearance_m: problem.clearance_m,
            cfg: &self.field,
            cache: HashMap::new(),
        };
        let mut cells = vec![start];
        let mut current = start;
        let (mut descent_steps, mut escapes, mut escape_cells) = (0, 0, 0);
        let step_len = |diagonal: bool| if diagonal { std::f64::consts::SQRT_2 } else { 1.0 };
        let stuck = |c: Cell, steps: usize| {
            let p = grid.center(c);
            PlanError::LocalMinimum { x: p.x, y: p.y, steps }
        };
        while current != goal {
            if descent_steps + escapes > grid.len() {
                // Cannot happen (the potential strictly decreases); a guard against looping.
                return Err(stuck(current, descent_steps));
            }
            let u_here = field.potential(grid.index(current));
            let mut best: Option<(f64, Cell)> = None;
            for (nb, diagonal) in grid.free_neighbors(current) {
                let slope = (field.potential(grid.index(nb)) - u_here) / step_len(diagonal);
                if slope < 0.0 && best.is_none_or(|(s, _)| slope < s) {
                    best = Some((slope, nb));
                }
            }
            if let Some((_, nb)) = best {
                current = nb;
                cells.push(nb);
                descent_steps += 1;
                continue;
            }
            // A local minimum: fill its basin.
            if self.field.escape_budget_cells == 0 {
                return Err(stuck(current, 0));
            }
            let budget = self.field.escape_budget_cells;
            let from = grid.index(current);
            let mut parent: HashMap<usize, usize> = HashMap::new();
            parent.insert(from, from);
            let mut heap = BinaryHeap::new();
            heap.push(Reverse((order_key(u_here), from)));
            let mut examined = 0;
            let mut found = None;
            while let Some(Reverse((_, i))) = heap.pop() {
                if i != from && field.potential(i) < u_here {
                    found = Some(i);
                    break;
                }
                examined += 1;
                if examined > budget {
                    return Err(stuck(current, budget));
                }
                for (nb, _) in grid.free_neighbors(grid.cell(i)) {
                    let k = grid.index(nb);
                    if let std::collections::hash_map::Entry::Vacant(e) = parent.entry(k) {
                        e.insert(i);
                        heap.push(Reverse((order_key(field.potential(k)), k)));
                    }
                }
            }
            escape_cells += examined;
            let Some(lower) = found else { return Err(self.params.unreachable(problem)) };
            let mut chain = vec![lower];
            let mut j = lower;
            while let Some(&p) = parent.get(&j) {
                if p == j {
                    break;
                }
                chain.push(p);
                j = p;
            }
            chain.pop(); // `current`, already in the path
            cells.extend(chain.into_iter().rev().map(|i| grid.cell(i)));
            current = grid.cell(lower);
            escapes += 1;
        }
        let cells = remove_loops(&cells);
        Ok(PotentialFieldRun {
            polyline: polyline(problem.start, &grid, &cells, problem.goal),
            cells,
            descent_steps,
            escapes,
            escape_cells,
        })
    }
}

impl PathPlanner for PotentialFieldPlanner {
    fn kind(&self) -> &str {
        Self::KIND
    }

    fn plan(&self, problem: &PlanningProblem<'_>) -> Result<Vec<Vec2>, PlanError> {
        self.run(problem).map(|r| r.polyline)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{rect, v};
    use herd_core::{Aabb2, Unreachable};

    /// A U open towards the start, with the goal straight behind its closed end.
    fn u_trap() -> World {
        World::new(
            Aabb2::new(v(-4.0, -6.0), v(16.0, 6.0)),
            vec![rect(7.0, 0.0, 0.25, 3.0), rect(4.5, 2.75, 2.5, 0.25), rect(4.5, -2.75, 2.5, 0.25)],
        )
        .unwrap()
    }

    fn cfg(budget: usize) -> PlannerConfig {
        let mut c = PlannerConfig { resolution_m: 0.1, clearance_m: 0.3, ..PlannerConfig::default() };
        c.potential_field.escape_budget_cells = budget;
        c
    }

    fn problem(world: &World, start: Vec2, goal: Vec2) -> PlanningProblem<'_> {
        PlanningProblem { world, start, goal, clearance_m: 0.3 }
    }

    fn assert_grid_path_clear(world: &World, path: &[Vec2], clearance_m: f64) {
        for w in path.windows(2) {
            assert!(world.segment_is_clear(w[0], w[1], clearance_m), "segment {w:?}");
            assert!((w[1] - w[0]).norm() <= 0.1 * std::f64::consts::SQRT_2 + 1e-9, "not a grid step: {w:?}");
        }
    }

    #[test]
    fn potential_field_reaches_the_goal_in_an_open_field_by_pure_descent() {
        let world = World::new(Aabb2::new(v(0.0, 0.0), v(10.0, 10.0)), vec![]).unwrap();
        let planner = PotentialFieldPlanner::from_config(&cfg(0)).unwrap();
        let run = planner.run(&problem(&world, v(1.0, 1.0), v(9.0, 6.0))).unwrap();
        assert_eq!(run.escapes, 0);
        assert_eq!(run.polyline.first(), Some(&v(1.0, 1.0)));
        assert_eq!(run.polyline.last(), Some(&v(9.0, 6.0)));
        assert_grid_path_clear(&world, &run.polyline, 0.3);
        // Steepest descent of a cone on the 8-grid moves only E or NE here: max(Δix, Δiy) steps.
        assert_eq!(run.descent_steps, 80);
    }

    #[test]
    fn potential_field_reports_local_minimum_in_u_trap_without_escape() {
        let world = u_trap();
        let planner = PotentialFieldPlanner::from_config(&cfg(0)).unwrap();
        let err = planner.plan(&problem(&world, v(0.0, 0.0), v(10.0, 0.0))).unwrap_err();
        let PlanError::LocalMinimum { x, y, .. } = err else { panic!("{err:?}") };
        assert!((2.0..7.0).contains(&x) && y.abs() < 2.5, "stuck at ({x}, {y}), not inside the U");
        // A budget too small to fill the basin also stops, with the number of cells tried.
        let planner = PotentialFieldPlanner::from_config(&cfg(50)).unwrap();
        let err = planner.plan(&problem(&world, v(0.0, 0.0), v(10.0, 0.0))).unwrap_err();
        assert!(matches!(err, PlanError::LocalMinimum { steps: 50, .. }), "{err:?}");
    }

    #[test]
    fn potential_field_escapes_u_trap_by_basin_filling() {
        let world = u_trap();
        let planner = PotentialFieldPlanner::from_config(&cfg(1_000_000)).unwrap();
        let run = planner.run(&problem(&world, v(0.0, 0.0), v(10.0, 0.0))).unwrap();
        assert!(run.escapes >= 1);
        assert_eq!(run.polyline.last(), Some(&v(10.0, 0.0)));
        assert_grid_path_clear(&world, &run.polyline, 0.3);
        let mut seen = std::collections::HashSet::new();
        assert!(run.cells.iter().all(|c| seen.insert(*c)), "loops were not removed");
    }

    #[test]
    fn potential_field_in_a_closed_box_is_unreachable() {
        let mut obstacles = vec![rect(5.0, 3.0, 2.0, 0.2), rect(5.0, -3.0, 2.0, 0.2)];
        obstacles.push(rect(3.0, 0.0, 0.2, 3.2));
        obstacles.push(rect(7.0, 0.0, 0.2, 3.2));
        let world = World::new(Aabb2::new(v(-4.0, -6.0), v(16.0, 6.0)), obstacles).unwrap();
        let planner = PotentialFieldPlanner::from_config(&cfg(1_000_000)).unwrap();
        let err = planner.plan(&problem(&world, v(5.0, 0.0), v(10.0, 0.0))).unwrap_err();
        assert!(matches!(err, PlanError::Unreachable { cause: Unreachable::WalledOff, .. }), "{err:?}");
    }

    #[test]
    fn loops_are_cut() {
        let c = |i| Cell::new(i, 0);
        assert_eq!(remove_loops(&[c(0), c(1), c(2), c(1), c(3)]), vec![c(0), c(1), c(3)]);
        assert!(order_key(-1.0) < order_key(0.0) && order_key(0.0) < order_key(2.0));
        assert!(order_key(f64::NEG_INFINITY) < order_key(-1e300));
    }
}
