//! The Delaunay triangulation behind the Voronoi cells, kept from one coverage update to the
//! next and repaired instead of rebuilt.
//!
//! Followers move a few millimetres between two coverage updates, so the previous
//! triangulation is almost always still a valid triangulation of the moved points, and only a
//! handful of its edges stop being Delaunay. [`Triangulation::update`] therefore
//!
//! 1. moves the vertices and checks, with the exact `orient2d` predicate, that every triangle
//!    is still strictly counter-clockwise. The hull is the fixed square of four far "ghost"
//!    points around the rectangle (every generator lies inside it), so this check alone proves
//!    the moved mesh is still a triangulation of the same point set;
//! 2. restores the Delaunay property by Lawson edge flips driven by the exact `incircle`
//!    predicate (an illegal edge of a valid triangulation is always flippable, and the flips end
//!    at a Delaunay triangulation);
//! 3. falls back to `spade`'s bulk load whenever step 1 fails (a triangle inverted or became
//!    degenerate), on the first call, and when the point count or rectangle changes.
//!
//! The mesh is stored as flat half-edge arrays (three per triangle, `delaunator` style): half-edge
//! `e` runs from `tri[e]` to `tri[next(e)]` with its triangle on the left, and `twin[e]` is the
//! opposite half-edge. At each rebuild the vertices are renumbered along a Morton (Z-order)
//! curve and the triangles sorted by their lowest vertex, so that walking the mesh in vertex
//! order touches memory that is close together (the generators' own ids are random in space).
//! Internal vertex `k` is generator `external(k)`; the ghosts are `n .. n + 4`. All buffers are
//! reused; a repair allocates nothing once warm.

use crate::error::FollowerError;
use crate::voronoi::{Rect, min_split};
use herd_core::Vec2;
use rayon::prelude::*;
use robust::{Coord, incircle, orient2d};
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation as _};

/// Marks a half-edge on the hull (no twin).
pub(crate) const NONE: u32 = u32::MAX;

/// Generators one repair may relocate (remove and re-insert) before it rebuilds instead.
pub(crate) const MAX_RELOCATED: usize = 256;

/// Triangles per chunk of the parallel scans.
const SCAN_CHUNK: usize = 2048;

/// Number of ghost points appended after the generators.
pub(crate) const GHOSTS: usize = 4;

#[inline]
pub(crate) fn next(e: u32) -> u32 {
    if e % 3 == 2 { e - 2 } else { e + 1 }
}

#[inline]
pub(crate) fn prev(e: u32) -> u32 {
    if e.is_multiple_of(3) { e + 2 } else { e - 1 }
}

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

/// How the last [`Triangulation::update`] got its triangulation.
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
    /// Vertex positions: the generators, then the ghosts.
    pos: Vec<Vec2>,
    /// Three vertex ids per triangle, counter-clockwise.
    tri: Vec<u32>,
    /// Opposite half-edge, or [`NONE`] on the hull.
    twin: Vec<u32>,
    /// One half-edge leaving each vertex.
    out_edge: Vec<u32>,
    /// Generator id of each internal vertex (length n).
    ext_of_int: Vec<u32>,
    /// Internal vertex of each generator id (length n).
    int_of_ext: Vec<u32>,
    /// The generators' new positions in internal order (repair scratch).
    target: Vec<Vec2>,
    n: usize,
    rect: Option<Rect>,
    valid: bool,
    stack: Vec<u32>,
    /// Illegal edges found by the scan, per chunk of triangles.
    candidates: Vec<Vec<u32>>,
    /// Generator positions before the current repair.
    old: Vec<Vec2>,
    /// Generators held back for relocation by the current repair.
    held: Vec<u32>,
    stats: TriangulationStats,
    rebuilds: usize,
    repairs: usize,
}

/// What [`Triangulation::update`] found.
pub(crate) enum Update {
    /// The triangulation holds every generator.
    Ready,
    /// `spade` merged coincident generators: these ids are missing and must be moved apart.
    Merged,
}

impl Triangulation {
    /// Makes the triangulation the Delaunay triangulation of `points` (inside `rect`) and the
    /// ghosts, by repair when possible. On [`Update::Merged`] the missing generator ids are in
    /// `missing` and the triangulation is unusable until the next successful update.
    pub(crate) fn update(
        &mut self,
        points: &[Vec2],
        rect: Rect,
        missing: &mut Vec<u32>,
    ) -> Result<Update, FollowerError> {
        let n = points.len();
        if self.valid && self.n == n && self.rect == Some(rect) {
            let mut target = std::mem::take(&mut self.target);
            target.clear();
            target.extend(self.ext_of_int.iter().map(|&e| points[e as usize]));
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
    /// are held back, the rest is moved and made Delaunay, and each held-back vertex is then
    /// removed (flipped down to degree 3 and dissolved) and re-inserted at its target. Returns
    /// false (triangulation invalid, rebuild needed) only for degenerate cases or when more
    /// than [`MAX_RELOCATED`] vertices would need relocating.
    fn repair(&mut self, target: &[Vec2]) -> bool {
        let n = target.len();
        self.old.clear();
        self.old.extend_from_slice(&self.pos[..n]);
        self.pos[..n].copy_from_slice(target);
        self.held.clear();
        // The common case, checked by the (parallel) scan: nothing turned over.
        if !self.all_ccw() {
            loop {
                let before = self.held.len();
                self.collect_inverted();
                if self.held.len() == before {
                    break;
                }
                if self.held.len() > MAX_RELOCATED {
                    self.valid = false;
                    return false;
                }
                for k in before..self.held.len() {
                    let v = self.held[k] as usize;
                    self.pos[v] = self.old[v];
                }
            }
        }
        let mut flips = self.legalize_all();
        let mut held = std::mem::take(&mut self.held);
        for &v in &held {
            match self.relocate(v, target[v as usize]) {
                Some(f) => flips += f,
                None => {
                    self.held = held;
                    self.valid = false;
                    return false;
                }
            }
        }
        self.stats = TriangulationStats { rebuilt: false, flips, relocated: held.len() };
        held.clear();
        self.held = held;
        self.repairs += 1;
        true
    }

    /// Appends to `held` the moved generator vertices (not yet held) of every triangle that is
    /// not strictly counter-clockwise. Held vertices are back at their old positions, so a
    /// triangle stays bad only while one of its vertices is moved and not held.
    fn collect_inverted(&mut self) {
        let n = self.n as u32;
        for t in 0..self.tri.len() / 3 {
            let [a, b, c] = [self.tri[3 * t], self.tri[3 * t + 1], self.tri[3 * t + 2]];
            let p = |v: u32| coord(self.pos[v as usize]);
            if orient2d(p(a), p(b), p(c)) > 0.0 {
                continue;
            }
            for v in [a, b, c] {
                if v < n && self.pos[v as usize] != self.old[v as usize] && !self.held.contains(&v) {
                    self.held.push(v);
                }
            }
        }
    }

    /// Removes vertex `v` from the mesh and inserts it again at `to`, keeping the mesh
    /// Delaunay. Returns the number of flips, or None in a degenerate case.
    fn relocate(&mut self, v: u32, to: Vec2) -> Option<usize> {
        let mut flips = 0;
        // Flip the star of v down to three triangles.
        self.stack.clear();
        loop {
            let e0 = self.out_edge[v as usize];
            let mut e = e0;
            let mut degree = 0;
            let mut flippable = None;
            loop {
                degree += 1;
                let f = self.twin[e as usize];
                if f == NONE {
                    return None;
                }
                // e = v → w in (v, w, x); twin w → v in (w, v, y); flip gives (x, v, y), (y, w, x).
                let p = |h: u32| coord(self.pos[self.tri[h as usize] as usize]);
                let (w, x, y, vv) = (p(next(e)), p(prev(e)), p(prev(f)), p(e));
                if flippable.is_none() && orient2d(y, w, x) > 0.0 && orient2d(x, vv, y) > 0.0 {
                    flippable = Some(e);
                }
                e = self.twin[prev(e) as usize];
                if e == NONE {
                    return None; // a hull vertex (never a generator: the hull is the ghosts)
                }
                if e == e0 || degree > self.tri.len() {
                    break;
                }
            }
            if degree <= 3 {
                break;
            }
            self.flip(flippable?);
            flips += 1;
        }
        // Dissolve the three triangles (v, w0, w1), (v, w1, w2), (v, w2, w0) into (w0, w1, w2).
        let e0 = self.out_edge[v as usize];
        let e1 = self.twin[prev(e0) as usize];
        let e2 = self.twin[prev(e1) as usize];
        let (t0, t1, t2) = (e0 - e0 % 3, e1 - e1 % 3, e2 - e2 % 3);
        let (w0, w1, w2) = (self.tri[next(e0) as usize], self.tri[next(e1) as usize], self.tri[next(e2) as usize]);
        // Outer half-edges: w0 → w1 in t0 is next(e0); w1 → w2 in t1 is next(e1); w2 → w0 in t2.
        let outer = [self.twin[next(e0) as usize], self.twin[next(e1) as usize], self.twin[next(e2) as usize]];
        self.tri[t0 as usize..t0 as usize + 3].copy_from_slice(&[w0, w1, w2]);
        self.link(&[(t0, outer[0]), (t0 + 1, outer[1]), (t0 + 2, outer[2])]);
        self.out_edge[w0 as usize] = t0;
        self.out_edge[w1 as usize] = t0 + 1;
        self.out_edge[w2 as usize] = t0 + 2;
        // Slots t1 and t2 are free now (re-used by the insertion below): forget their edges.
        self.stack.retain(|&h| h / 3 != t1 / 3 && h / 3 != t2 / 3);
        self.stack.extend_from_slice(&[t0, t0 + 1, t0 + 2]);
        flips += self.legalize_stack();
        // Insert v at `to`: walk from a triangle next to w0 to the one holding `to`.
        self.pos[v as usize] = to;
        let q = coord(to);
        let mut t = self.out_edge[w0 as usize] / 3 * 3;
        let mut steps = 0;
        let (t, on_edge) = loop {
            steps += 1;
            if steps > self.tri.len() {
                return None;
            }
            let mut moved = false;
            let mut on_edge = None;
            for k in 0..3 {
                let h = t + (k + steps as u32) % 3;
                let p = |h: u32| coord(self.pos[self.tri[h as usize] as usize]);
                let o = orient2d(p(h), p(next(h)), q);
                if o < 0.0 {
                    let f = self.twin[h as usize];
                    if f == NONE {
                        return None;
                    }
                    t = f - f % 3;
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
            if self.twin[h as usize] == NONE {
                return None; // on the hull: cannot happen inside the ghost square
            }
            self.split_edge(h, v, [t1, t2]);
            return Some(flips + self.legalize_stack());
        }
        // Split (a, b, c) into (a, b, v), (b, c, v), (c, a, v) in slots t, t1, t2.
        let (a, b, c) = (self.tri[t as usize], self.tri[t as usize + 1], self.tri[t as usize + 2]);
        let outer = [self.twin[t as usize], self.twin[t as usize + 1], self.twin[t as usize + 2]];
        self.tri[t as usize..t as usize + 3].copy_from_slice(&[a, b, v]);
        self.tri[t1 as usize..t1 as usize + 3].copy_from_slice(&[b, c, v]);
        self.tri[t2 as usize..t2 as usize + 3].copy_from_slice(&[c, a, v]);
        self.link(&[
            (t, outer[0]),
            (t + 1, t1 + 2),
            (t + 2, t2 + 1),
            (t1, outer[1]),
            (t1 + 1, t2 + 2),
            (t1 + 2, t + 1),
            (t2, outer[2]),
            (t2 + 1, t + 2),
            (t2 + 2, t1 + 1),
        ]);
        self.out_edge[a as usize] = t;
        self.out_edge[b as usize] = t1;
        self.out_edge[c as usize] = t2;
        self.out_edge[v as usize] = t + 2;
        self.stack.extend_from_slice(&[t, t1, t2]);
        flips += self.legalize_stack();
        Some(flips)
    }

    fn rebuild(&mut self, points: &[Vec2], rect: Rect, missing: &mut Vec<u32>) -> Result<Update, FollowerError> {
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
        self.ext_of_int.extend(keyed.iter().map(|k| *k as u32));
        self.int_of_ext.clear();
        self.int_of_ext.resize(n, 0);
        for (k, &e) in self.ext_of_int.iter().enumerate() {
            self.int_of_ext[e as usize] = k as u32;
        }
        self.pos.clear();
        self.pos.extend(self.ext_of_int.iter().map(|&e| points[e as usize]));
        let c = Vec2::new(0.5 * rect.width, 0.5 * rect.height);
        let d = 10.0 * (rect.width + rect.height);
        for off in [(d, 0.0), (0.0, d), (-d, 0.0), (0.0, -d)] {
            self.pos.push(Vec2::new(c.x + off.0, c.y + off.1));
        }
        let sites: Vec<Site> =
            self.pos.iter().enumerate().map(|(i, p)| Site { pos: Point2::new(p.x, p.y), id: i as u32 }).collect();
        let dt = DelaunayTriangulation::<Site>::bulk_load(sites)
            .map_err(|e| FollowerError::Triangulation(format!("{e:?}")))?;
        missing.clear();
        if dt.num_vertices() < n + GHOSTS {
            let mut seen = vec![false; n + GHOSTS];
            for v in dt.vertices() {
                seen[v.data().id as usize] = true;
            }
            missing.extend((0..n).filter(|&k| !seen[k]).map(|k| self.ext_of_int[k]));
            missing.sort_unstable();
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
        self.twin.resize(3 * faces.len(), NONE);
        let mut of_spade_edge = vec![NONE; dt.num_directed_edges()];
        for (t, (_, vs, es)) in faces.iter().enumerate() {
            self.tri.extend_from_slice(vs);
            for (k, &(e, _)) in es.iter().enumerate() {
                of_spade_edge[e] = (3 * t + k) as u32;
            }
        }
        for (t, (_, _, es)) in faces.iter().enumerate() {
            for (k, &(_, rev)) in es.iter().enumerate() {
                self.twin[3 * t + k] = of_spade_edge[rev];
            }
        }
        self.out_edge.clear();
        self.out_edge.resize(n + GHOSTS, NONE);
        for (e, &v) in self.tri.iter().enumerate() {
            self.out_edge[v as usize] = e as u32;
        }
        if self.out_edge.contains(&NONE) || !self.all_ccw() {
            return Err(FollowerError::Triangulation("spade returned a triangulation that misses a vertex".into()));
        }
        self.valid = true;
        Ok(Update::Ready)
    }

    /// True when every triangle is strictly counter-clockwise (exact predicate).
    fn all_ccw(&self) -> bool {
        let pos = &self.pos;
        let ccw = |t: &[u32]| {
            t.chunks_exact(3).all(|t| {
                let [a, b, c] = [t[0], t[1], t[2]].map(|v| coord(pos[v as usize]));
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
        let scan = |(k, found): (usize, &mut Vec<u32>)| {
            found.clear();
            found.reserve(64);
            let start = k * 3 * SCAN_CHUNK;
            for e in start as u32..(start + 3 * SCAN_CHUNK).min(half_edges) as u32 {
                let f = me.twin[e as usize];
                if f != NONE && e < f && me.illegal(e) {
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
            crate::voronoi::headroom(found);
        }
        self.candidates = candidates;
        self.stack.reserve(256);
        crate::voronoi::headroom(&mut self.stack);
        flips
    }

    fn illegal(&self, e: u32) -> bool {
        let f = self.twin[e as usize];
        if f == NONE {
            return false;
        }
        let p = |h: u32| coord(self.pos[self.tri[h as usize] as usize]);
        // Triangle (a, b, c) on the left of e = a → b; d opposite across it.
        incircle(p(e), p(next(e)), p(prev(e)), p(prev(f))) > 0.0
    }

    fn legalize(&mut self, start: u32) -> usize {
        self.stack.clear();
        self.stack.push(start);
        self.legalize_stack()
    }

    /// Sets `twin[h] = o` and `twin[o] = h` for each pair (o may be [`NONE`]).
    fn link(&mut self, pairs: &[(u32, u32)]) {
        for &(h, o) in pairs {
            self.twin[h as usize] = o;
            if o != NONE {
                self.twin[o as usize] = h;
            }
        }
    }

    /// Inserts vertex `q` on the edge of half-edge `h` (a → b in (a, b, c), twin b → a in
    /// (b, a, d)): four triangles (b, c, q), (c, a, q), (a, d, q), (d, b, q) in the two old
    /// slots and the two `free` ones; their outer edges go on the stack.
    fn split_edge(&mut self, h: u32, q: u32, free: [u32; 2]) {
        let f = self.twin[h as usize];
        let (t, u) = (h - h % 3, f - f % 3);
        let [t1, t2] = free;
        let (a, b, c, d) =
            (self.tri[h as usize], self.tri[next(h) as usize], self.tri[prev(h) as usize], self.tri[prev(f) as usize]);
        let outer = [
            self.twin[next(h) as usize],
            self.twin[prev(h) as usize],
            self.twin[next(f) as usize],
            self.twin[prev(f) as usize],
        ];
        self.tri[t as usize..t as usize + 3].copy_from_slice(&[b, c, q]);
        self.tri[t1 as usize..t1 as usize + 3].copy_from_slice(&[c, a, q]);
        self.tri[u as usize..u as usize + 3].copy_from_slice(&[a, d, q]);
        self.tri[t2 as usize..t2 as usize + 3].copy_from_slice(&[d, b, q]);
        self.link(&[
            (t, outer[0]),
            (t1, outer[1]),
            (u, outer[2]),
            (t2, outer[3]),
            (t + 1, t1 + 2),
            (t1 + 1, u + 2),
            (u + 1, t2 + 2),
            (t2 + 1, t + 2),
        ]);
        self.out_edge[q as usize] = t + 2;
        self.out_edge[b as usize] = t;
        self.out_edge[c as usize] = t1;
        self.out_edge[a as usize] = u;
        self.out_edge[d as usize] = t2;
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
    /// b a d) into c → d, and pushes the four outer edges of the quad for re-checking.
    fn flip(&mut self, e: u32) {
        let f = self.twin[e as usize];
        let (t0, t1) = (e - e % 3, f - f % 3);
        let (e1, e2, f1, f2) = (next(e), prev(e), next(f), prev(f));
        let (a, b, c, d) = (self.tri[e as usize], self.tri[e1 as usize], self.tri[e2 as usize], self.tri[f2 as usize]);
        let outer = [self.twin[e2 as usize], self.twin[f1 as usize], self.twin[f2 as usize], self.twin[e1 as usize]];
        // New t0 = (c, a, d), new t1 = (d, b, c); slot 2 of each is the new diagonal.
        self.tri[t0 as usize..t0 as usize + 3].copy_from_slice(&[c, a, d]);
        self.tri[t1 as usize..t1 as usize + 3].copy_from_slice(&[d, b, c]);
        let slots = [t0, t0 + 1, t1, t1 + 1];
        for (&h, &o) in slots.iter().zip(&outer) {
            self.twin[h as usize] = o;
            if o != NONE {
                self.twin[o as usize] = h;
            }
        }
        self.twin[t0 as usize + 2] = t1 + 2;
        self.twin[t1 as usize + 2] = t0 + 2;
        self.out_edge[c as usize] = t0;
        self.out_edge[a as usize] = t0 + 1;
        self.out_edge[d as usize] = t1;
        self.out_edge[b as usize] = t1 + 1;
        self.stack.extend_from_slice(&slots);
    }

    /// Vertex positions (generators, then ghosts).
    pub(crate) fn positions(&self) -> &[Vec2] {
        &self.pos
    }

    /// Vertex ids, three per triangle.
    pub(crate) fn triangles(&self) -> &[u32] {
        &self.tri
    }

    /// Opposite half-edges.
    pub(crate) fn twins(&self) -> &[u32] {
        &self.twin
    }

    /// Generator id of each internal vertex.
    pub(crate) fn ext_of_int(&self) -> &[u32] {
        &self.ext_of_int
    }

    /// Internal vertex of each generator id.
    pub(crate) fn int_of_ext(&self) -> &[u32] {
        &self.int_of_ext
    }

    /// One half-edge leaving vertex `v`.
    #[inline]
    pub(crate) fn out_edge(&self, v: usize) -> u32 {
        self.out_edge[v]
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
    fn edges(t: &Triangulation) -> Vec<(u32, u32)> {
        let tri = t.triangles();
        let ext = |v: u32| t.ext_of_int().get(v as usize).copied().unwrap_or(v + 1_000_000);
        let mut v: Vec<(u32, u32)> = (0..tri.len() as u32)
            .map(|e| {
                let (a, b) = (ext(tri[e as usize]), ext(tri[next(e) as usize]));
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
            let e = e as u32;
            if f == NONE {
                continue;
            }
            assert_eq!(t.twins()[f as usize], e);
            assert_eq!(tri[e as usize], tri[next(f) as usize]);
            assert_eq!(tri[next(e) as usize], tri[f as usize]);
        }
        for v in 0..t.positions().len() {
            assert_eq!(tri[t.out_edge(v) as usize] as usize, v);
        }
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
    fn a_large_jump_relocates_the_vertex_instead_of_rebuilding() {
        let rect = Rect::new(1.0, 1.0);
        let mut pts = vec![Vec2::new(0.2, 0.2), Vec2::new(0.8, 0.2), Vec2::new(0.5, 0.8), Vec2::new(0.5, 0.4)];
        let mut t = Triangulation::default();
        let mut missing = Vec::new();
        t.update(&pts, rect, &mut missing).unwrap();
        pts[3] = Vec2::new(0.5, 0.95); // crosses the edge between 0 … 2 and leaves its triangle
        t.update(&pts, rect, &mut missing).unwrap();
        assert!(!t.stats().rebuilt);
        assert!(t.stats().relocated >= 1);
        check_structure(&t);
        let mut fresh = Triangulation::default();
        fresh.update(&pts, rect, &mut missing).unwrap();
        assert_eq!(edges(&t), edges(&fresh));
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
        let mut t = Triangulation::default();
        let mut missing = Vec::new();
        t.update(&pts, rect, &mut missing).unwrap();
        pts[7] = Vec2::new(0.37, 0.41);
        pts[200] = Vec2::new(1.5e-9, 0.333);
        t.update(&pts, rect, &mut missing).unwrap();
        assert!(!t.stats().rebuilt, "{:?}", t.stats());
        check_structure(&t);
        let mut fresh = Triangulation::default();
        fresh.update(&pts, rect, &mut missing).unwrap();
        assert_eq!(edges(&t), edges(&fresh));
    }

    #[test]
    fn coincident_points_are_reported_missing() {
        let rect = Rect::new(1.0, 1.0);
        let pts = vec![Vec2::new(0.3, 0.3), Vec2::new(0.3, 0.3), Vec2::new(0.7, 0.6)];
        let mut t = Triangulation::default();
        let mut missing = Vec::new();
        assert!(matches!(t.update(&pts, rect, &mut missing).unwrap(), Update::Merged));
        assert_eq!(missing.len(), 1);
    }
}
