//! `kind = "rrt-star"`: RRT* (Karaman & Frazzoli 2011, the k-nearest variant) on the exact
//! obstacle geometry, no grid.
//!
//! The tree starts at the start. Each of the `max_samples` draws is the goal with probability
//! `goal_bias`, else a uniform point of the bounds. From the tree node nearest to the draw the
//! planner *steers* towards it by at most `step_m`; the new point is kept when it is free and
//! its segment from that node is free ([`crate::sampling`] says what free means). Among the
//! `neighbours` tree nodes nearest to the new point, its parent is the one through which it is
//! cheapest to reach (path length) along a free segment; then every other of those
//! neighbours that is cheaper to reach through the new point is *rewired* to it, and the
//! cost change is passed down its subtree. A new point within `step_m` of the goal whose
//! segment to the goal is free is a *goal link*.
//!
//! **Termination.** The planner draws all `max_samples` points (more draws, shorter paths),
//! then returns the cheapest path start → goal link → goal, refined as
//! [`crate::sampling`] describes. With no goal link it fails with
//! [`crate::SampleBudgetExhausted`]. When the straight segment start → goal is free, that is the
//! path and nothing is drawn.

use crate::config::PlannerConfig;
use crate::sampling::{FreeSpace, NodeId, PointIndex, Probe, SamplingParams, plan_sampled, uniform_point};
use herd_core::{PathPlanner, PlanError, PlanningProblem, Vec2};
use rand::Rng;

/// The RRT* planner, built from `[planner]` (`max_samples`, `step_m`, `neighbours`,
/// `goal_bias`, `margin_m`, `resolution_m` for the output spacing, and
/// [`PlannerConfig::seed`]).
///
/// ```
/// use herd_core::{PathPlanner, PlanningProblem, Vec2, WorldConfig};
/// use herd_planner::{PlannerConfig, RrtStarPlanner};
///
/// let world: WorldConfig = toml::from_str(
///     "bounds = [[0.0, -3.0], [12.0, 3.0]]\n[[obstacles]]\nshape = \"circle\"\ncenter = [6.0, 0.0]\nradius = 1.0",
/// )?;
/// let world = world.build()?;
/// let cfg = PlannerConfig { kind: "rrt-star".into(), clearance_m: 0.5, seed: 7, ..PlannerConfig::default() };
/// let planner = RrtStarPlanner::from_config(&cfg)?;
/// let problem = PlanningProblem { world: &world, start: Vec2::new(1.0, 0.0), goal: Vec2::new(11.0, 0.0), clearance_m: 0.5 };
/// let path = planner.plan(&problem)?;
/// assert_eq!(path, planner.plan(&problem)?); // same seed, same path
/// assert!(path.windows(2).all(|w| world.segment_is_clear(w[0], w[1], 0.5)));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct RrtStarPlanner {
    params: SamplingParams,
}

/// The growing tree.
struct Tree {
    index: PointIndex,
    parent: Vec<Option<NodeId>>,
    cost_m: Vec<f64>,
    children: Vec<Vec<NodeId>>,
    /// How many times a node got a cheaper parent (a diagnostic).
    rewirings: usize,
}

impl Tree {
    fn new(root: Probe, index: PointIndex) -> Self {
        let mut tree = Self { index, parent: Vec::new(), cost_m: Vec::new(), children: Vec::new(), rewirings: 0 };
        tree.add(root, None, 0.0);
        tree
    }

    fn add(&mut self, p: Probe, parent: Option<NodeId>, cost_m: f64) -> NodeId {
        let id = self.index.insert(p);
        self.parent.push(parent);
        self.cost_m.push(cost_m);
        self.children.push(Vec::new());
        if let Some(q) = parent {
            self.children[q.index()].push(id);
        }
        id
    }

    fn cost(&self, id: NodeId) -> f64 {
        self.cost_m[id.index()]
    }

    /// Makes `parent` the parent of `node`, reached at `cost_m`, and lowers the costs of its
    /// subtree by the same amount.
    fn rewire(&mut self, node: NodeId, parent: NodeId, cost_m: f64, stack: &mut Vec<NodeId>) {
        if let Some(old) = self.parent[node.index()] {
            self.children[old.index()].retain(|c| *c != node);
        }
        self.parent[node.index()] = Some(parent);
        self.children[parent.index()].push(node);
        self.rewirings += 1;
        let delta = cost_m - self.cost(node);
        stack.clear();
        stack.push(node);
        while let Some(n) = stack.pop() {
            self.cost_m[n.index()] += delta;
            stack.extend_from_slice(&self.children[n.index()]);
        }
    }

    /// Root to `node`, both included.
    fn path_to(&self, node: NodeId) -> Vec<Vec2> {
        let mut path = vec![self.index.position(node)];
        let mut n = node;
        while let Some(p) = self.parent[n.index()] {
            path.push(self.index.position(p));
            n = p;
        }
        path.reverse();
        path
    }
}

impl RrtStarPlanner {
    /// The registered name.
    pub const KIND: &'static str = "rrt-star";

    /// Built from `[planner]` (validated first).
    pub fn from_config(cfg: &PlannerConfig) -> Result<Self, PlanError> {
        Ok(Self { params: SamplingParams::from_config(cfg)? })
    }
}

impl PathPlanner for RrtStarPlanner {
    fn kind(&self) -> &str {
        Self::KIND
    }

    fn plan(&self, problem: &PlanningProblem<'_>) -> Result<Vec<Vec2>, PlanError> {
        plan_sampled(problem, &self.params, Self::KIND, "step_m", |space| self.grow(space, problem.start, problem.goal))
    }
}

impl RrtStarPlanner {
    /// The cheapest path start → goal link → goal in the grown tree, or the tree's size.
    fn grow(&self, space: &FreeSpace<'_>, start: Vec2, goal: Vec2) -> Result<Vec<Vec2>, usize> {
        let (tree, goal_links) = self.grow_tree(space, start, goal);
        let best = goal_links
            .iter()
            .map(|&n| (tree.cost(n) + (goal - tree.index.position(n)).norm(), n))
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let (_, best) = best.ok_or(tree.index.len())?;
        let mut path = tree.path_to(best);
        path.push(goal);
        Ok(path)
    }

    /// The tree after every draw, and its goal links.
    fn grow_tree(&self, space: &FreeSpace<'_>, start: Vec2, goal: Vec2) -> (Tree, Vec<NodeId>) {
        let p = &self.params;
        let mut rng = p.rng();
        let mut tree = Tree::new(space.probe(start), PointIndex::new(space.bounds(), p.max_samples, p.neighbours));
        let goal_probe = space.probe(goal);
        let mut goal_links: Vec<NodeId> = Vec::new();
        let (mut near, mut candidates, mut stack) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..p.max_samples {
            let target = if rng.random::<f64>() < p.goal_bias { goal } else { uniform_point(&mut rng, space.bounds()) };
            let from = tree.index.nearest(target, &mut near).expect("the tree holds the start");
            let from_probe = tree.index.probe(from);
            let d = (target - from_probe.p).norm();
            if d < 1e-9 {
                continue;
            }
            let new_p = if d <= p.step_m { target } else { from_probe.p + (p.step_m / d) * (target - from_probe.p) };
            if new_p == goal {
                // The goal itself is never a tree node: `from` reaches it directly.
                if space.edge_is_free(from_probe, goal_probe) && !goal_links.contains(&from) {
                    goal_links.push(from);
                }
                continue;
            }
            let Some(new_probe) = space.sample(new_p).filter(|q| space.edge_is_free(from_probe, *q)) else {
                continue;
            };
            // Choose the parent: cheapest first, the first free segment wins.
            tree.index.k_nearest(new_p, p.neighbours, &mut near);
            candidates.clear();
            candidates.extend(near.iter().map(|&(d2, n)| (tree.cost(n) + d2.sqrt(), n)));
            if !candidates.iter().any(|&(_, n)| n == from) {
                candidates.push((tree.cost(from) + d.min(p.step_m), from));
            }
            candidates.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let (new_cost, parent) = candidates
                .iter()
                .copied()
                .find(|&(_, n)| n == from || space.edge_is_free(tree.index.probe(n), new_probe))
                .expect("`from` is a candidate and its segment is free");
            let new = tree.add(new_probe, Some(parent), new_cost);
            for &(_, n) in &candidates {
                let n_probe = tree.index.probe(n);
                let via_new = new_cost + (n_probe.p - new_p).norm();
                if n != parent && via_new < tree.cost(n) - 1e-12 && space.edge_is_free(new_probe, n_probe) {
                    tree.rewire(n, new, via_new, &mut stack);
                }
            }
            if (goal - new_p).norm() <= p.step_m && space.edge_is_free(new_probe, goal_probe) {
                goal_links.push(new);
            }
        }
        (tree, goal_links)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{PaperCase, paper};

    #[test]
    fn rewired_tree_costs_are_path_lengths_along_free_edges() {
        let PaperCase { cfg, world, start, goal } = paper();
        let planner =
            RrtStarPlanner::from_config(&PlannerConfig { max_samples: 1500, seed: 3, ..cfg.clone() }).unwrap();
        let problem = PlanningProblem { world: &world, start, goal, clearance_m: cfg.clearance_m };
        let space = FreeSpace::new(&problem, cfg.margin_m);
        let (tree, goal_links) = planner.grow_tree(&space, start, goal);
        assert!(tree.index.len() > 500 && !goal_links.is_empty());
        for i in 0..tree.index.len() {
            let n = NodeId::new(i);
            let p = tree.index.position(n);
            let Some(parent) = tree.parent[i] else {
                assert_eq!((i, tree.cost(n)), (0, 0.0));
                continue;
            };
            let q = tree.index.position(parent);
            assert!(space.segment_is_free(q, p), "edge {q:?}–{p:?}");
            assert!((tree.cost(n) - tree.cost(parent) - (p - q).norm()).abs() < 1e-9, "node {i}");
            assert!(tree.children[parent.index()].contains(&n));
            // The cost is the length of the path to the root (no cycles).
            let path = tree.path_to(n);
            let length: f64 = path.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
            assert!((length - tree.cost(n)).abs() < 1e-9);
        }
        assert!(tree.rewirings > 100, "{}", tree.rewirings);
        for n in goal_links {
            assert!((tree.index.position(n) - goal).norm() <= cfg.step_m);
        }
    }
}
