//! The Delaunay triangulation behind the Voronoi cells, kept from one coverage update to the
//! next and repaired instead of rebuilt.
//!
//! Followers move a few millimetres between two coverage updates, so the previous
//! triangulation is almost always still a valid triangulation of the moved points, and only a
//! handful of its edges stop being Delaunay. `Triangulation::update` therefore
//!
//! 1. moves the vertices and checks, with the exact `orient2d` predicate (a parallel scan),
//!    that every triangle is still strictly counter-clockwise. The hull is the fixed square of
//!    four far "ghost" points around the rectangle (every generator lies inside it), so this
//!    check alone proves the moved mesh is still a triangulation of the same point set;
//! 2. when some triangle turned over, holds back the moved vertices of the inverted triangles
//!    at their old positions (transitively, until nothing is inverted), and after step 3
//!    relocates them: first removes every one of them (flips its star down to three
//!    triangles and dissolves it), then re-inserts them at their new positions (walk, split,
//!    flips). Removing all before inserting any matters: a held vertex's new position may be
//!    another held vertex's old one (followers sliding along a side, or leaving a corner they
//!    shared), and inserting it there before that other vertex left would look like two
//!    coincident generators;
//! 3. restores the Delaunay property by Lawson edge flips driven by the exact `incircle`
//!    predicate (an illegal edge of a valid triangulation is always flippable, and the flips end
//!    at a Delaunay triangulation);
//! 4. rebuilds from scratch with `spade`'s bulk load only on the first call, when the point
//!    count or the rectangle changes, when more than `max(MAX_RELOCATED, n / 32)` (256 up to
//!    8 192 generators) vertices would need relocating, or in a degenerate case of the relocation (a star that cannot be flipped
//!    down, a vertex on the hull, or a vertex inserted on another one). Two generators at the
//!    same point always take this path, kept or fresh: the rebuild reports the ids `spade`
//!    merged away as [`Update::Merged`], and the caller moves those apart and retries, so a
//!    repaired triangulation and a fresh one see the same generators and give the same cells.
//!
//! The mesh is stored as flat half-edge arrays (three per triangle, `delaunator` style): half-edge
//! `e` runs from `tri[e]` to `tri[e.next()]` with its triangle on the left, and `twin[e]` is the
//! opposite half-edge. At each rebuild the vertices are renumbered along a Morton (Z-order)
//! curve and the triangles sorted by their lowest vertex, so that walking the mesh in vertex
//! order touches memory that is close together (the generators' own ids are random in space).
//! Internal vertex `k` is generator `ext_of_int[k]`; the ghosts are `n .. n + 4`. Vertices,
//! half-edges and generators have their own index types (`ids`). All buffers are
//! reused; a repair allocates nothing once warm.
//!
//! This module knows nothing of the cells built on it: it depends only on the rectangle, the
//! index types, the buffer and thread policies and the error type.

use crate::buffers::headroom;
use crate::error::FollowerError;
use crate::ids::{GeneratorId, HalfEdge, Twin, VertexId};
use crate::parallel::min_split;
use crate::rect::Rect;
use herd_core::Vec2;
use rayon::prelude::*;
use robust::{Coord, incircle, orient2d};
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation as _};

/// Generators one repair may relocate (remove and re-insert) before it rebuilds instead, at
/// least; from 8 192 generators on the limit is n / 32 (see [`max_relocated`]).
pub(crate) const MAX_RELOCATED: usize = 256;

/// The relocation limit for `n` generators: a relocation costs a few flips and a short walk,
/// a rebuild a bulk load of all n (at N = 10⁶ the first steps of a run relocated a few
/// thousand generators and, with a fixed limit of 256, fell back to two rebuilds of 1.4 s).
#[inline]
pub(crate) fn max_relocated(n: usize) -> usize {
    MAX_RELOCATED.max(n / 32)
}

/// Triangles per chunk of the parallel scans.
const SCAN_CHUNK: usize = 2048;

/// Number of ghost points appended after the generators.
pub(crate) const GHOSTS: usize = 4;

#[inline]
fn coord(p: Vec2) -> Coord<f64> {
    Coord { x: p.x, y: p.y }
}

/// A spade face: its lowest vertex (the sort key), its vertices, and per edge the spade
/// indices of the half-edge and its reverse.
type SpadeFace = (u32, [u32; 3], [(usize, usize); 3]);

/// Interleaves the bits of two 16-bit coordinates (Z-order curve).
fn morton(x: u32, y: u32) -> u32 {
    fn spread(mut v: u32) -> u32 {
        v &= 0xffff;
        v = (v | (v << 8)) & 0x00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333;
        (v | (v << 1)) & 0x5555_5555
    }
    spread(x) | (spread(y) << 1)
}

/// Writes to `out`, sorted, the ids of the generators at the same point as a generator of
/// smaller id (−0 and +0 are the same coordinate). Allocates: only for a rebuild that found
/// coincident generators.
fn coincident_but_smallest(points: &[Vec2], out: &mut Vec<GeneratorId>) {
    let key = |p: Vec2| ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits());
    let mut by_point: Vec<((u64, u64), usize)> = points.iter().enumerate().map(|(i, &p)| (key(p), i)).collect();
    by_point.sort_unstable();
    out.clear();
    out.extend(by_point.windows(2).filter(|w| w[0].0 == w[1].0).map(|w| GeneratorId::new(w[1].1)));
    out.sort_unstable();
}

#[derive(Clone, Copy, Debug)]
struct Site {
    pos: Point2<f64>,
    id: u32,
}

impl HasPosition for Site {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.pos
    }
}

/// How the last update of the triangulation got its triangulation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TriangulationStats {
    /// True when it was rebuilt from scratch by `spade`'s bulk load.
    pub rebuilt: bool,
    /// Edge flips of the repair (0 after a rebuild).
    pub flips: usize,
    /// Generators removed and re-inserted by the repair because a triangle would have turned
    /// over (0 after a rebuild).
    pub relocated: usize,
}

/// A Delaunay triangulation of `n` generators plus [`GHOSTS`] ghost points.
#[derive(Debug, Default)]
pub(crate) struct Triangulation {
    /// Vertex positions: the generators (internal order), then the ghosts.
    pos: Vec<Vec2>,
    /// Three vertices per triangle, counter-clockwise.
    tri: Vec<VertexId>,
    /// Opposite half-edge, or none on the hull.
    twin: Vec<Twin>,
    /// One half-edge leaving each vertex.
    out_edge: Vec<HalfEdge>,
    /// Generator of each internal vertex (length n).
    ext_of_int: Vec<GeneratorId>,
    /// Internal vertex of each generator (length n).
    int_of_ext: Vec<VertexId>,
    /// The generators' new positions in internal order (repair scratch).
    target: Vec<Vec2>,
    n: usize,
    rect: Option<Rect>,
    valid: bool,
    stack: Vec<HalfEdge>,
    /// Illegal edges found by the scan, per chunk of triangles.
    candidates: Vec<Vec<HalfEdge>>,
    /// Generator positions before the current repair.
    old: Vec<Vec2>,
    /// Generators held back for relocation by the current repair.
    held: Vec<VertexId>,
    /// Per vertex: whether it is in `held` (cleared at the start of each repair).
    held_mark: Vec<bool>,
    /// Per removed held vertex: a neighbour it had when it was removed (where the walk of its
    /// re-insertion starts) and the two triangle slots its removal freed.
    removed: Vec<(VertexId, [HalfEdge; 2])>,
    stats: TriangulationStats,
    rebuilds: usize,
    repairs: usize,
}

/// What [`Triangulation::update`] found.
pub(crate) enum Update {
    /// The triangulation holds every generator.
    Ready,
    /// `spade` merged coincident generators: these ids (all but the smallest of each group)
    /// must be moved apart.
    Merged,
}

impl Triangulation {
    /// The position of vertex `v`.
    #[inline]
    fn at(&self, v: VertexId) -> Coord<f64> {
        coord(self.pos[v.index()])
    }

    /// The position of the vertex half-edge `h` leaves.
    #[inline]
    fn from(&self, h: HalfEdge) -> Coord<f64> {
        self.at(self.tri[h.index()])
    }

    /// The vertex half-edge `h` leaves.
    #[inline]
    fn origin(&self, h: HalfEdge) -> VertexId {
        self.tri[h.index()]
    }

    /// The opposite half-edge of `h`, if any.
    #[inline]
    fn twin_of(&self, h: HalfEdge) -> Option<HalfEdge> {
        self.twin[h.index()].get()
    }

    /// Makes the triangulation the Delaunay triangulation of `points` (inside `rect`) and the
    /// ghosts, by repair when possible. On [`Update::Merged`] the missing generator ids are in
    /// `missing` and the triangulation is unusable until the next successful update.
    pub(crate) fn update(
        &mut self,
        points: &[Vec2],
        rect: Rect,
        missing: &mut Vec<GeneratorId>,
    ) -> Result<Update, FollowerError> {
        let n = points.len();
        if self.valid && self.n == n && self.rect == Some(rect) {
            let mut target = std::mem::take(&mut self.target);
            target.clear();
            target.extend(self.ext_of_int.iter().map(|&e| points[e.index()]));
            let repaired = self.repair(&target);
            self.target = target;
            if repaired {
                return Ok(Update::Ready);
            }
        }
        self.rebuild(points, rect, missing)
    }

    /// Moves the generators to `target` (internal order). When the moved mesh is still valid
    /// (the common case), Lawson flips make it Delaunay again. Otherwise the vertices of the
    /// inverted triangles (and, transitively, of triangles that their staying behind inverts)
    /// are held back, the rest is moved and made Delaunay, and the held-back vertices are then
    /// all removed (each flipped down to degree 3 and dissolved) and re-inserted at their
    /// targets ([`Self::relocate`]). Returns
    /// false (triangulation invalid, rebuild needed) only for degenerate cases or when more
    /// than [`max_relocated`] vertices would need relocating.
    fn repair(&mut self, target: &[Vec2]) -> bool {
        let n = target.len();
        self.old.clear();
        self.old.extend_from_slice(&self.pos[..n]);
        self.pos[..n].copy_from_slice(target);
        for &v in &self.held {
            self.held_mark[v.index()] = false;
        }
        self.held.clear();
        self.held_mark.resize(self.pos.len(), false);
        // The common case, checked by the (parallel) scan: nothing turned over.
        if !self.all_ccw() {
            loop {
                let before = self.held.len();
                self.collect_inverted();
                if self.held.len() == before {
                    break;
                }
                if self.held.len() > max_relocated(n) {
                    self.valid = false;
                    return false;
                }
                for k in before..self.held.len() {
                    let v = self.held[k].index();
                    self.pos[v] = self.old[v];
                }
            }
        }
        let mut flips = self.legalize_all();
        let held = std::mem::take(&mut self.held);
        let relocated = self.relocate(&held, target);
        let relocated_count = held.len();
        self.held = held;
        let Some(relocation_flips) = relocated else {
            self.valid = false;
            return false;
        };
        flips += relocation_flips;
        self.stats = TriangulationStats { rebuilt: false, flips, relocated: relocated_count };
        self.repairs += 1;
        true
    }

    /// Removes every vertex of `held` from the mesh, then inserts them again at their
    /// `target`s in the reverse order, keeping the mesh Delaunay. In reverse order the
    /// neighbour each one had at its removal is in the mesh again when it is inserted, so its
    /// walk starts next to its old position. Returns the number of flips, or None in a
    /// degenerate case (two targets on one point among them).
    fn relocate(&mut self, held: &[VertexId], target: &[Vec2]) -> Option<usize> {
        let mut removed = std::mem::take(&mut self.removed);
        removed.clear();
        let mut flips = 0;
        let mut ok = true;
        for &v in held {
            let Some((f, near, free)) = self.remove(v) else {
                ok = false;
                break;
            };
            flips += f;
            removed.push((near, free));
        }
        if ok {
            for (&v, &(near, free)) in held.iter().zip(&removed).rev() {
                let Some(f) = self.insert(v, target[v.index()], near, free) else {
                    ok = false;
                    break;
                };
                flips += f;
            }
        }
        self.removed = removed;
        ok.then_some(flips)
    }

    /// Appends to `held` the moved generator vertices (not yet held) of every triangle that is
    /// not strictly counter-clockwise. Held vertices are back at their old positions, so a
    /// triangle stays bad only while one of its vertices is moved and not held.
    fn collect_inverted(&mut self) {
        let n = self.n;
        for t in 0..self.tri.len() / 3 {
            let [a, b, c] = [self.tri[3 * t], self.tri[3 * t + 1], self.tri[3 * t + 2]];
            if orient2d(self.at(a), self.at(b), self.at(c)) > 0.0 {
                continue;
            }
            for v in [a, b, c] {
                if v.index() < n && self.pos[v.index()] != self.old[v.index()] && !self.held_mark[v.index()] {
                    self.held_mark[v.index()] = true;
                    self.held.push(v);
                }
            }
        }
    }

    /// Removes vertex `v` from the mesh, keeping it Delaunay. Returns the number of flips, a
    /// vertex that was `v`'s neighbour and the two triangle slots the removal freed (for
    /// [`Self::insert`]), or None for a hull vertex (never a generator).
    ///
    /// The star of `v` is flipped down to three triangles by clipping ears of the polygon of
    /// its neighbours: flipping the edge v → w replaces the two triangles at w by the ear
    /// (y, w, x) and a triangle (x, v, y). Only the ear must be a proper triangle of the hole:
    /// (x, v, y) is dropped with `v`, so it may be flat or turned over, as when `v` lies on the
    /// chord x y, which happens for generators on a side of the rectangle (a strictly convex
    /// quad (v, x, w, y) would be needed to flip geometrically, and may not exist).
    fn remove(&mut self, v: VertexId) -> Option<(usize, VertexId, [HalfEdge; 2])> {
        let mut flips = 0;
        self.stack.clear();
        loop {
            let e0 = self.out_edge[v.index()];
            let degree = self.degree(e0)?;
            if degree <= 3 {
                break;
            }
            // Two ears exist in a simple polygon of four or more vertices, so one is found.
            let ear = self.find_ear(e0, degree)?;
            self.flip(ear);
            flips += 1;
        }
        // Dissolve the three triangles (v, w0, w1), (v, w1, w2), (v, w2, w0) into (w0, w1, w2).
        let e0 = self.out_edge[v.index()];
        let e1 = self.twin_of(e0.prev())?;
        let e2 = self.twin_of(e1.prev())?;
        let (t0, t1, t2) = (e0.first(), e1.first(), e2.first());
        let (w0, w1, w2) = (self.origin(e0.next()), self.origin(e1.next()), self.origin(e2.next()));
        // Outer half-edges: w0 → w1 in t0 is next(e0); w1 → w2 in t1 is next(e1); w2 → w0 in t2.
        let outer = [self.twin[e0.next().index()], self.twin[e1.next().index()], self.twin[e2.next().index()]];
        self.set_triangle(t0, [w0, w1, w2]);
        self.link(&[(t0, outer[0]), (t0.at(1), outer[1]), (t0.at(2), outer[2])]);
        self.out_edge[w0.index()] = t0;
        self.out_edge[w1.index()] = t0.at(1);
        self.out_edge[w2.index()] = t0.at(2);
        // Slots t1 and t2 are free now (re-used by the insertion below): forget their edges.
        self.stack.retain(|&h| h.triangle() != t1.triangle() && h.triangle() != t2.triangle());
        self.stack.extend_from_slice(&[t0, t0.at(1), t0.at(2)]);
        flips += self.legalize_stack();
        Some((flips, w0, [t1, t2]))
    }

    /// The number of half-edges around the origin of `e0` (counter-clockwise), or None when
    /// it is on the hull.
    fn degree(&self, e0: HalfEdge) -> Option<usize> {
        let mut e = e0;
        let mut degree = 0;
        loop {
            degree += 1;
            e = self.twin_of(e.prev())?;
            if e == e0 || degree > self.tri.len() {
                return Some(degree);
            }
        }
    }

    /// An out-edge v → w (around the origin v of `e0`) whose flip clips an ear of the polygon
    /// of v's neighbours: with y before and x after w (counter-clockwise), (y, w, x) is strictly
    /// counter-clockwise and no other neighbour lies in it or on its sides (exact predicates).
    fn find_ear(&self, e0: HalfEdge, degree: usize) -> Option<HalfEdge> {
        let mut e = e0;
        for _ in 0..degree {
            // e = v → w in (v, w, x); its twin w → v in (w, v, y).
            let f = self.twin_of(e)?;
            let (w, x, y) = (self.from(e.next()), self.from(e.prev()), self.from(f.prev()));
            if orient2d(y, w, x) > 0.0 && self.ear_is_empty(e, degree, [y, w, x]) {
                return Some(e);
            }
            e = self.twin_of(e.prev())?;
        }
        None
    }

    /// True when no neighbour of the origin of `e` other than the ear's corners (the far ends
    /// of `e` and of the out-edges before and after it) lies in the closed triangle `ear`.
    fn ear_is_empty(&self, e: HalfEdge, degree: usize, ear: [Coord<f64>; 3]) -> bool {
        let [y, w, x] = ear;
        // Skip e (w) and the next out-edge (x); the last one visited before e is y's.
        let mut g = e;
        for _ in 0..2 {
            match self.twin_of(g.prev()) {
                Some(h) => g = h,
                None => return false,
            }
        }
        for _ in 3..degree {
            let z = self.from(g.next());
            if orient2d(y, w, z) >= 0.0 && orient2d(w, x, z) >= 0.0 && orient2d(x, y, z) >= 0.0 {
                return false;
            }
            match self.twin_of(g.prev()) {
                Some(h) => g = h,
                None => return false,
            }
        }
        true
    }

    /// Inserts the removed vertex `v` at `to` into the two `free` triangle slots, keeping the
    /// mesh Delaunay; the walk to the triangle holding `to` starts next to vertex `near`.
    /// Returns the number of flips, or None when `to` is on a vertex (coincident generators)
    /// or on the hull.
    fn insert(&mut self, v: VertexId, to: Vec2, near: VertexId, free: [HalfEdge; 2]) -> Option<usize> {
        let [t1, t2] = free;
        self.stack.clear();
        self.pos[v.index()] = to;
        let q = coord(to);
        let mut t = self.out_edge[near.index()].first();
        let mut steps = 0;
        let (t, on_edge) = loop {
            steps += 1;
            if steps > self.tri.len() {
                return None;
            }
            let mut moved = false;
            let mut on_edge = None;
            for k in 0..3 {
                let h = t.at((k + steps as u32) % 3);
                let o = orient2d(self.from(h), self.from(h.next()), q);
                if o < 0.0 {
                    t = self.twin_of(h)?.first();
                    moved = true;
                    break;
                }
                if o == 0.0 {
                    if on_edge.is_some() {
                        return None; // on a vertex: coincident generators, rebuild
                    }
                    on_edge = Some(h);
                }
            }
            if !moved {
                break (t, on_edge);
            }
        };
        if let Some(h) = on_edge {
            // No twin: on the hull, which cannot happen inside the ghost square.
            let f = self.twin_of(h)?;
            self.split_edge(h, f, v, free);
            return Some(self.legalize_stack());
        }
        // Split (a, b, c) into (a, b, v), (b, c, v), (c, a, v) in slots t, t1, t2.
        let (a, b, c) = (self.origin(t), self.origin(t.at(1)), self.origin(t.at(2)));
        let outer = [self.twin[t.index()], self.twin[t.at(1).index()], self.twin[t.at(2).index()]];
        self.set_triangle(t, [a, b, v]);
        self.set_triangle(t1, [b, c, v]);
        self.set_triangle(t2, [c, a, v]);
        self.link(&[(t, outer[0]), (t1, outer[1]), (t2, outer[2])]);
        self.link_pairs(&[(t.at(1), t1.at(2)), (t.at(2), t2.at(1)), (t1.at(1), t2.at(2))]);
        self.out_edge[a.index()] = t;
        self.out_edge[b.index()] = t1;
        self.out_edge[c.index()] = t2;
        self.out_edge[v.index()] = t.at(2);
        self.stack.extend_from_slice(&[t, t1, t2]);
        Some(self.legalize_stack())
    }

    /// Writes the three vertices of the triangle whose first half-edge is `t`.
    #[inline]
    fn set_triangle(&mut self, t: HalfEdge, vertices: [VertexId; 3]) {
        self.tri[t.index()..t.index() + 3].copy_from_slice(&vertices);
    }

    fn rebuild(
        &mut self,
        points: &[Vec2],
        rect: Rect,
        missing: &mut Vec<GeneratorId>,
    ) -> Result<Update, FollowerError> {
        self.valid = false;
        self.rebuilds += 1;
        self.stats = TriangulationStats { rebuilt: true, flips: 0, relocated: 0 };
        let n = points.len();
        self.n = n;
        self.rect = Some(rect);
        // Morton order on a square grid over the rectangle; ties broken by id (deterministic).
        let scale = 65_535.0 / rect.width.max(rect.height);
        let mut keyed: Vec<u64> = points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let qx = (p.x * scale).clamp(0.0, 65_535.0) as u32;
                let qy = (p.y * scale).clamp(0.0, 65_535.0) as u32;
                (u64::from(morton(qx, qy)) << 32) | i as u64
            })
            .collect();
        keyed.sort_unstable();
        self.ext_of_int.clear();
        self.ext_of_int.extend(keyed.iter().map(|k| GeneratorId::new(*k as u32 as usize)));
        self.int_of_ext.clear();
        self.int_of_ext.resize(n, VertexId::default());
        for (k, &e) in self.ext_of_int.iter().enumerate() {
            self.int_of_ext[e.index()] = VertexId::new(k);
        }
        self.pos.clear();
        self.pos.extend(self.ext_of_int.iter().map(|&e| points[e.index()]));
        let c = Vec2::new(0.5 * rect.width, 0.5 * rect.height);
        let d = 10.0 * (rect.width + rect.height);
        for off in [(d, 0.0), (0.0, d), (-d, 0.0), (0.0, -d)] {
            self.pos.push(Vec2::new(c.x + off.0, c.y + off.1));
        }
        let sites: Vec<Site> =
            self.pos.iter().enumerate().map(|(i, p)| Site { pos: Point2::new(p.x, p.y), id: i as u32 }).collect();
        let dt = DelaunayTriangulation::<Site>::bulk_load(sites)?;
        missing.clear();
        if dt.num_vertices() < n + GHOSTS {
            // Of each group of coincident generators the smallest id stays and the others are
            // reported (as the cell pass does for near-coincident pairs), whichever one `spade`
            // kept: a kept value and a fresh one then move the same generators apart.
            coincident_but_smallest(points, missing);
            if missing.is_empty() {
                // spade merged points that are not bit-equal: report the ones it dropped.
                let mut seen = vec![false; n + GHOSTS];
                for v in dt.vertices() {
                    seen[v.data().id as usize] = true;
                }
                missing.extend((0..n).filter(|&k| !seen[k]).map(|k| self.ext_of_int[k]));
                missing.sort_unstable();
            }
            return Ok(Update::Merged);
        }
        // Triangles sorted by their lowest vertex; half-edge k of a triangle is spade's k-th
        // adjacent edge of that face.
        let mut faces: Vec<SpadeFace> = dt
            .inner_faces()
            .map(|f| {
                let es = f.adjacent_edges();
                let vs = es.map(|e| e.from().data().id);
                (vs[0].min(vs[1]).min(vs[2]), vs, es.map(|e| (e.fix().index(), e.rev().fix().index())))
            })
            .collect();
        faces.sort_unstable();
        self.tri.clear();
        self.tri.reserve(3 * faces.len());
        self.twin.clear();
        self.twin.resize(3 * faces.len(), Twin::NONE);
        let mut of_spade_edge = vec![Twin::NONE; dt.num_directed_edges()];
        for (t, (_, vs, es)) in faces.iter().enumerate() {
            self.tri.extend(vs.iter().map(|&v| VertexId::new(v as usize)));
            for (k, &(e, _)) in es.iter().enumerate() {
                of_spade_edge[e] = Twin::some(HalfEdge::new(3 * t + k));
            }
        }
        for (t, (_, _, es)) in faces.iter().enumerate() {
            for (k, &(_, rev)) in es.iter().enumerate() {
                self.twin[3 * t + k] = of_spade_edge[rev];
            }
        }
        // Every vertex must leave some half-edge: checked below by tri[out_edge[v]] == v.
        self.out_edge.clear();
        self.out_edge.resize(n + GHOSTS, HalfEdge::default());
        for (e, &v) in self.tri.iter().enumerate() {
            self.out_edge[v.index()] = HalfEdge::new(e);
        }
        let complete = !self.tri.is_empty()
            && self.out_edge.iter().enumerate().all(|(v, &e)| self.tri[e.index()] == VertexId::new(v));
        if !complete || !self.all_ccw() {
            return Err(FollowerError::TriangulationIncomplete { vertices: n + GHOSTS });
        }
        self.valid = true;
        Ok(Update::Ready)
    }

    /// True when every triangle is strictly counter-clockwise (exact predicate).
    fn all_ccw(&self) -> bool {
        let pos = &self.pos;
        let ccw = |t: &[VertexId]| {
            t.chunks_exact(3).all(|t| {
                let [a, b, c] = [t[0], t[1], t[2]].map(|v| coord(pos[v.index()]));
                orient2d(a, b, c) > 0.0
            })
        };
        self.tri.par_chunks(3 * SCAN_CHUNK).with_min_len(min_split(self.n, 1)).all(ccw)
    }

    /// Lawson flips until every edge is locally Delaunay; returns the number of flips. The
    /// illegal edges are found first (in parallel for large meshes), then flipped one by one.
    fn legalize_all(&mut self) -> usize {
        let half_edges = self.tri.len();
        let chunks = half_edges.div_ceil(3 * SCAN_CHUNK);
        let mut candidates = std::mem::take(&mut self.candidates);
        candidates.resize_with(chunks, Vec::new);
        let me = &*self;
        let scan = |(k, found): (usize, &mut Vec<HalfEdge>)| {
            found.clear();
            found.reserve(64);
            let start = k * 3 * SCAN_CHUNK;
            for e in (start..(start + 3 * SCAN_CHUNK).min(half_edges)).map(HalfEdge::new) {
                if me.twin_of(e).is_some_and(|f| e < f) && me.illegal(e) {
                    found.push(e);
                }
            }
        };
        candidates.par_iter_mut().enumerate().with_min_len(min_split(self.n, 1)).for_each(scan);
        let mut flips = 0;
        for found in &mut candidates {
            for &e in found.iter() {
                flips += self.legalize(e);
            }
            headroom(found);
        }
        self.candidates = candidates;
        self.stack.reserve(256);
        headroom(&mut self.stack);
        flips
    }

    fn illegal(&self, e: HalfEdge) -> bool {
        let Some(f) = self.twin_of(e) else { return false };
        // Triangle (a, b, c) on the left of e = a → b; d opposite across it.
        incircle(self.from(e), self.from(e.next()), self.from(e.prev()), self.from(f.prev())) > 0.0
    }

    fn legalize(&mut self, start: HalfEdge) -> usize {
        self.stack.clear();
        self.stack.push(start);
        self.legalize_stack()
    }

    /// Sets `twin[h] = o` and, when `o` is some half-edge, `twin[o] = h`, for each pair.
    fn link(&mut self, pairs: &[(HalfEdge, Twin)]) {
        for &(h, o) in pairs {
            self.twin[h.index()] = o;
            if let Some(o) = o.get() {
                self.twin[o.index()] = Twin::some(h);
            }
        }
    }

    /// Makes the half-edges of each pair each other's twin.
    fn link_pairs(&mut self, pairs: &[(HalfEdge, HalfEdge)]) {
        for &(h, o) in pairs {
            self.twin[h.index()] = Twin::some(o);
            self.twin[o.index()] = Twin::some(h);
        }
    }

    /// Inserts vertex `q` on the edge of half-edge `h` (a → b in (a, b, c); its twin `f` is
    /// b → a in (b, a, d)): four triangles (b, c, q), (c, a, q), (a, d, q), (d, b, q) in the two
    /// old slots and the two `free` ones; their outer edges go on the stack.
    fn split_edge(&mut self, h: HalfEdge, f: HalfEdge, q: VertexId, free: [HalfEdge; 2]) {
        let (t, u) = (h.first(), f.first());
        let [t1, t2] = free;
        let (a, b, c, d) = (self.origin(h), self.origin(h.next()), self.origin(h.prev()), self.origin(f.prev()));
        let outer = [
            self.twin[h.next().index()],
            self.twin[h.prev().index()],
            self.twin[f.next().index()],
            self.twin[f.prev().index()],
        ];
        self.set_triangle(t, [b, c, q]);
        self.set_triangle(t1, [c, a, q]);
        self.set_triangle(u, [a, d, q]);
        self.set_triangle(t2, [d, b, q]);
        self.link(&[(t, outer[0]), (t1, outer[1]), (u, outer[2]), (t2, outer[3])]);
        self.link_pairs(&[(t.at(1), t1.at(2)), (t1.at(1), u.at(2)), (u.at(1), t2.at(2)), (t2.at(1), t.at(2))]);
        self.out_edge[q.index()] = t.at(2);
        self.out_edge[b.index()] = t;
        self.out_edge[c.index()] = t1;
        self.out_edge[a.index()] = u;
        self.out_edge[d.index()] = t2;
        self.stack.extend_from_slice(&[t, t1, u, t2]);
    }

    /// Flips the illegal edges on the stack (and those the flips make illegal) until it is empty.
    fn legalize_stack(&mut self) -> usize {
        let mut flips = 0;
        while let Some(e) = self.stack.pop() {
            if !self.illegal(e) {
                continue;
            }
            self.flip(e);
            flips += 1;
        }
        flips
    }

    /// Flips the edge of half-edge `e` (a → b, triangle a b c) and its twin (b → a, triangle
    /// b a d) into c → d, and pushes the four outer edges of the quad for re-checking. `e` must
    /// have a twin (callers check `illegal(e)` or flippability first).
    fn flip(&mut self, e: HalfEdge) {
        let f = self.twin_of(e).expect("only interior edges are flipped");
        let (t0, t1) = (e.first(), f.first());
        let (e1, e2, f1, f2) = (e.next(), e.prev(), f.next(), f.prev());
        let (a, b, c, d) = (self.origin(e), self.origin(e1), self.origin(e2), self.origin(f2));
        let outer = [self.twin[e2.index()], self.twin[f1.index()], self.twin[f2.index()], self.twin[e1.index()]];
        // New t0 = (c, a, d), new t1 = (d, b, c); slot 2 of each is the new diagonal.
        self.set_triangle(t0, [c, a, d]);
        self.set_triangle(t1, [d, b, c]);
        let slots = [t0, t0.at(1), t1, t1.at(1)];
        for (&h, &o) in slots.iter().zip(&outer) {
            self.twin[h.index()] = o;
            if let Some(o) = o.get() {
                self.twin[o.index()] = Twin::some(h);
            }
        }
        self.twin[t0.at(2).index()] = Twin::some(t1.at(2));
        self.twin[t1.at(2).index()] = Twin::some(t0.at(2));
        self.out_edge[c.index()] = t0;
        self.out_edge[a.index()] = t0.at(1);
        self.out_edge[d.index()] = t1;
        self.out_edge[b.index()] = t1.at(1);
        self.stack.extend_from_slice(&slots);
    }

    /// Vertex positions (generators, then ghosts).
    pub(crate) fn positions(&self) -> &[Vec2] {
        &self.pos
    }

    /// Vertices, three per triangle.
    pub(crate) fn triangles(&self) -> &[VertexId] {
        &self.tri
    }

    /// Opposite half-edges.
    pub(crate) fn twins(&self) -> &[Twin] {
        &self.twin
    }

    /// Generator of each internal vertex.
    pub(crate) fn ext_of_int(&self) -> &[GeneratorId] {
        &self.ext_of_int
    }

    /// Internal vertex of each generator.
    pub(crate) fn int_of_ext(&self) -> &[VertexId] {
        &self.int_of_ext
    }

    /// One half-edge leaving vertex `v`.
    #[inline]
    pub(crate) fn out_edge(&self, v: VertexId) -> HalfEdge {
        self.out_edge[v.index()]
    }

    /// How the last update went.
    pub(crate) fn stats(&self) -> TriangulationStats {
        self.stats
    }

    /// Rebuilds and repairs since creation.
    pub(crate) fn counts(&self) -> (usize, usize) {
        (self.rebuilds, self.repairs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Undirected edges in generator ids (ghosts keep their internal numbers).
    fn edges(t: &Triangulation) -> Vec<(usize, usize)> {
        let tri = t.triangles();
        let ext = |v: VertexId| t.ext_of_int().get(v.index()).map_or(v.index() + 1_000_000, |g| g.index());
        let mut v: Vec<(usize, usize)> = (0..tri.len())
            .map(HalfEdge::new)
            .map(|e| {
                let (a, b) = (ext(tri[e.index()]), ext(tri[e.next().index()]));
                (a.min(b), a.max(b))
            })
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    fn check_structure(t: &Triangulation) {
        let tri = t.triangles();
        for (e, &f) in t.twins().iter().enumerate() {
            let e = HalfEdge::new(e);
            let Some(f) = f.get() else { continue };
            assert_eq!(t.twins()[f.index()], Twin::some(e));
            assert_eq!(tri[e.index()], tri[f.next().index()]);
            assert_eq!(tri[e.next().index()], tri[f.index()]);
        }
        for v in (0..t.positions().len()).map(VertexId::new) {
            assert_eq!(tri[t.out_edge(v).index()], v);
        }
    }

    /// Triangulates `before`, then repairs to `after`; checks that the repair did not rebuild,
    /// that the mesh is consistent and that it has the edges of a fresh triangulation of
    /// `after`. Returns the repair's stats.
    fn repair_matches_a_fresh_one(rect: Rect, before: &[Vec2], after: &[Vec2]) -> TriangulationStats {
        let mut t = Triangulation::default();
        let mut missing = Vec::new();
        t.update(before, rect, &mut missing).unwrap();
        t.update(after, rect, &mut missing).unwrap();
        assert!(!t.stats().rebuilt, "{:?}", t.stats());
        check_structure(&t);
        let mut fresh = Triangulation::default();
        fresh.update(after, rect, &mut missing).unwrap();
        assert_eq!(edges(&t), edges(&fresh));
        t.stats()
    }

    #[test]
    fn repair_after_small_moves_equals_a_fresh_bulk_load() {
        let rect = Rect::new(10.0, 2.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut pts: Vec<Vec2> =
            (0..400).map(|_| Vec2::new(rng.random::<f64>() * 10.0, rng.random::<f64>() * 2.0)).collect();
        let mut kinetic = Triangulation::default();
        let mut missing = Vec::new();
        assert!(matches!(kinetic.update(&pts, rect, &mut missing).unwrap(), Update::Ready));
        let mut total_flips = 0;
        let mut relocated = 0;
        for step in 0..30 {
            // Small moves, and every fifth step large ones that turn triangles over.
            let size = if step % 5 == 4 { 0.2 } else { 0.01 };
            for p in &mut pts {
                let d = Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * size;
                *p = Vec2::new((p.x + d.x).clamp(0.0, 10.0), (p.y + d.y).clamp(0.0, 2.0));
            }
            assert!(matches!(kinetic.update(&pts, rect, &mut missing).unwrap(), Update::Ready));
            total_flips += kinetic.stats().flips;
            relocated += kinetic.stats().relocated;
            check_structure(&kinetic);
            let mut fresh = Triangulation::default();
            fresh.update(&pts, rect, &mut missing).unwrap();
            assert_eq!(edges(&kinetic), edges(&fresh), "random points are in general position");
        }
        let (rebuilds, repairs) = kinetic.counts();
        assert_eq!((rebuilds, repairs), (1, 30), "only the first update builds from scratch");
        assert!(total_flips > 0, "the moves change the triangulation");
        assert!(relocated > 0, "the large moves relocate vertices");
    }

    #[test]
    fn hundreds_of_relocations_in_a_large_mesh_are_repaired_not_rebuilt() {
        // 40 000 generators (relocation limit 1 250), 400 of which jump across the rectangle.
        let rect = Rect::new(40.0, 10.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let pts: Vec<Vec2> =
            (0..40_000).map(|_| Vec2::new(rng.random::<f64>() * 40.0, rng.random::<f64>() * 10.0)).collect();
        let mut moved = pts.clone();
        for k in 0..400 {
            moved[k * 97] = Vec2::new(rng.random::<f64>() * 40.0, rng.random::<f64>() * 10.0);
        }
        let stats = repair_matches_a_fresh_one(rect, &pts, &moved);
        assert!(stats.relocated > MAX_RELOCATED && stats.relocated <= max_relocated(40_000), "{stats:?}");
    }

    #[test]
    fn a_large_jump_relocates_the_vertex_instead_of_rebuilding() {
        let pts = [Vec2::new(0.2, 0.2), Vec2::new(0.8, 0.2), Vec2::new(0.5, 0.8), Vec2::new(0.5, 0.4)];
        let mut moved = pts;
        moved[3] = Vec2::new(0.5, 0.95); // crosses the edge between 0 … 2 and leaves its triangle
        assert!(repair_matches_a_fresh_one(Rect::new(1.0, 1.0), &pts, &moved).relocated >= 1);
    }

    #[test]
    fn jumps_across_a_band_of_thin_triangles_are_repaired() {
        // Generators squeezed against the left side (as followers outside the domain are),
        // then one of them jumps well inside, and another one jumps out.
        let rect = Rect::new(4.0, 1.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut pts: Vec<Vec2> = (0..300).map(|_| Vec2::new(rng.random::<f64>() * 4.0, rng.random::<f64>())).collect();
        for (k, p) in pts.iter_mut().take(40).enumerate() {
            *p = Vec2::new(1e-9 * (1.0 + k as f64 / 40.0), (k as f64 + 0.5) / 40.0);
        }
        let mut moved = pts.clone();
        moved[7] = Vec2::new(0.37, 0.41);
        moved[200] = Vec2::new(1.5e-9, 0.333);
        repair_matches_a_fresh_one(rect, &pts, &moved);
    }

    #[test]
    fn a_generator_on_the_chord_of_its_neighbours_is_relocated() {
        // Generator 1 lies on the bottom side between 0 and 2, and the segment from 3 to the
        // bottom ghost passes left of 0: no edge of its star can be flipped geometrically
        // (each flip would leave a flat or inverted triangle), only ears can be clipped.
        let pts = [Vec2::new(0.2, 0.0), Vec2::new(0.5, 0.0), Vec2::new(0.9, 0.0), Vec2::new(0.1, 0.3)];
        let mut moved = pts;
        moved[1] = Vec2::new(0.6, 0.9);
        assert!(repair_matches_a_fresh_one(Rect::new(1.0, 1.0), &pts, &moved).relocated >= 1);
    }

    #[test]
    fn generators_swapping_places_along_a_side_are_relocated() {
        // Two generators on the left side trade places (each moves onto the other's old
        // position, so both are held), in both id orders: inserting the first one before the
        // other one left would look like coincident generators.
        for (a, b) in [(1, 2), (2, 1)] {
            let mut pts = [Vec2::new(0.6, 0.5), Vec2::zeros(), Vec2::zeros(), Vec2::new(0.5, 0.1)];
            pts[a] = Vec2::new(0.0, 0.2);
            pts[b] = Vec2::new(0.0, 0.4);
            let mut moved = pts;
            moved.swap(a, b);
            assert!(repair_matches_a_fresh_one(Rect::new(1.0, 1.0), &pts, &moved).relocated >= 2);
        }
    }

    #[test]
    fn coincident_points_are_reported_missing() {
        let rect = Rect::new(1.0, 1.0);
        let pts = vec![Vec2::new(0.3, 0.3), Vec2::new(0.3, 0.3), Vec2::new(0.7, 0.6)];
        let mut t = Triangulation::default();
        let mut missing = Vec::new();
        assert!(matches!(t.update(&pts, rect, &mut missing).unwrap(), Update::Merged));
        assert_eq!(missing, [GeneratorId::new(1)]);
    }

    #[test]
    fn of_coincident_points_all_but_the_smallest_id_are_reported() {
        let rect = Rect::new(1.0, 1.0);
        let corner = Vec2::zeros();
        let pts = vec![
            Vec2::new(0.5, 0.5),
            Vec2::new(-0.0, 0.0),
            corner,
            Vec2::new(0.2, 0.7),
            corner,
            Vec2::new(0.5, 0.5),
            corner,
        ];
        let mut t = Triangulation::default();
        let mut missing = Vec::new();
        assert!(matches!(t.update(&pts, rect, &mut missing).unwrap(), Update::Merged));
        assert_eq!(missing, [2, 4, 5, 6].map(GeneratorId::new));
    }
}
