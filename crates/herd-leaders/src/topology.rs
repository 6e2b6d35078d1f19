//! The ladder graph (MATH.md §1): M leaders, rungs, rails and both diagonals of every mesh.

use crate::error::LeaderError;
use herd_core::{Mesh, ladder_meshes};
use petgraph::graph::{NodeIndex, UnGraph};
use petgraph::visit::EdgeRef;

/// Which kind of spring an edge is (1-based pairs as in the paper).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SpringKind {
    /// `(2r−1, 2r)`, rest `l0`.
    Rung,
    /// `(2h−1, 2h+1)` (odd leaders, right rail), rest `l0`.
    RightRail,
    /// `(2h, 2h+2)` (even leaders, left rail), rest `l0`.
    LeftRail,
    /// `(2h−1, 2h+2)`, rest `√2 l0`.
    DiagonalA,
    /// `(2h, 2h+1)`, rest `√2 l0`.
    DiagonalB,
}

/// Node weight of the ladder graph: one leader.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LeaderNode {
    /// 0-based leader index (the paper's leader `index + 1`).
    pub index: usize,
}

/// Edge weight of the ladder graph: one spring + damper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spring {
    /// Rung, rail or diagonal.
    pub kind: SpringKind,
    /// Rest length l_kl, metres.
    pub rest_length_m: f64,
}

/// One edge in the flattened, contiguous edge array.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeEntry {
    /// Smaller endpoint, 0-based.
    pub a: usize,
    /// Larger endpoint, 0-based.
    pub b: usize,
    /// The spring.
    pub spring: Spring,
}

/// One entry of a leader's neighbour list.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adjacent {
    /// Neighbour index, 0-based.
    pub leader: usize,
    /// Rest length of the joining spring, metres.
    pub rest_length_m: f64,
    /// Index of the joining edge in [`Ladder::edges`].
    pub edge: usize,
}

/// The ladder's topology: a `petgraph` undirected graph, plus contiguous copies of its edges
/// and neighbour lists taken from it at construction for the hot loop.
#[derive(Clone, Debug)]
pub struct Ladder {
    graph: UnGraph<LeaderNode, Spring>,
    edges: Vec<EdgeEntry>,
    offsets: Vec<usize>,
    adjacency: Vec<Adjacent>,
    meshes: Vec<Mesh>,
    spacing_m: f64,
}

impl Ladder {
    /// The ladder of `leader_count` leaders (even, ≥ 4) with rest spacing `spacing_m`.
    pub fn new(leader_count: usize, spacing_m: f64) -> Result<Self, LeaderError> {
        if leader_count < 4 || !leader_count.is_multiple_of(2) {
            return Err(
                herd_core::InvalidKey::new("count", format!("must be even and >= 4, got {leader_count}")).into()
            );
        }
        herd_core::error::require_positive("spacing_m", spacing_m)?;
        let rows = leader_count / 2;
        let mut graph = UnGraph::<LeaderNode, Spring>::with_capacity(leader_count, rows + 4 * (rows - 1));
        let nodes: Vec<NodeIndex> = (0..leader_count).map(|index| graph.add_node(LeaderNode { index })).collect();
        let diag = std::f64::consts::SQRT_2 * spacing_m;
        // 1-based helper, as in the paper.
        let mut join = |k: usize, l: usize, kind: SpringKind, rest: f64| {
            graph.add_edge(nodes[k - 1], nodes[l - 1], Spring { kind, rest_length_m: rest });
        };
        for r in 1..=rows {
            join(2 * r - 1, 2 * r, SpringKind::Rung, spacing_m);
        }
        for h in 1..rows {
            join(2 * h - 1, 2 * h + 1, SpringKind::RightRail, spacing_m);
            join(2 * h, 2 * h + 2, SpringKind::LeftRail, spacing_m);
            join(2 * h - 1, 2 * h + 2, SpringKind::DiagonalA, diag);
            join(2 * h, 2 * h + 1, SpringKind::DiagonalB, diag);
        }
        // Flatten the topology from the graph.
        let edges: Vec<EdgeEntry> = graph
            .edge_references()
            .map(|e| {
                let (s, t) = (graph[e.source()].index, graph[e.target()].index);
                EdgeEntry { a: s.min(t), b: s.max(t), spring: *e.weight() }
            })
            .collect();
        let mut offsets = Vec::with_capacity(leader_count + 1);
        let mut adjacency = Vec::with_capacity(2 * edges.len());
        offsets.push(0);
        for &n in &nodes {
            let start = adjacency.len();
            for e in graph.edges(n) {
                let other = if e.source() == n { e.target() } else { e.source() };
                adjacency.push(Adjacent {
                    leader: graph[other].index,
                    rest_length_m: e.weight().rest_length_m,
                    edge: e.id().index(),
                });
            }
            adjacency[start..].sort_by_key(|a| a.leader);
            offsets.push(adjacency.len());
        }
        Ok(Self { graph, edges, offsets, adjacency, meshes: ladder_meshes(leader_count), spacing_m })
    }

    /// The topology as a petgraph undirected graph (node `i` is leader index `i`).
    pub fn graph(&self) -> &UnGraph<LeaderNode, Spring> {
        &self.graph
    }

    /// Number of leaders M.
    pub fn leader_count(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Every spring, in graph edge order: the M/2 rungs, then per mesh right rail, left rail,
    /// diagonal A, diagonal B.
    pub fn edges(&self) -> &[EdgeEntry] {
        &self.edges
    }

    /// The neighbours N_k of leader `k` (0-based), sorted by index; empty when out of range.
    pub fn neighbours(&self, k: usize) -> &[Adjacent] {
        match (self.offsets.get(k), self.offsets.get(k + 1)) {
            (Some(&a), Some(&b)) => &self.adjacency[a..b],
            _ => &[],
        }
    }

    /// True when leaders `k` and `l` are joined by a spring.
    pub fn are_neighbours(&self, k: usize, l: usize) -> bool {
        self.neighbours(k).iter().any(|a| a.leader == l)
    }

    /// Largest node degree (5 for M ≥ 6).
    pub fn max_degree(&self) -> usize {
        (0..self.leader_count()).map(|k| self.neighbours(k).len()).max().unwrap_or(0)
    }

    /// The meshes, head first, corners counter-clockwise.
    pub fn meshes(&self) -> &[Mesh] {
        &self.meshes
    }

    /// Rest spacing l0, metres.
    pub fn spacing_m(&self) -> f64 {
        self.spacing_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ten_leader_ladder_has_21_springs_and_paper_pairs() {
        let l = Ladder::new(10, 1.0).unwrap();
        assert_eq!(l.graph().node_count(), 10);
        assert_eq!(l.graph().edge_count(), 21);
        assert_eq!(l.edges().len(), 21);
        let count = |kind| l.edges().iter().filter(|e| e.spring.kind == kind).count();
        assert_eq!(count(SpringKind::Rung), 5);
        assert_eq!(count(SpringKind::DiagonalA), 4);
        // 1-based pairs: rung (1,2), right rail (1,3), left rail (2,4), diagonals (1,4), (2,3).
        for (a, b, kind) in [
            (0, 1, SpringKind::Rung),
            (0, 2, SpringKind::RightRail),
            (1, 3, SpringKind::LeftRail),
            (0, 3, SpringKind::DiagonalA),
            (1, 2, SpringKind::DiagonalB),
        ] {
            let e = l.edges().iter().find(|e| e.a == a && e.b == b).unwrap();
            assert_eq!(e.spring.kind, kind);
        }
        assert!(
            (l.edges().iter().find(|e| e.a == 0 && e.b == 3).unwrap().spring.rest_length_m - 2f64.sqrt()).abs() < 1e-15
        );
        assert_eq!(l.max_degree(), 5);
        assert_eq!(l.neighbours(0).iter().map(|a| a.leader).collect::<Vec<_>>(), vec![1, 2, 3]);
        assert_eq!(l.neighbours(2).iter().map(|a| a.leader).collect::<Vec<_>>(), vec![0, 1, 3, 4, 5]);
        assert!(l.neighbours(10).is_empty());
        // Every neighbour entry names an edge with that pair.
        for k in 0..10 {
            for a in l.neighbours(k) {
                let e = l.edges()[a.edge];
                assert_eq!((e.a.min(e.b), e.a.max(e.b)), (k.min(a.leader), k.max(a.leader)));
            }
        }
        assert_eq!(l.meshes().len(), 4);
    }

    #[test]
    fn bad_sizes_rejected() {
        assert!(Ladder::new(7, 1.0).is_err());
        assert!(Ladder::new(2, 1.0).is_err());
        assert!(Ladder::new(4, 0.0).is_err());
        assert_eq!(Ladder::new(4, 1.0).unwrap().edges().len(), 2 + 4);
    }
}
