//! The occupancy grid every planner searches, rasterised from the world's exact geometry.
//!
//! Cell `(ix, iy)` has its centre at `bounds.min + resolution·(ix + ½, iy + ½)`. A cell is
//! blocked when its centre lies outside the bounds or closer than the *inflation radius*
//!
//! `D = sqrt((clearance + margin)² + resolution²/2)`
//!
//! to an obstacle (exact distance, [`herd_core::Obstacle::distance`]). Why this radius: two
//! adjacent cell centres (8-connected) are at most `ℓ = √2·resolution` apart, and every point
//! within `c` of the segment between them lies within `sqrt(c² + ℓ²/4)` of one of its ends.
//! So when both ends keep `D` from every obstacle, the whole segment keeps
//! `clearance + margin`: every grid path is collision-free without testing its segments.

use herd_core::{Blocked, GridError, PathEnd, PlanError, Unreachable, Vec2, World};

/// The largest grid a planner will allocate (cells); a larger one is a [`PlanError::Grid`].
pub const MAX_GRID_CELLS: usize = 50_000_000;

/// A grid cell, by column and row.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Cell {
    /// Column, from `bounds.min.x`.
    pub ix: usize,
    /// Row, from `bounds.min.y`.
    pub iy: usize,
}

impl Cell {
    /// The cell at column `ix`, row `iy`.
    pub fn new(ix: usize, iy: usize) -> Self {
        Self { ix, iy }
    }
}

/// A boolean occupancy grid over the world's bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancyGrid {
    origin: Vec2,
    resolution_m: f64,
    nx: usize,
    ny: usize,
    inflation_m: f64,
    blocked: Vec<bool>,
}

/// The inflation radius `sqrt((clearance + margin)² + resolution²/2)` (see the module docs),
/// grown by one part in 10⁹ so that round-off cannot let a segment touch the clearance.
pub fn inflation_radius(clearance_m: f64, margin_m: f64, resolution_m: f64) -> f64 {
    let keep = clearance_m + margin_m;
    (keep * keep + 0.5 * resolution_m * resolution_m).sqrt() * (1.0 + 1e-9)
}

fn grid_size(extent: Vec2, resolution_m: f64) -> Result<(usize, usize), PlanError> {
    if !(resolution_m.is_finite() && resolution_m > 0.0) {
        return Err(PlanError::Grid(GridError::BadResolution { resolution_m }));
    }
    let nx = (extent.x / resolution_m - 1e-9).ceil().max(1.0);
    let ny = (extent.y / resolution_m - 1e-9).ceil().max(1.0);
    let cells = nx * ny;
    if !(cells.is_finite() && cells <= MAX_GRID_CELLS as f64) {
        return Err(PlanError::Grid(GridError::TooLarge {
            nx,
            ny,
            cells,
            extent_x_m: extent.x,
            extent_y_m: extent.y,
            resolution_m,
            max_cells: MAX_GRID_CELLS,
        }));
    }
    Ok((nx as usize, ny as usize))
}

impl OccupancyGrid {
    /// Rasterises `world` at `resolution_m`, blocking cells closer than
    /// [`inflation_radius`]`(clearance_m, margin_m, resolution_m)` to an obstacle.
    ///
    /// Only cells inside each obstacle's bounding box, grown by the inflation radius, are
    /// tested against that obstacle, with its exact distance.
    pub fn rasterize(world: &World, clearance_m: f64, margin_m: f64, resolution_m: f64) -> Result<Self, PlanError> {
        if !(clearance_m.is_finite() && clearance_m >= 0.0 && margin_m.is_finite() && margin_m >= 0.0) {
            return Err(PlanError::Grid(GridError::BadInflation { clearance_m, margin_m }));
        }
        let bounds = world.bounds();
        let (nx, ny) = grid_size(bounds.extents(), resolution_m)?;
        let inflation_m = inflation_radius(clearance_m, margin_m, resolution_m);
        let mut grid = Self { origin: bounds.min, resolution_m, nx, ny, inflation_m, blocked: vec![false; nx * ny] };
        // Cells whose centre falls outside the bounds (the last row or column, when the
        // extent is not a multiple of the resolution).
        for iy in 0..ny {
            for ix in 0..nx {
                if !bounds.contains(grid.center(Cell::new(ix, iy))) {
                    grid.blocked[iy * nx + ix] = true;
                }
            }
        }
        for obstacle in world.obstacles() {
            let window = obstacle.aabb().loosened(inflation_m);
            let Some((x0, x1)) = grid.index_range(window.min.x, window.max.x, 0) else { continue };
            let Some((y0, y1)) = grid.index_range(window.min.y, window.max.y, 1) else { continue };
            for iy in y0..=y1 {
                for ix in x0..=x1 {
                    let i = iy * nx + ix;
                    if !grid.blocked[i] && obstacle.distance(grid.center(Cell::new(ix, iy))) < inflation_m {
                        grid.blocked[i] = true;
                    }
                }
            }
        }
        Ok(grid)
    }

    /// A grid from an explicit mask (`blocked[iy·nx + ix]`), e.g. for benchmarks and tests.
    /// The inflation radius is reported as 0.
    pub fn from_mask(
        origin: Vec2,
        resolution_m: f64,
        nx: usize,
        ny: usize,
        blocked: Vec<bool>,
    ) -> Result<Self, PlanError> {
        if !(resolution_m.is_finite() && resolution_m > 0.0) {
            return Err(PlanError::Grid(GridError::BadResolution { resolution_m }));
        }
        if nx == 0 || ny == 0 || nx.checked_mul(ny) != Some(blocked.len()) || blocked.len() > MAX_GRID_CELLS {
            return Err(PlanError::Grid(GridError::MaskSize {
                nx,
                ny,
                needed: nx.saturating_mul(ny),
                entries: blocked.len(),
                max_cells: MAX_GRID_CELLS,
            }));
        }
        Ok(Self { origin, resolution_m, nx, ny, inflation_m: 0.0, blocked })
    }

    /// Cell indices along axis `axis` whose centres fall in `[lo, hi]`, clamped to the grid.
    fn index_range(&self, lo: f64, hi: f64, axis: usize) -> Option<(usize, usize)> {
        let (o, n) = if axis == 0 { (self.origin.x, self.nx) } else { (self.origin.y, self.ny) };
        let a = ((lo - o) / self.resolution_m - 0.5).ceil().max(0.0);
        let b = ((hi - o) / self.resolution_m - 0.5).floor().min(n as f64 - 1.0);
        (a <= b).then_some((a as usize, b as usize))
    }

    /// Columns.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Rows.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.blocked.len()
    }

    /// True for a grid without cells (never, for a rasterised grid).
    pub fn is_empty(&self) -> bool {
        self.blocked.is_empty()
    }

    /// Cell size, metres.
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// The inflation radius the grid was built with (0 for [`OccupancyGrid::from_mask`]).
    pub fn inflation_m(&self) -> f64 {
        self.inflation_m
    }

    /// Number of free cells.
    pub fn free_count(&self) -> usize {
        self.blocked.iter().filter(|b| !**b).count()
    }

    /// Flat index `iy·nx + ix`.
    #[inline]
    pub fn index(&self, cell: Cell) -> usize {
        cell.iy * self.nx + cell.ix
    }

    /// The cell of a flat index.
    #[inline]
    pub fn cell(&self, index: usize) -> Cell {
        Cell::new(index % self.nx, index / self.nx)
    }

    /// True when `cell` is inside the grid and free.
    #[inline]
    pub fn is_free(&self, cell: Cell) -> bool {
        cell.ix < self.nx && cell.iy < self.ny && !self.blocked[cell.iy * self.nx + cell.ix]
    }

    /// Free flag by flat index (false out of range).
    #[inline]
    pub fn is_free_index(&self, index: usize) -> bool {
        self.blocked.get(index).is_some_and(|b| !*b)
    }

    /// World position of the cell centre.
    #[inline]
    pub fn center(&self, cell: Cell) -> Vec2 {
        self.origin + self.resolution_m * Vec2::new(cell.ix as f64 + 0.5, cell.iy as f64 + 0.5)
    }

    /// The cell containing `p` (cells are half-open squares), if `p` is on the grid.
    pub fn cell_at(&self, p: Vec2) -> Option<Cell> {
        let fx = ((p.x - self.origin.x) / self.resolution_m).floor();
        let fy = ((p.y - self.origin.y) / self.resolution_m).floor();
        if !(fx.is_finite() && fy.is_finite()) {
            return None;
        }
        // A point on the max edge belongs to the last cell.
        let ix = if fx == self.nx as f64 { fx - 1.0 } else { fx };
        let iy = if fy == self.ny as f64 { fy - 1.0 } else { fy };
        (ix >= 0.0 && iy >= 0.0 && ix < self.nx as f64 && iy < self.ny as f64)
            .then(|| Cell::new(ix as usize, iy as usize))
    }

    /// The free 8-neighbours of `cell` with their step length in cells (1 or √2), in a fixed
    /// order (E, NE, N, NW, W, SW, S, SE).
    pub fn free_neighbors(&self, cell: Cell) -> impl Iterator<Item = (Cell, bool)> + '_ {
        const STEPS: [(isize, isize); 8] = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)];
        STEPS.iter().filter_map(move |&(dx, dy)| {
            let ix = cell.ix.checked_add_signed(dx)?;
            let iy = cell.iy.checked_add_signed(dy)?;
            let n = Cell::new(ix, iy);
            self.is_free(n).then_some((n, dx != 0 && dy != 0))
        })
    }
}

/// Fails unless `p` is finite, inside the bounds and at least `clearance_m` from every obstacle.
pub(crate) fn check_endpoint(world: &World, p: Vec2, clearance_m: f64, end: PathEnd) -> Result<(), PlanError> {
    let blocked = |reason| Err(PlanError::blocked(end, p, reason));
    if !(p.x.is_finite() && p.y.is_finite()) {
        return blocked(Blocked::NonFinite);
    }
    let bounds = world.bounds();
    if !bounds.contains(p) {
        return blocked(Blocked::OutsideBounds { bounds });
    }
    if let Some(c) = world.nearest(p) {
        if c.inside {
            return blocked(Blocked::InsideObstacle { obstacle: c.obstacle });
        }
        if c.distance < clearance_m {
            return blocked(Blocked::TooClose { obstacle: c.obstacle, distance_m: c.distance, clearance_m });
        }
    }
    Ok(())
}

/// Checks both ends and that they differ.
pub(crate) fn check_endpoints(world: &World, start: Vec2, goal: Vec2, clearance_m: f64) -> Result<(), PlanError> {
    check_endpoint(world, start, clearance_m, PathEnd::Start)?;
    check_endpoint(world, goal, clearance_m, PathEnd::Goal)?;
    let gap_m = (goal - start).norm();
    if gap_m <= 1e-9 {
        return Err(PlanError::blocked(PathEnd::Goal, goal, Blocked::CoincidesWithStart { gap_m }));
    }
    Ok(())
}

/// The grid cell a path leaves `p` through: the free cell, within a few cells of `p`, whose
/// centre is nearest to `p` and visible from it with `clearance_m` (exact segment test).
pub(crate) fn connect(grid: &OccupancyGrid, world: &World, p: Vec2, clearance_m: f64) -> Option<Cell> {
    let r = grid.resolution_m();
    let fx = ((p.x - grid.origin.x) / r).floor();
    let fy = ((p.y - grid.origin.y) / r).floor();
    if !(fx.is_finite() && fy.is_finite()) {
        return None;
    }
    let reach = ((grid.inflation_m() - clearance_m).max(0.0) / r).ceil() + 2.0;
    let range = |f: f64, n: usize| {
        let lo = (f - reach).max(0.0);
        let hi = (f + reach).min(n as f64 - 1.0);
        (lo <= hi).then_some((lo as usize, hi as usize))
    };
    let (x0, x1) = range(fx, grid.nx())?;
    let (y0, y1) = range(fy, grid.ny())?;
    let mut candidates: Vec<(f64, Cell)> = Vec::new();
    for iy in y0..=y1 {
        for ix in x0..=x1 {
            let c = Cell::new(ix, iy);
            if grid.is_free(c) {
                candidates.push(((grid.center(c) - p).norm(), c));
            }
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    candidates.into_iter().map(|(_, c)| c).find(|c| world.segment_is_clear(p, grid.center(*c), clearance_m))
}

/// The start and goal cells, or why there is none.
pub(crate) fn connect_ends(
    grid: &OccupancyGrid,
    world: &World,
    start: Vec2,
    goal: Vec2,
    clearance_m: f64,
) -> Result<(Cell, Cell), PlanError> {
    let one = |p: Vec2, end: PathEnd| {
        connect(grid, world, p, clearance_m).ok_or(PlanError::Unreachable {
            clearance_m,
            cause: Unreachable::NoCellNearEnd {
                end,
                x: p.x,
                y: p.y,
                inflation_m: grid.inflation_m(),
                resolution_m: grid.resolution_m(),
            },
        })
    };
    Ok((one(start, PathEnd::Start)?, one(goal, PathEnd::Goal)?))
}

/// The `Unreachable` error after a failed search, telling a wall from a too-narrow gap by
/// searching once more with zero clearance.
pub(crate) fn unreachable(
    world: &World,
    start: Vec2,
    goal: Vec2,
    clearance_m: f64,
    margin_m: f64,
    r: f64,
) -> PlanError {
    let needed = 2.0 * (clearance_m + margin_m);
    let open_without_clearance = OccupancyGrid::rasterize(world, 0.0, 0.0, r).ok().is_some_and(|g| {
        connect_ends(&g, world, start, goal, 0.0)
            .ok()
            .is_some_and(|(s, t)| crate::search::shortest_path(&g, s, t, crate::search::Heuristic::Octile).is_some())
    });
    let cause = if open_without_clearance {
        Unreachable::TooNarrow { needed_m: needed, resolution_m: r }
    } else {
        Unreachable::WalledOff
    };
    PlanError::Unreachable { clearance_m, cause }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{circle, v};
    use herd_core::{Aabb2, Obstacle, ObstacleShape};

    fn world() -> World {
        World::new(
            Aabb2::new(v(0.0, 0.0), v(10.0, 5.0)),
            vec![
                circle(3.0, 2.5, 1.0),
                Obstacle::new(ObstacleShape::Rectangle {
                    center: v(7.0, 2.0),
                    half_extents: v(1.0, 0.4),
                    rotation_rad: 0.5,
                })
                .unwrap(),
            ],
        )
        .unwrap()
    }

    #[test]
    fn blocked_cells_are_exactly_those_within_the_inflation_radius() {
        let w = world();
        let g = OccupancyGrid::rasterize(&w, 0.5, 0.02, 0.1).unwrap();
        assert_eq!((g.nx(), g.ny()), (100, 50));
        let d = inflation_radius(0.5, 0.02, 0.1);
        for i in 0..g.len() {
            let c = g.cell(i);
            let p = g.center(c);
            let expect_free = w.bounds().contains(p) && w.distance(p) >= d;
            assert_eq!(g.is_free(c), expect_free, "cell {c:?} at {p:?}");
        }
        assert!(g.free_count() < g.len());
    }

    #[test]
    fn adjacent_free_centres_keep_clearance_plus_margin() {
        let w = world();
        let (c, m) = (0.5, 0.02);
        let g = OccupancyGrid::rasterize(&w, c, m, 0.1).unwrap();
        let mut tight = f64::INFINITY;
        for i in 0..g.len() {
            let a = g.cell(i);
            if !g.is_free(a) {
                continue;
            }
            for (b, _) in g.free_neighbors(a) {
                let d = w.segment_distance(g.center(a), g.center(b));
                assert!(d >= c + m, "segment {a:?}-{b:?} at {d}");
                tight = tight.min(d);
            }
        }
        // The bound is not vacuous: some segment comes within a cell of the limit.
        assert!(tight < c + m + 0.1, "{tight}");
    }

    #[test]
    fn ragged_extent_blocks_centres_outside_the_bounds() {
        let w = World::new(Aabb2::new(v(0.0, 0.0), v(1.04, 1.0)), vec![]).unwrap();
        let g = OccupancyGrid::rasterize(&w, 0.0, 0.0, 0.1).unwrap();
        assert_eq!(g.nx(), 11);
        assert!(!g.is_free(Cell::new(10, 3)));
        assert!(g.is_free(Cell::new(9, 3)));
        assert_eq!(g.cell_at(v(1.04, 1.0)), Some(Cell::new(10, 9)));
        assert_eq!(g.cell_at(v(-0.01, 0.5)), None);
    }

    #[test]
    fn absurd_grid_is_an_error_naming_its_size() {
        let w = World::new(Aabb2::new(v(0.0, 0.0), v(1000.0, 1000.0)), vec![]).unwrap();
        let err = OccupancyGrid::rasterize(&w, 0.5, 0.0, 0.01).unwrap_err();
        assert!(matches!(err, PlanError::Grid(GridError::TooLarge { .. })), "{err:?}");
        assert!(err.to_string().contains("100000×100000"), "{err}");
        assert!(OccupancyGrid::rasterize(&w, 0.5, 0.0, f64::NAN).is_err());
        assert!(OccupancyGrid::from_mask(v(0.0, 0.0), 1.0, 3, 3, vec![false; 8]).is_err());
    }

    #[test]
    fn endpoint_checks_give_reasons() {
        let w = world();
        let e = check_endpoint(&w, v(-1.0, 1.0), 0.5, PathEnd::Start).unwrap_err();
        assert!(matches!(e, PlanError::StartBlocked { reason: Blocked::OutsideBounds { .. }, .. }), "{e}");
        assert!(e.to_string().contains("outside the bounds [0, 10] × [0, 5]"), "{e}");
        let e = check_endpoint(&w, v(3.0, 2.5), 0.5, PathEnd::Goal).unwrap_err();
        assert_eq!(e.to_string(), "goal (3, 2.5) is not free: inside obstacle 0");
        let e = check_endpoint(&w, v(4.3, 2.5), 0.5, PathEnd::Goal).unwrap_err();
        assert_eq!(
            e.to_string(),
            "goal (4.3, 2.5) is not free: 0.300 m from obstacle 0, closer than clearance_m = 0.5"
        );
        assert!(check_endpoint(&w, v(4.6, 2.5), 0.5, PathEnd::Goal).is_ok());
        assert!(check_endpoints(&w, v(1.0, 1.0), v(1.0, 1.0), 0.5).is_err());
    }
}
