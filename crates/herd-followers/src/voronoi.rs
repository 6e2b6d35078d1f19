//! Voronoi coverage quantities of a point set in a rectangle (MATH.md §5.1–5.2).
//!
//! [`VoronoiCells::compute`] keeps a Delaunay triangulation of the generators plus four far
//! "ghost" points (so every real cell is bounded): `spade` bulk-loads it the first time, and
//! later calls repair the previous one with exact predicates (edge flips, relocation of the
//! few vertices whose triangles turned over); `spade` rebuilds it only when N or the rectangle
//! changes, in a degenerate case or beyond 256 relocations ([`crate::delaunay`]). The Voronoi
//! vertices are the triangles' circumcentres; each cell is clipped to the rectangle
//! (Sutherland–Hodgman, only for cells that cross it), and its mass, centroid and, on request,
//! the sparse block Jacobian ∂C/∂p follow from the boundary integrals over the Voronoi ridges
//! (each ridge is the segment between the circumcentres of the two triangles of a Delaunay
//! edge, clipped to the rectangle). Only pairs whose clipped ridge has positive length are
//! neighbours.
//!
//! The cell pass works in fixed chunks of generators, on the rayon pool from
//! [`crate::PARALLEL_MIN_GENERATORS`] on; each generator's results depend only on the triangulation,
//! so they are the same whatever the number of threads. All buffers are reused between calls:
//! a repaired step allocates nothing once warm; a rebuild allocates inside `spade`.
//!
//! The geometry it uses lives below it: the rectangle ([`crate::rect`]), clipping and
//! circumcentres (`polygon`), the cell integrals (`integrals`) and the thread policy
//! ([`crate::parallel`]).

use crate::buffers::{headroom, resize};
use crate::delaunay::{Triangulation, TriangulationStats, Update};
use crate::density::Density;
use crate::error::FollowerError;
use crate::homography::Mat2;
use crate::ids::{GeneratorId, VertexId};
use crate::integrals::{Mixture, NodeScratch, fan_quadrature, segment_moment, segment_moment_weighted, shoelace};
use crate::parallel::min_split;
use crate::polygon::{circumcenter, clip_segment, clip_to_rect};
use crate::rect::Rect;
use herd_core::Vec2;
use rayon::prelude::*;

/// Generators closer than this fraction of the rectangle diagonal count as coincident.
pub const COINCIDENT_FRACTION: f64 = 1e-10;
/// Coincident generators are moved apart by about this fraction of the diagonal.
pub const SEPARATION_FRACTION: f64 = 1e-7;
/// Ridges shorter than this fraction of the diagonal do not make two cells neighbours.
pub const RIDGE_FRACTION: f64 = 1e-12;
const MAX_SEPARATION_ROUNDS: usize = 8;
/// Generators per work chunk of the cell pass (fixed, so results never depend on threads).
const CHUNK: usize = 512;
/// The cells, neighbours and Jacobian blocks of one chunk of generators.
#[derive(Debug, Default)]
struct ChunkOut {
    cell_vertices: Vec<Vec2>,
    /// Neighbour generator ids, and the same neighbours as slots.
    neighbour: Vec<GeneratorId>,
    neighbour_slot: Vec<VertexId>,
    block: Vec<Mat2>,
    to_separate: Vec<GeneratorId>,
    massless: usize,
    // scratch
    poly: Vec<Vec2>,
    poly_tmp: Vec<Vec2>,
    /// Around the current vertex, counter-clockwise: left-triangle circumcentres and the
    /// far ends of the out-edges.
    ring_cc: Vec<Vec2>,
    ring_to: Vec<VertexId>,
    nodes: NodeScratch,
}

/// Clipped Voronoi cells of a point set in a [`Rect`], their masses and centroids, and the
/// sparse Jacobian ∂C/∂p. Reuse one value across steps: its buffers and its triangulation
/// are kept, and the triangulation is repaired rather than rebuilt (see [`crate::delaunay`]).
#[derive(Debug, Default)]
pub struct VoronoiCells {
    n: usize,
    rect: Option<Rect>,
    generators: Vec<Vec2>,
    area: Vec<f64>,
    mass: Vec<f64>,
    centroid: Vec<Vec2>,
    /// Per internal vertex (slot), inside its chunk: [cell start, cell length, row start, row
    /// length].
    meta: Vec<[u32; 4]>,
    // per-slot results of the cell pass, scattered to the per-id arrays afterwards
    area_s: Vec<f64>,
    mass_s: Vec<f64>,
    centroid_s: Vec<Vec2>,
    diag_s: Vec<Mat2>,
    chunks: Vec<ChunkOut>,
    diag: Vec<Mat2>,
    has_jacobian: bool,
    massless: usize,
    separated: usize,
    tri: Triangulation,
    // scratch
    circumcenter: Vec<Vec2>,
    to_separate: Vec<GeneratorId>,
}

/// What the cell pass of one chunk reads.
struct PassInput<'a> {
    tri: &'a Triangulation,
    circumcenter: &'a [Vec2],
    rect: Rect,
    n: usize,
    /// The Gaussian mixture and its rules; `None` for φ ≡ 1.
    mixture: Option<Mixture<'a>>,
    with_jacobian: bool,
}

/// The per-slot outputs of one chunk of the cell pass.
struct SlotOut<'a> {
    area: &'a mut [f64],
    mass: &'a mut [f64],
    centroid: &'a mut [Vec2],
    diag: &'a mut [Mat2],
    meta: &'a mut [[u32; 4]],
}

impl VoronoiCells {
    /// An empty solver.
    pub fn new() -> Self {
        Self::default()
    }

    /// Computes cells, masses and centroids of `points` (which must lie in the closed
    /// rectangle) for `density`, and ∂C/∂p when `with_jacobian`. Coincident generators are
    /// separated by a tiny deterministic offset first (see [`Self::generators`]): of each group
    /// of generators at one point (or closer than [`COINCIDENT_FRACTION`] of the diagonal) the
    /// smallest id stays and each other one moves by about [`SEPARATION_FRACTION`] of the
    /// diagonal in a direction set by its id, so each gets its own small cell. That depends
    /// only on `points`: a value that repairs its kept triangulation and a fresh one give the
    /// same generators and cells. After an error the value holds no cells (`len() == 0`)
    /// until the next successful computation.
    pub fn compute(
        &mut self,
        points: &[Vec2],
        rect: Rect,
        density: &Density,
        with_jacobian: bool,
    ) -> Result<(), FollowerError> {
        let result = self.compute_inner(points, rect, density, with_jacobian);
        if result.is_err() {
            self.n = 0;
            self.has_jacobian = false;
        }
        result
    }

    fn compute_inner(
        &mut self,
        points: &[Vec2],
        rect: Rect,
        density: &Density,
        with_jacobian: bool,
    ) -> Result<(), FollowerError> {
        if !(rect.width.is_finite() && rect.height.is_finite() && rect.width > 0.0 && rect.height > 0.0) {
            return Err(FollowerError::BadRectangle { width: rect.width, height: rect.height });
        }
        let n = points.len();
        if n == 0 {
            return Err(FollowerError::NoGenerators);
        }
        if n > crate::config::MAX_FOLLOWERS {
            return Err(FollowerError::TooMany(n));
        }
        for (index, p) in points.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite() && rect.contains(*p)) {
                return Err(FollowerError::GeneratorOutside {
                    index,
                    x: p.x,
                    y: p.y,
                    width: rect.width,
                    height: rect.height,
                });
            }
        }
        self.n = n;
        self.rect = Some(rect);
        self.has_jacobian = false;
        self.generators.clear();
        self.generators.extend_from_slice(points);
        self.separated = 0;
        let diag = rect.diagonal();
        for round in 0..=MAX_SEPARATION_ROUNDS {
            match self.tri.update(&self.generators, rect, &mut self.to_separate)? {
                Update::Merged => {}
                Update::Ready => {
                    if self.process(rect, density, with_jacobian) {
                        self.has_jacobian = with_jacobian;
                        return Ok(());
                    }
                }
            }
            if round == MAX_SEPARATION_ROUNDS {
                break;
            }
            // Move the flagged generators by a tiny deterministic offset and retry.
            let step = SEPARATION_FRACTION * diag * (round as f64 + 1.0);
            for &i in &self.to_separate {
                let angle = 2.399_963_229_728_653 * (i.index() as f64 + 7.0 * round as f64);
                let g = &mut self.generators[i.index()];
                let moved = *g + step * Vec2::new(angle.cos(), angle.sin());
                *g = Vec2::new(moved.x.clamp(0.0, rect.width), moved.y.clamp(0.0, rect.height));
                self.separated += 1;
            }
        }
        Err(FollowerError::Coincident { count: self.to_separate.len() })
    }

    /// The main pass. Returns false (and fills `to_separate`) when near-coincident generators
    /// were found, so the caller separates them and retries.
    fn process(&mut self, rect: Rect, density: &Density, with_jacobian: bool) -> bool {
        let n = self.n;
        // Voronoi vertices: the triangles' circumcentres.
        let (pos, tri) = (self.tri.positions(), self.tri.triangles());
        let faces = tri.len() / 3;
        self.circumcenter.resize(faces, Vec2::zeros());
        let circumcentres = |(k, out): (usize, &mut [Vec2])| {
            for (j, cc) in out.iter_mut().enumerate() {
                let t = 3 * (k * 4 * CHUNK + j);
                let [a, b, c] = [tri[t], tri[t + 1], tri[t + 2]].map(|v| pos[v.index()]);
                *cc = circumcenter(a, b, c);
            }
        };
        self.circumcenter.par_chunks_mut(4 * CHUNK).enumerate().with_min_len(min_split(n, 1)).for_each(circumcentres);
        resize(&mut self.area_s, n, 0.0);
        resize(&mut self.mass_s, n, 0.0);
        resize(&mut self.centroid_s, n, Vec2::zeros());
        resize(&mut self.meta, n, [0; 4]);
        resize(&mut self.diag_s, n, Mat2::zeros());
        let chunk_count = n.div_ceil(CHUNK);
        self.chunks.resize_with(chunk_count, ChunkOut::default);
        let mixture = match density {
            Density::Uniform => None,
            Density::GaussianMixture { components, rules } => Some(Mixture { components, rules }),
        };
        let input = PassInput { tri: &self.tri, circumcenter: &self.circumcenter, rect, n, mixture, with_jacobian };
        type Item<'a> = (
            usize,
            (
                (((&'a mut ChunkOut, &'a mut [f64]), &'a mut [f64]), &'a mut [Vec2]),
                (&'a mut [Mat2], &'a mut [[u32; 4]]),
            ),
        );
        let work = |(ci, ((((out, area), mass), centroid), (diag, meta))): Item<'_>| {
            process_chunk(&input, ci * CHUNK, out, SlotOut { area, mass, centroid, diag, meta });
        };
        self.chunks
            .par_iter_mut()
            .zip(self.area_s.par_chunks_mut(CHUNK))
            .zip(self.mass_s.par_chunks_mut(CHUNK))
            .zip(self.centroid_s.par_chunks_mut(CHUNK))
            .zip(self.diag_s.par_chunks_mut(CHUNK).zip(self.meta.par_chunks_mut(CHUNK)))
            .enumerate()
            .with_min_len(min_split(n, 1))
            .for_each(work);
        // Back to generator ids.
        resize(&mut self.area, n, 0.0);
        resize(&mut self.mass, n, 0.0);
        resize(&mut self.centroid, n, Vec2::zeros());
        resize(&mut self.diag, n, Mat2::zeros());
        for (k, &i) in self.tri.ext_of_int().iter().enumerate() {
            let i = i.index();
            self.area[i] = self.area_s[k];
            self.mass[i] = self.mass_s[k];
            self.centroid[i] = self.centroid_s[k];
            self.diag[i] = self.diag_s[k];
        }
        self.massless = self.chunks.iter().map(|c| c.massless).sum();
        self.to_separate.clear();
        for c in &self.chunks {
            self.to_separate.extend_from_slice(&c.to_separate);
        }
        if self.to_separate.is_empty() {
            true
        } else {
            self.to_separate.sort_unstable();
            self.to_separate.dedup();
            false
        }
    }

    /// Number of generators of the last computation.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True before the first computation.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The rectangle of the last computation.
    pub fn rect(&self) -> Option<Rect> {
        self.rect
    }

    /// The generators actually used (the input, except coincident ones moved apart).
    pub fn generators(&self) -> &[Vec2] {
        &self.generators
    }

    /// How many generator moves the last computation needed to separate coincident points.
    pub fn separated(&self) -> usize {
        self.separated
    }

    /// Cells whose Gaussian mass underflowed; they use the uniform centroid and Jacobian.
    pub fn massless_cells(&self) -> usize {
        self.massless
    }

    /// Cell areas.
    pub fn areas(&self) -> &[f64] {
        &self.area
    }

    /// Cell masses ∫φ (equal to the areas for a uniform density).
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }

    /// Cell centroids.
    pub fn centroids(&self) -> &[Vec2] {
        &self.centroid
    }

    /// The clipped cell of generator `i`, counter-clockwise (empty if `i` is out of range).
    pub fn cell(&self, i: usize) -> &[Vec2] {
        if i >= self.n {
            return &[];
        }
        let k = self.tri.int_of_ext()[i].index();
        let [s, l, _, _] = self.meta[k];
        &self.chunks[k / CHUNK].cell_vertices[s as usize..(s + l) as usize]
    }

    /// True when the last computation produced ∂C/∂p.
    pub fn has_jacobian(&self) -> bool {
        self.has_jacobian
    }

    /// The Voronoi neighbours of `i` (ridge of positive length) with the blocks ∂C_i/∂p_j,
    /// counter-clockwise. Empty without a Jacobian.
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = (usize, &Mat2)> + '_ {
        let k = if i < self.n { self.tri.int_of_ext()[i].index() } else { 0 };
        let (s, l) =
            if i < self.n && self.has_jacobian { (self.meta[k][2] as usize, self.meta[k][3] as usize) } else { (0, 0) };
        let chunk = self.chunks.get(k / CHUNK);
        let (neighbour, block) = match chunk {
            Some(c) if l > 0 => (&c.neighbour[s..s + l], &c.block[s..s + l]),
            _ => (&[][..], &[][..]),
        };
        neighbour.iter().zip(block).map(|(&j, b)| (j.index(), b))
    }

    /// Generator ids in storage order (the triangulation's Morton order): a law that visits
    /// the rows of ∂C/∂p ([`Self::neighbours`]) in this order reads the neighbour blocks
    /// sequentially. Empty when there are no cells.
    pub fn storage_order(&self) -> &[GeneratorId] {
        self.slot_ids()
    }

    /// Generator id of each slot (the processing order; equal to [`Self::storage_order`]).
    pub(crate) fn slot_ids(&self) -> &[GeneratorId] {
        let order = self.tri.ext_of_int();
        &order[..self.n.min(order.len())]
    }

    /// ∂C/∂p diagonal blocks by slot (empty without a Jacobian).
    pub(crate) fn slot_diagonal(&self) -> &[Mat2] {
        if self.has_jacobian { &self.diag_s[..self.n] } else { &[] }
    }

    /// Row `k` (a slot) of ∂C/∂p: neighbour slots and blocks (empty without a Jacobian).
    #[inline]
    pub(crate) fn slot_row(&self, k: usize) -> (&[VertexId], &[Mat2]) {
        if !self.has_jacobian {
            return (&[], &[]);
        }
        let [_, _, s, l] = self.meta[k];
        let c = &self.chunks[k / CHUNK];
        let (s, l) = (s as usize, l as usize);
        (&c.neighbour_slot[s..s + l], &c.block[s..s + l])
    }

    /// ∂C_i/∂p_i (zero without a Jacobian or out of range).
    pub fn jacobian_diagonal(&self, i: usize) -> Mat2 {
        if self.has_jacobian { self.diag.get(i).copied().unwrap_or_else(Mat2::zeros) } else { Mat2::zeros() }
    }

    /// ∂C_i/∂p_j for any pair (zero for non-neighbours).
    pub fn jacobian_block(&self, i: usize, j: usize) -> Mat2 {
        if i == j {
            return self.jacobian_diagonal(i);
        }
        self.neighbours(i).find(|(k, _)| *k == j).map(|(_, b)| *b).unwrap_or_else(Mat2::zeros)
    }

    /// Total number of neighbour blocks (twice the number of neighbour pairs).
    pub fn neighbour_block_count(&self) -> usize {
        if self.has_jacobian { self.chunks.iter().map(|c| c.neighbour.len()).sum() } else { 0 }
    }

    /// Whether the last computation rebuilt or repaired its triangulation, and how many flips.
    pub fn triangulation_stats(&self) -> TriangulationStats {
        self.tri.stats()
    }

    /// Triangulation rebuilds and repairs over this value's life.
    pub fn triangulation_counts(&self) -> (usize, usize) {
        self.tri.counts()
    }
}

/// The cell pass for the internal vertices (slots) `first .. first + slots.area.len()`,
/// compiled for the best instruction set the CPU has (`pulp`'s run-time dispatch: AVX2 on
/// x86-64 when present, so the density loops run four nodes per instruction). The code uses
/// no fused multiply-add, so every path gives the same bits.
#[inline(never)]
fn process_chunk(input: &PassInput<'_>, first: usize, out: &mut ChunkOut, slots: SlotOut<'_>) {
    pulp::Arch::new().dispatch(|| process_chunk_body(input, first, out, slots));
}

#[inline(always)]
fn process_chunk_body(input: &PassInput<'_>, first: usize, out: &mut ChunkOut, slots: SlotOut<'_>) {
    let PassInput { tri, circumcenter, rect, n, mixture, with_jacobian } = *input;
    let SlotOut { area: area_out, mass: mass_out, centroid: centroid_out, diag: diag_out, meta: meta_out } = slots;
    let diag = rect.diagonal();
    let coincident = COINCIDENT_FRACTION * diag;
    let ridge_min = RIDGE_FRACTION * diag;
    let (pos, tri_v, twin, ext) = (tri.positions(), tri.triangles(), tri.twins(), tri.ext_of_int());
    out.cell_vertices.clear();
    out.neighbour.clear();
    out.neighbour_slot.clear();
    out.block.clear();
    out.to_separate.clear();
    out.massless = 0;
    for scratch in [&mut out.ring_cc, &mut out.poly, &mut out.poly_tmp] {
        scratch.clear();
        scratch.reserve(RING_CAPACITY);
    }
    out.ring_to.clear();
    out.ring_to.reserve(RING_CAPACITY);
    for k in 0..area_out.len() {
        let i = first + k;
        let g = pos[i];
        let v = VertexId::new(i);
        // One walk around the vertex: left-triangle circumcentres (the cell, CCW) and the
        // neighbours. Half-edge e leaves i; the next one counter-clockwise is twin(prev(e)).
        // The right triangle of out-edge k is the left triangle of out-edge k − 1.
        out.ring_cc.clear();
        out.ring_to.clear();
        let e0 = tri.out_edge(v);
        let mut e = e0;
        loop {
            out.ring_cc.push(circumcenter[e.triangle()]);
            out.ring_to.push(tri_v[e.next().index()]);
            match twin[e.prev().index()].get() {
                Some(f) if f != e0 && out.ring_to.len() <= tri_v.len() => e = f,
                _ => break,
            }
        }
        out.poly.clear();
        out.poly.extend_from_slice(&out.ring_cc);
        clip_to_rect(&mut out.poly, &mut out.poly_tmp, rect);
        let cell_start = out.cell_vertices.len() as u32;
        let cell_len = out.poly.len() as u32;
        out.cell_vertices.extend_from_slice(&out.poly);
        let (area, c_uniform) = shoelace(&out.poly, g);
        area_out[k] = area;
        let (mass, centroid, uniform_cell) = match mixture {
            None => (area, c_uniform, true),
            Some(mixture) => {
                let (m, c) = fan_quadrature(&out.poly, g, mixture, &mut out.nodes);
                if m > 1e-300 && m.is_finite() && c.x.is_finite() && c.y.is_finite() {
                    (m, c, false)
                } else {
                    out.massless += 1;
                    (0.0, c_uniform, true)
                }
            }
        };
        mass_out[k] = mass;
        centroid_out[k] = centroid;
        // Ridges: Delaunay edges i → j with a clipped ridge of positive length.
        let row_start = out.neighbour.len() as u32;
        let mut d_ii = Mat2::zeros();
        let m = out.ring_to.len();
        let cell_mass = if uniform_cell { area } else { mass };
        // A cell of zero mass has no Jacobian rows (inv_mass is then not finite).
        let inv_mass = if cell_mass > 0.0 { 1.0 / cell_mass } else { f64::INFINITY };
        for r in 0..m {
            let j = out.ring_to[r].index();
            if j >= n {
                continue;
            }
            let (c_left, pj) = (out.ring_cc[r], pos[j]);
            let dij2 = (pj - g).norm_squared();
            if dij2 <= coincident * coincident {
                out.to_separate.push(ext[i].max(ext[j]));
                continue;
            }
            if !with_jacobian {
                continue;
            }
            let c_right = out.ring_cc[if r == 0 { m - 1 } else { r - 1 }];
            let Some((a, b)) = clip_segment(c_right, c_left, rect) else { continue };
            let len2 = (b - a).norm_squared();
            if len2 <= ridge_min * ridge_min {
                continue;
            }
            // The moments per unit ridge length; the block is moment · ℓ / (mass · d_ij), and
            // ℓ / d_ij = √(ℓ² / d_ij²) costs one square root per ridge.
            let (s_j, s_i) = if uniform_cell {
                // s(c, r) is affine in r: s(c, p_j) = s(c, p_i) − (ℓ/2)(a + b − 2c)(p_j − p_i)ᵀ.
                let s_i = segment_moment(a, b, 1.0, centroid, g);
                let s_j = s_i - (a + b - centroid * 2.0) * (pj - g).transpose() * 0.5;
                (s_j, s_i)
            } else {
                let mixture = mixture.expect("non-uniform cells exist only with quadrature rules");
                segment_moment_weighted(a, b, 1.0, centroid, pj, g, mixture, &mut out.nodes)
            };
            let inv = (len2 / dij2).sqrt() * inv_mass;
            if !inv.is_finite() {
                continue;
            }
            out.neighbour.push(ext[j]);
            out.neighbour_slot.push(VertexId::new(j));
            out.block.push(s_j * -inv);
            d_ii += s_i * inv;
        }
        meta_out[k] = [cell_start, cell_len, row_start, out.neighbour.len() as u32 - row_start];
        diag_out[k] = d_ii;
    }
    // Headroom, so that a later step with a few more cell vertices or ridges does not allocate.
    headroom(&mut out.cell_vertices);
    headroom(&mut out.neighbour);
    headroom(&mut out.neighbour_slot);
    headroom(&mut out.block);
}

/// Cell vertices per Voronoi cell that the walk scratch holds without growing.
const RING_CAPACITY: usize = 64;
