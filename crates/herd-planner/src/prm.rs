//! `kind = "prm"`: a probabilistic roadmap (Kavraki et al. 1996, the k-nearest variant) on
//! the exact obstacle geometry, no grid.
//!
//! The roadmap's milestones are the start, the goal and every free point among `max_samples`
//! uniform draws over the bounds. Each milestone is joined to its `neighbours` nearest
//! milestones by every such segment that is free ([`crate::sampling`] says what free means);
//! a pair is tested once even when each is among the other's nearest. A* on the roadmap, with
//! edge lengths as costs and the straight-line distance as heuristic, gives the shortest
//! roadmap path, refined as [`crate::sampling`] describes.
//!
//! **Termination.** The roadmap is built once, with all `max_samples` draws; when the search
//! finds no path it fails with [`crate::SampleBudgetExhausted`]. When the straight segment
//! start → goal is free, that is the path and nothing is drawn.

use crate::config::PlannerConfig;
use crate::sampling::{FreeSpace, NodeId, PointIndex, SamplingParams, plan_sampled, uniform_point};
use herd_core::{PathPlanner, PlanError, PlanningProblem, Vec2};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The PRM planner, built from `[planner]` (`max_samples`, `neighbours`, `margin_m`,
/// `resolution_m` for the output spacing, and [`PlannerConfig::seed`]).
///
/// ```
/// use herd_core::{PathPlanner, PlanningProblem, Vec2, WorldConfig};
/// use herd_planner::{PlannerConfig, PrmPlanner};
///
/// let world: WorldConfig = toml::from_str(
///     "bounds = [[0.0, -3.0], [12.0, 3.0]]\n[[obstacles]]\nshape = \"circle\"\ncenter = [6.0, 0.0]\nradius = 1.0",
/// )?;
/// let world = world.build()?;
/// let cfg = PlannerConfig { kind: "prm".into(), clearance_m: 0.5, seed: 7, ..PlannerConfig::default() };
/// let planner = PrmPlanner::from_config(&cfg)?;
/// let problem = PlanningProblem { world: &world, start: Vec2::new(1.0, 0.0), goal: Vec2::new(11.0, 0.0), clearance_m: 0.5 };
/// let path = planner.plan(&problem)?;
/// assert_eq!(path, planner.plan(&problem)?); // same seed, same path
/// assert!(path.windows(2).all(|w| world.segment_is_clear(w[0], w[1], 0.5)));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PrmPlanner {
    params: SamplingParams,
}

/// Milestones and free edges (with their lengths), adjacency by node.
struct Roadmap {
    index: PointIndex,
    edges: Vec<Vec<(NodeId, f64)>>,
}

impl Roadmap {
    /// Start (node 0), goal (node 1) and the free draws, joined as the module describes.
    fn build(space: &FreeSpace<'_>, params: &SamplingParams, start: Vec2, goal: Vec2) -> Self {
        let mut index = PointIndex::new(space.bounds(), params.max_samples, params.neighbours);
        index.insert(space.probe(start));
        index.insert(space.probe(goal));
        let mut rng = params.rng();
        for _ in 0..params.max_samples {
            if let Some(probe) = space.sample(uniform_point(&mut rng, space.bounds())) {
                index.insert(probe);
            }
        }
        let n = index.len();
        // Each node's nearest others (the query returns the node itself first, or a duplicate).
        let mut scratch = Vec::new();
        let nearest: Vec<Vec<NodeId>> = (0..n)
            .map(|i| {
                let id = NodeId::new(i);
                index.k_nearest(index.position(id), params.neighbours + 1, &mut scratch);
                scratch.iter().map(|&(_, j)| j).filter(|&j| j != id).take(params.neighbours).collect()
            })
            .collect();
        let mut edges = vec![Vec::new(); n];
        for i in 0..n {
            let a = NodeId::new(i);
            for &b in &nearest[i] {
                // Test each pair once: from the smaller id, or from the only side that has it.
                if b < a && nearest[b.index()].contains(&a) {
                    continue;
                }
                let (pa, pb) = (index.probe(a), index.probe(b));
                if space.edge_is_free(pa, pb) {
                    let len = (pb.p - pa.p).norm();
                    edges[i].push((b, len));
                    edges[b.index()].push((a, len));
                }
            }
        }
        Self { index, edges }
    }

    /// A* from node 0 to node 1: the roadmap path, or `None`.
    fn shortest_path(&self) -> Option<Vec<Vec2>> {
        let (s, t) = (NodeId::new(0), NodeId::new(1));
        let goal = self.index.position(t);
        let h = |id: NodeId| (self.index.position(id) - goal).norm();
        let n = self.index.len();
        let mut cost = vec![f64::INFINITY; n];
        let mut parent: Vec<Option<NodeId>> = vec![None; n];
        let mut closed = vec![false; n];
        cost[0] = 0.0;
        // Non-negative floats order like their bit patterns, so the heap needs no float wrapper.
        let mut heap = BinaryHeap::new();
        heap.push(Reverse((h(s).to_bits(), s)));
        while let Some(Reverse((_, a))) = heap.pop() {
            if a == t {
                let mut path = vec![goal];
                let mut x = t;
                while let Some(p) = parent[x.index()] {
                    path.push(self.index.position(p));
                    x = p;
                }
                path.reverse();
                return Some(path);
            }
            if std::mem::replace(&mut closed[a.index()], true) {
                continue;
            }
            for &(b, len) in &self.edges[a.index()] {
                let c = cost[a.index()] + len;
                if c < cost[b.index()] {
                    cost[b.index()] = c;
                    parent[b.index()] = Some(a);
                    heap.push(Reverse(((c + h(b)).to_bits(), b)));
                }
            }
        }
        None
    }
}

impl PrmPlanner {
    /// The registered name.
    pub const KIND: &'static str = "prm";

    /// Built from `[planner]` (validated first).
    pub fn from_config(cfg: &PlannerConfig) -> Result<Self, PlanError> {
        Ok(Self { params: SamplingParams::from_config(cfg)? })
    }
}

impl PathPlanner for PrmPlanner {
    fn kind(&self) -> &str {
        Self::KIND
    }

    fn plan(&self, problem: &PlanningProblem<'_>) -> Result<Vec<Vec2>, PlanError> {
        plan_sampled(problem, &self.params, Self::KIND, "neighbours", |space| {
            let roadmap = Roadmap::build(space, &self.params, problem.start, problem.goal);
            roadmap.shortest_path().ok_or(roadmap.index.len())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{PaperCase, paper};

    #[test]
    fn roadmap_edges_are_free_symmetric_and_the_search_is_shortest() {
        let PaperCase { cfg, world, start, goal } = paper();
        let params = SamplingParams::from_config(&PlannerConfig { max_samples: 600, seed: 5, ..cfg.clone() }).unwrap();
        let problem = PlanningProblem { world: &world, start, goal, clearance_m: cfg.clearance_m };
        let space = FreeSpace::new(&problem, cfg.margin_m);
        let roadmap = Roadmap::build(&space, &params, start, goal);
        let n = roadmap.index.len();
        assert!(n > 300);
        for i in 0..n {
            let a = NodeId::new(i);
            let p = roadmap.index.position(a);
            assert!(i < 2 || space.sample(p).is_some());
            for &(b, len) in &roadmap.edges[i] {
                let q = roadmap.index.position(b);
                assert!(space.segment_is_free(p, q));
                assert_eq!(len, (q - p).norm());
                assert_eq!(roadmap.edges[b.index()].iter().filter(|(c, _)| *c == a).count(), 1, "{i}–{b:?}");
            }
        }
        // A* equals a plain Bellman–Ford relaxation on the same graph.
        let path = roadmap.shortest_path().expect("600 samples connect the paper world");
        let length: f64 = path.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        let mut dist = vec![f64::INFINITY; n];
        dist[0] = 0.0;
        for _ in 0..n {
            let mut changed = false;
            for i in 0..n {
                for &(b, len) in &roadmap.edges[i] {
                    if dist[i] + len < dist[b.index()] {
                        dist[b.index()] = dist[i] + len;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        assert!((length - dist[1]).abs() < 1e-9, "{length} vs {}", dist[1]);
        assert_eq!((path[0], path[path.len() - 1]), (start, goal));
    }
}
