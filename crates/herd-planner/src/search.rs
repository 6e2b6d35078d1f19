//! Dijkstra and A* on the 8-connected occupancy grid: one search ([`shortest_path`]) and one
//! planner type ([`GridSearchPlanner`]), registered as `dijkstra` ([`Heuristic::Zero`]) and
//! `a-star` ([`Heuristic::Octile`]).
//!
//! Step costs are integers: an orthogonal step costs [`ORTHOGONAL_STEP`] units and a
//! diagonal one [`DIAGONAL_STEP`] = round(√2·10⁶) units, one unit being `resolution/10⁶`
//! (so the metric cost is Euclidean to a relative 2·10⁻⁷). Integer sums are exact, so
//! Dijkstra and A* return the very same cost. The A* heuristic is the octile distance in the
//! same units — the exact cost on an empty grid — hence admissible and consistent, and A*
//! is optimal with a closed set.
//!
//! The search is written here (flat arrays and a binary heap, no hashing) rather than taken
//! from `pathfinding`, because a 10⁶-cell grid is the case that matters and flat arrays are
//! several times faster there; it is checked against brute-force Floyd–Warshall in the tests.

use crate::config::PlannerConfig;
use crate::grid::{self, Cell, OccupancyGrid};
use herd_core::{GridError, PathPlanner, PlanError, PlanningProblem, Vec2};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Cost of an orthogonal step, in units of `resolution/10⁶`.
pub const ORTHOGONAL_STEP: u64 = 1_000_000;
/// Cost of a diagonal step: round(√2·10⁶) units.
pub const DIAGONAL_STEP: u64 = 1_414_214;

/// Lower bound on the remaining cost used to order the search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Heuristic {
    /// No heuristic: Dijkstra.
    Zero,
    /// Octile distance: A*.
    Octile,
}

impl Heuristic {
    /// The `planner.kind` of the grid search with this heuristic: `dijkstra` or `a-star`.
    pub fn kind(self) -> &'static str {
        match self {
            Heuristic::Zero => GridSearchPlanner::DIJKSTRA,
            Heuristic::Octile => GridSearchPlanner::A_STAR,
        }
    }
}

/// The exact cost between two cells on an empty 8-connected grid, in step units.
pub fn octile_units(a: Cell, b: Cell) -> u64 {
    let dx = a.ix.abs_diff(b.ix) as u64;
    let dy = a.iy.abs_diff(b.iy) as u64;
    let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
    DIAGONAL_STEP * lo + ORTHOGONAL_STEP * (hi - lo)
}

/// A shortest grid path: its cells from start to goal (both included) and its cost.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GridPath {
    /// Cells from start to goal.
    pub cells: Vec<Cell>,
    /// Total cost in step units (see [`ORTHOGONAL_STEP`]).
    pub cost_units: u64,
    /// Cells taken off the queue (a measure of the work done).
    pub expanded: usize,
}

impl GridPath {
    /// Cost in metres for cells of `resolution_m`.
    pub fn cost_m(&self, resolution_m: f64) -> f64 {
        self.cost_units as f64 * resolution_m / ORTHOGONAL_STEP as f64
    }
}

/// Dijkstra from `start` to `goal`; `None` when either is blocked or no path exists.
pub fn dijkstra(grid: &OccupancyGrid, start: Cell, goal: Cell) -> Option<GridPath> {
    shortest_path(grid, start, goal, Heuristic::Zero)
}

/// A* with the octile heuristic; same cost as [`dijkstra`].
pub fn astar(grid: &OccupancyGrid, start: Cell, goal: Cell) -> Option<GridPath> {
    shortest_path(grid, start, goal, Heuristic::Octile)
}

/// Best-first search with the given heuristic (ties broken towards larger cost-so-far).
pub fn shortest_path(grid: &OccupancyGrid, start: Cell, goal: Cell, heuristic: Heuristic) -> Option<GridPath> {
    if !grid.is_free(start) || !grid.is_free(goal) {
        return None;
    }
    let n = grid.len();
    let h = |c: Cell| match heuristic {
        Heuristic::Zero => 0,
        Heuristic::Octile => octile_units(c, goal),
    };
    let mut cost = vec![u64::MAX; n];
    let mut parent = vec![usize::MAX; n];
    let mut closed = vec![false; n];
    let (s, t) = (grid.index(start), grid.index(goal));
    cost[s] = 0;
    // Min-heap on (f, −g, index).
    let mut heap = BinaryHeap::new();
    heap.push(Reverse((h(start), u64::MAX, s)));
    let mut expanded = 0;
    while let Some(Reverse((_, neg_g, i))) = heap.pop() {
        let g = u64::MAX - neg_g;
        if closed[i] || g > cost[i] {
            continue;
        }
        closed[i] = true;
        expanded += 1;
        if i == t {
            let mut cells = vec![goal];
            let mut j = t;
            while j != s {
                j = parent[j];
                cells.push(grid.cell(j));
            }
            cells.reverse();
            return Some(GridPath { cells, cost_units: g, expanded });
        }
        let c = grid.cell(i);
        for (nb, diagonal) in grid.free_neighbors(c) {
            let k = grid.index(nb);
            if closed[k] {
                continue;
            }
            let ng = g + if diagonal { DIAGONAL_STEP } else { ORTHOGONAL_STEP };
            if ng < cost[k] {
                cost[k] = ng;
                parent[k] = i;
                heap.push(Reverse((ng + h(nb), u64::MAX - ng, k)));
            }
        }
    }
    None
}

/// The grid part of every grid planner: checks, rasterisation, connection of the ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct GridParams {
    pub resolution_m: f64,
    pub margin_m: f64,
}

impl GridParams {
    pub(crate) fn from_config(cfg: &PlannerConfig) -> Result<Self, PlanError> {
        cfg.validate_parameters().map_err(crate::config_error)?;
        Ok(Self { resolution_m: cfg.resolution_m, margin_m: cfg.margin_m })
    }

    /// Checks the ends, rasterises, and finds the start and goal cells.
    pub(crate) fn prepare(&self, problem: &PlanningProblem<'_>) -> Result<(OccupancyGrid, Cell, Cell), PlanError> {
        let c = problem.clearance_m;
        if !(c.is_finite() && c >= 0.0) {
            return Err(PlanError::Grid(GridError::BadInflation { clearance_m: c, margin_m: self.margin_m }));
        }
        grid::check_endpoints(problem.world, problem.start, problem.goal, c)?;
        let grid = OccupancyGrid::rasterize(problem.world, c, self.margin_m, self.resolution_m)?;
        let (s, t) = grid::connect_ends(&grid, problem.world, problem.start, problem.goal, c)?;
        Ok((grid, s, t))
    }

    pub(crate) fn unreachable(&self, problem: &PlanningProblem<'_>) -> PlanError {
        grid::unreachable(
            problem.world,
            problem.start,
            problem.goal,
            problem.clearance_m,
            self.margin_m,
            self.resolution_m,
        )
    }
}

/// `start`, the cell centres, `goal`, without consecutive duplicates.
pub(crate) fn polyline(start: Vec2, grid: &OccupancyGrid, cells: &[Cell], goal: Vec2) -> Vec<Vec2> {
    let mut out: Vec<Vec2> = Vec::with_capacity(cells.len() + 2);
    for p in std::iter::once(start).chain(cells.iter().map(|c| grid.center(*c))).chain(std::iter::once(goal)) {
        if out.last().is_none_or(|q| (p - q).norm() > 1e-9) {
            out.push(p);
        }
    }
    // The goal, not its cell centre, must be last (a centre closer than 1e-9 was dropped).
    if let Some(last) = out.last_mut() {
        *last = goal;
    }
    out
}

/// `kind = "dijkstra"` and `kind = "a-star"`: the shortest 8-connected grid path, found by
/// [`shortest_path`] with the planner's [`Heuristic`]. Both heuristics give paths of the same
/// cost; the octile one expands fewer cells.
#[derive(Clone, Debug, PartialEq)]
pub struct GridSearchPlanner {
    params: GridParams,
    heuristic: Heuristic,
}

impl GridSearchPlanner {
    /// The registered name of the search without heuristic.
    pub const DIJKSTRA: &'static str = "dijkstra";
    /// The registered name of the search with the octile heuristic.
    pub const A_STAR: &'static str = "a-star";

    /// Built from `[planner]` (`resolution_m`, `margin_m`; `kind` is not read).
    pub fn from_config(cfg: &PlannerConfig, heuristic: Heuristic) -> Result<Self, PlanError> {
        Ok(Self { params: GridParams::from_config(cfg)?, heuristic })
    }

    /// The heuristic that orders the search.
    pub fn heuristic(&self) -> Heuristic {
        self.heuristic
    }
}

impl PathPlanner for GridSearchPlanner {
    fn kind(&self) -> &str {
        self.heuristic.kind()
    }

    fn plan(&self, problem: &PlanningProblem<'_>) -> Result<Vec<Vec2>, PlanError> {
        let (grid, s, t) = self.params.prepare(problem)?;
        let path = shortest_path(&grid, s, t, self.heuristic).ok_or_else(|| self.params.unreachable(problem))?;
        Ok(polyline(problem.start, &grid, &path.cells, problem.goal))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn grid_from(nx: usize, ny: usize, blocked: Vec<bool>) -> OccupancyGrid {
        OccupancyGrid::from_mask(Vec2::zeros(), 1.0, nx, ny, blocked).unwrap()
    }

    /// All-pairs shortest costs by Floyd–Warshall over the same 8-connected graph.
    fn floyd_warshall(g: &OccupancyGrid) -> Vec<Vec<u64>> {
        let n = g.len();
        let mut d = vec![vec![u64::MAX; n]; n];
        for i in 0..n {
            if !g.is_free_index(i) {
                continue;
            }
            d[i][i] = 0;
            let c = g.cell(i);
            for j in 0..n {
                let o = g.cell(j);
                let (dx, dy) = (c.ix.abs_diff(o.ix), c.iy.abs_diff(o.iy));
                if g.is_free_index(j) && dx <= 1 && dy <= 1 && i != j {
                    d[i][j] = if dx + dy == 2 { DIAGONAL_STEP } else { ORTHOGONAL_STEP };
                }
            }
        }
        for k in 0..n {
            for i in 0..n {
                if d[i][k] == u64::MAX {
                    continue;
                }
                for j in 0..n {
                    if d[k][j] != u64::MAX && d[i][k] + d[k][j] < d[i][j] {
                        d[i][j] = d[i][k] + d[k][j];
                    }
                }
            }
        }
        d
    }

    /// The path is a chain of free 8-neighbours from start to goal whose step costs sum to
    /// the reported cost.
    fn assert_valid(g: &OccupancyGrid, p: &GridPath, s: Cell, t: Cell) {
        assert_eq!(p.cells.first(), Some(&s));
        assert_eq!(p.cells.last(), Some(&t));
        let mut sum = 0;
        for w in p.cells.windows(2) {
            assert!(g.is_free(w[0]) && g.is_free(w[1]));
            let (dx, dy) = (w[0].ix.abs_diff(w[1].ix), w[0].iy.abs_diff(w[1].iy));
            assert!(dx <= 1 && dy <= 1 && dx + dy > 0, "{w:?}");
            sum += if dx + dy == 2 { DIAGONAL_STEP } else { ORTHOGONAL_STEP };
        }
        assert_eq!(sum, p.cost_units);
    }

    fn random_grid(nx: usize, ny: usize, density: f64) -> impl Strategy<Value = OccupancyGrid> {
        proptest::collection::vec(proptest::bool::weighted(density), nx * ny).prop_map(move |b| grid_from(nx, ny, b))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn dijkstra_cost_equals_brute_force_shortest_path(g in random_grid(6, 5, 0.3), s in 0usize..30, t in 0usize..30) {
            let d = floyd_warshall(&g);
            let (sc, tc) = (g.cell(s), g.cell(t));
            match dijkstra(&g, sc, tc) {
                Some(p) => {
                    assert_valid(&g, &p, sc, tc);
                    prop_assert_eq!(p.cost_units, d[s][t]);
                }
                None => prop_assert_eq!(d[s][t], u64::MAX),
            }
        }

        #[test]
        fn astar_cost_equals_dijkstra(g in random_grid(40, 30, 0.3), s in 0usize..1200, t in 0usize..1200) {
            let (sc, tc) = (g.cell(s), g.cell(t));
            let a = astar(&g, sc, tc);
            let d = dijkstra(&g, sc, tc);
            prop_assert_eq!(a.as_ref().map(|p| p.cost_units), d.as_ref().map(|p| p.cost_units));
            if let (Some(a), Some(d)) = (a, d) {
                assert_valid(&g, &a, sc, tc);
                prop_assert!(a.expanded <= d.expanded);
            }
        }
    }

    #[test]
    fn octile_heuristic_is_the_empty_grid_cost() {
        let g = grid_from(9, 7, vec![false; 63]);
        for t in 0..63 {
            let (s, tc) = (Cell::new(4, 3), g.cell(t));
            assert_eq!(dijkstra(&g, s, tc).unwrap().cost_units, octile_units(s, tc));
        }
        let p = astar(&g, Cell::new(0, 0), Cell::new(8, 0)).unwrap();
        assert_eq!(p.cost_m(0.5), 4.0);
    }

    #[test]
    fn blocked_ends_and_walls_give_no_path() {
        let mut b = vec![false; 25];
        for iy in 0..5 {
            b[iy * 5 + 2] = true;
        }
        let g = grid_from(5, 5, b);
        assert!(dijkstra(&g, Cell::new(0, 0), Cell::new(4, 4)).is_none());
        assert!(astar(&g, Cell::new(0, 0), Cell::new(4, 4)).is_none());
        assert!(astar(&g, Cell::new(2, 0), Cell::new(0, 0)).is_none());
        assert!(astar(&g, Cell::new(9, 0), Cell::new(0, 0)).is_none());
        assert_eq!(astar(&g, Cell::new(0, 0), Cell::new(0, 0)).unwrap().cells, vec![Cell::new(0, 0)]);
    }
}
