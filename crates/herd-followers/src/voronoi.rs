//! Voronoi coverage quantities of a point set in a rectangle (MATH.md §5.1–5.2).
//!
//! [`VoronoiCells::compute`] bulk-loads a `spade` Delaunay triangulation of the generators
//! plus four far "ghost" points (so every real cell is bounded), takes the Voronoi vertices as
//! face circumcentres, clips each cell to the rectangle (Sutherland–Hodgman, only for cells
//! that cross it), and computes mass, centroid and, on request, the sparse block Jacobian
//! ∂C/∂p from the boundary integrals over the Voronoi ridges (each ridge is the segment between
//! the circumcentres of the two faces of a Delaunay edge, clipped to the rectangle). Only pairs
//! whose clipped ridge has positive length are neighbours.
//!
//! All output buffers are reused between calls; the only per-call allocation is the
//! triangulation spade builds.

use crate::density::{Density, GaussianComponent, QuadratureRules, gaussian_value};
use crate::error::FollowerError;
use crate::homography::Mat2;
use herd_core::Vec2;
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

/// The axis-aligned rectangle `[0, width] × [0, height]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Side along u, metres.
    pub width: f64,
    /// Side along v, metres.
    pub height: f64,
}

impl Rect {
    /// A rectangle; sides are checked by [`VoronoiCells::compute`].
    pub fn new(width: f64, height: f64) -> Self {
        Self { width, height }
    }

    /// Width × height.
    pub fn area(&self) -> f64 {
        self.width * self.height
    }

    /// Length of the diagonal.
    pub fn diagonal(&self) -> f64 {
        self.width.hypot(self.height)
    }

    /// True when `p` lies in the closed rectangle.
    #[inline]
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= 0.0 && p.x <= self.width && p.y >= 0.0 && p.y <= self.height
    }

    /// `p` clipped into the open rectangle, `margin` away from the sides (capped at a quarter
    /// of each side).
    #[inline]
    pub fn clip_open(&self, p: Vec2, margin: f64) -> Vec2 {
        let mx = margin.min(0.25 * self.width);
        let my = margin.min(0.25 * self.height);
        Vec2::new(p.x.clamp(mx, self.width - mx), p.y.clamp(my, self.height - my))
    }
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

/// Generators closer than this fraction of the rectangle diagonal count as coincident.
pub const COINCIDENT_FRACTION: f64 = 1e-10;
/// Coincident generators are moved apart by about this fraction of the diagonal.
pub const SEPARATION_FRACTION: f64 = 1e-7;
/// Ridges shorter than this fraction of the diagonal do not make two cells neighbours.
pub const RIDGE_FRACTION: f64 = 1e-12;
const MAX_SEPARATION_ROUNDS: usize = 8;

/// Clipped Voronoi cells of a point set in a [`Rect`], their masses and centroids, and the
/// sparse Jacobian ∂C/∂p. Reuse one value across steps: its buffers are kept.
#[derive(Debug, Default)]
pub struct VoronoiCells {
    n: usize,
    rect: Option<Rect>,
    generators: Vec<Vec2>,
    area: Vec<f64>,
    mass: Vec<f64>,
    centroid: Vec<Vec2>,
    /// Per generator: [cell start, cell length, row start, row length].
    meta: Vec<[u32; 4]>,
    /// Generator ids in processing (storage) order.
    order: Vec<u32>,
    cell_vertices: Vec<Vec2>,
    neighbour: Vec<u32>,
    block: Vec<Mat2>,
    diag: Vec<Mat2>,
    has_jacobian: bool,
    massless: usize,
    separated: usize,
    // scratch
    circumcenter: Vec<Vec2>,
    poly: Vec<Vec2>,
    poly_tmp: Vec<Vec2>,
    ring: Vec<(Vec2, u32, Vec2)>,
    flagged: Vec<bool>,
    to_separate: Vec<u32>,
}

impl VoronoiCells {
    /// An empty solver.
    pub fn new() -> Self {
        Self::default()
    }

    /// Computes cells, masses and centroids of `points` (which must lie in the closed
    /// rectangle) for `density`, and ∂C/∂p when `with_jacobian`. Coincident generators are
    /// separated by a tiny deterministic offset first (see [`Self::generators`]).
    pub fn compute(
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
        self.flagged.clear();
        self.flagged.resize(n, false);
        let diag = rect.diagonal();
        for round in 0..=MAX_SEPARATION_ROUNDS {
            let tri = self.triangulate(rect)?;
            self.to_separate.clear();
            if tri.num_vertices() < n + 4 {
                // spade merged duplicates: find the generators that are missing.
                self.flagged.iter_mut().for_each(|f| *f = true);
                for v in tri.vertices() {
                    if let Some(f) = self.flagged.get_mut(v.data().id as usize) {
                        *f = false;
                    }
                }
                for (i, f) in self.flagged.iter_mut().enumerate() {
                    if *f {
                        self.to_separate.push(i as u32);
                        *f = false;
                    }
                }
            } else if self.process(&tri, rect, density, with_jacobian) {
                self.has_jacobian = with_jacobian;
                return Ok(());
            }
            if round == MAX_SEPARATION_ROUNDS {
                break;
            }
            // Move the flagged generators by a tiny deterministic offset and retry.
            let step = SEPARATION_FRACTION * diag * (round as f64 + 1.0);
            for &i in &self.to_separate {
                let angle = 2.399_963_229_728_653 * (i as f64 + 7.0 * round as f64);
                let g = &mut self.generators[i as usize];
                let moved = *g + step * Vec2::new(angle.cos(), angle.sin());
                *g = Vec2::new(moved.x.clamp(0.0, rect.width), moved.y.clamp(0.0, rect.height));
                self.separated += 1;
            }
        }
        Err(FollowerError::Coincident { count: self.to_separate.len() })
    }

    fn triangulate(&self, rect: Rect) -> Result<DelaunayTriangulation<Site>, FollowerError> {
        let n = self.generators.len();
        let mut sites = Vec::with_capacity(n + 4);
        sites
            .extend(self.generators.iter().enumerate().map(|(i, p)| Site { pos: Point2::new(p.x, p.y), id: i as u32 }));
        let c = Vec2::new(0.5 * rect.width, 0.5 * rect.height);
        let d = 10.0 * (rect.width + rect.height);
        for (k, off) in [(d, 0.0), (0.0, d), (-d, 0.0), (0.0, -d)].into_iter().enumerate() {
            sites.push(Site { pos: Point2::new(c.x + off.0, c.y + off.1), id: (n + k) as u32 });
        }
        DelaunayTriangulation::<Site>::bulk_load(sites).map_err(|e| FollowerError::Triangulation(format!("{e:?}")))
    }

    /// The main pass. Returns false (and fills `to_separate`) when near-coincident generators
    /// were found, so the caller separates them and retries.
    fn process(
        &mut self,
        tri: &DelaunayTriangulation<Site>,
        rect: Rect,
        density: &Density,
        with_jacobian: bool,
    ) -> bool {
        let n = self.n;
        let diag = rect.diagonal();
        let coincident = COINCIDENT_FRACTION * diag;
        let ridge_min = RIDGE_FRACTION * diag;
        self.circumcenter.clear();
        self.circumcenter.resize(tri.num_all_faces(), Vec2::zeros());
        for f in tri.inner_faces() {
            let [a, b, c] = f.vertices().map(|v| {
                let p = v.data().pos;
                Vec2::new(p.x, p.y)
            });
            self.circumcenter[f.fix().index()] = circumcenter(a, b, c);
        }
        resize(&mut self.area, n, 0.0);
        resize(&mut self.mass, n, 0.0);
        resize(&mut self.centroid, n, Vec2::zeros());
        resize(&mut self.meta, n, [0; 4]);
        self.order.clear();
        resize(&mut self.diag, n, Mat2::zeros());
        self.cell_vertices.clear();
        self.neighbour.clear();
        self.block.clear();
        self.massless = 0;
        let (components, rules) = match density {
            Density::Uniform => (&[][..], None),
            Density::GaussianMixture { components, rules } => (&components[..], Some(rules)),
        };
        for v in tri.vertices() {
            let i = v.data().id as usize;
            if i >= n {
                continue;
            }
            let g = Vec2::new(v.data().pos.x, v.data().pos.y);
            // One walk around the vertex: left-face circumcentres (the cell, CCW) and the
            // neighbours. The right face of out-edge k is the left face of out-edge k − 1.
            self.poly.clear();
            self.ring.clear();
            for e in v.out_edges() {
                let cc = self.circumcenter[e.face().fix().index()];
                self.poly.push(cc);
                let to = *e.to().data();
                self.ring.push((cc, to.id, Vec2::new(to.pos.x, to.pos.y)));
            }
            clip_to_rect(&mut self.poly, &mut self.poly_tmp, rect);
            let cell_start = self.cell_vertices.len() as u32;
            let cell_len = self.poly.len() as u32;
            self.order.push(i as u32);
            self.cell_vertices.extend_from_slice(&self.poly);
            let (area, c_uniform) = shoelace(&self.poly, g);
            self.area[i] = area;
            let (mass, centroid, uniform_cell) = match rules {
                None => (area, c_uniform, true),
                Some(r) => {
                    let (m, c) = fan_quadrature(&self.poly, g, components, r);
                    if m > 1e-300 && m.is_finite() && c.x.is_finite() && c.y.is_finite() {
                        (m, c, false)
                    } else {
                        self.massless += 1;
                        (0.0, c_uniform, true)
                    }
                }
            };
            self.mass[i] = mass;
            self.centroid[i] = centroid;
            // Ridges: Delaunay edges i → j with a clipped ridge of positive length.
            let row_start = self.neighbour.len() as u32;
            let mut d_ii = Mat2::zeros();
            let m = self.ring.len();
            for k in 0..m {
                let (c_left, j, pj) = self.ring[k];
                let j = j as usize;
                if j >= n {
                    continue;
                }
                let dij = (pj - g).norm();
                if dij <= coincident {
                    self.to_separate.push(i.max(j) as u32);
                    continue;
                }
                if !with_jacobian {
                    continue;
                }
                let c_right = self.ring[(k + m - 1) % m].0;
                let Some((a, b)) = clip_segment(c_right, c_left, rect) else { continue };
                let len = (b - a).norm();
                if len <= ridge_min {
                    continue;
                }
                let (s_j, s_i, denom) = if uniform_cell {
                    // s(c, r) is affine in r: s(c, p_j) = s(c, p_i) − (ℓ/2)(a + b − 2c)(p_j − p_i)ᵀ.
                    let s_i = segment_moment(a, b, len, centroid, g);
                    let s_j = s_i - (a + b - centroid * 2.0) * (pj - g).transpose() * (0.5 * len);
                    (s_j, s_i, area * dij)
                } else {
                    let r = rules.expect("non-uniform cells exist only with quadrature rules");
                    let (sj, si) = segment_moment_weighted(a, b, len, centroid, pj, g, components, r);
                    (sj, si, mass * dij)
                };
                if denom.is_nan() || denom <= 0.0 {
                    continue;
                }
                let inv = 1.0 / denom;
                self.neighbour.push(j as u32);
                self.block.push(s_j * -inv);
                d_ii += s_i * inv;
            }
            self.meta[i] = [cell_start, cell_len, row_start, self.neighbour.len() as u32 - row_start];
            self.diag[i] = d_ii;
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
        let [s, l, _, _] = self.meta[i];
        &self.cell_vertices[s as usize..(s + l) as usize]
    }

    /// True when the last computation produced ∂C/∂p.
    pub fn has_jacobian(&self) -> bool {
        self.has_jacobian
    }

    /// The Voronoi neighbours of `i` (ridge of positive length) with the blocks ∂C_i/∂p_j,
    /// counter-clockwise. Empty without a Jacobian.
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = (usize, &Mat2)> + '_ {
        let (s, l) =
            if i < self.n && self.has_jacobian { (self.meta[i][2] as usize, self.meta[i][3] as usize) } else { (0, 0) };
        self.neighbour[s..s + l].iter().zip(&self.block[s..s + l]).map(|(&j, b)| (j as usize, b))
    }

    /// Generator ids in storage order: iterating rows in this order reads the neighbour
    /// blocks sequentially (used by the laws for cache locality).
    pub fn storage_order(&self) -> &[u32] {
        &self.order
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
        if self.has_jacobian { self.neighbour.len() } else { 0 }
    }
}

fn resize<T: Clone>(v: &mut Vec<T>, n: usize, value: T) {
    v.clear();
    v.resize(n, value);
}

#[inline]
fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Circumcentre of a triangle, in coordinates relative to `a` for accuracy.
#[inline]
pub(crate) fn circumcenter(a: Vec2, b: Vec2, c: Vec2) -> Vec2 {
    let (b, c) = (b - a, c - a);
    let d = 2.0 * cross(b, c);
    if d == 0.0 {
        return a + (b + c) / 3.0;
    }
    let (b2, c2) = (b.norm_squared(), c.norm_squared());
    a + Vec2::new(c.y * b2 - b.y * c2, b.x * c2 - c.x * b2) / d
}

/// Sutherland–Hodgman clip of a convex CCW polygon to the rectangle, in place.
fn clip_to_rect(poly: &mut Vec<Vec2>, tmp: &mut Vec<Vec2>, rect: Rect) {
    if poly.iter().all(|p| rect.contains(*p)) {
        return;
    }
    let planes: [(Vec2, f64); 4] = [
        (Vec2::new(1.0, 0.0), 0.0),
        (Vec2::new(-1.0, 0.0), rect.width),
        (Vec2::new(0.0, 1.0), 0.0),
        (Vec2::new(0.0, -1.0), rect.height),
    ];
    for (nrm, off) in planes {
        // inside: nrm · p + off >= 0
        tmp.clear();
        let m = poly.len();
        if m == 0 {
            return;
        }
        for k in 0..m {
            let cur = poly[k];
            let prev = poly[(k + m - 1) % m];
            let dc = nrm.dot(&cur) + off;
            let dp = nrm.dot(&prev) + off;
            if dc >= 0.0 {
                if dp < 0.0 {
                    tmp.push(intersect(prev, cur, dp, dc, nrm, off));
                }
                tmp.push(cur);
            } else if dp >= 0.0 {
                tmp.push(intersect(prev, cur, dp, dc, nrm, off));
            }
        }
        std::mem::swap(poly, tmp);
    }
}

#[inline]
fn intersect(prev: Vec2, cur: Vec2, dp: f64, dc: f64, nrm: Vec2, off: f64) -> Vec2 {
    let mut q = prev + (cur - prev) * (dp / (dp - dc));
    // Snap exactly onto the clipping line.
    if nrm.x != 0.0 {
        q.x = off.abs() * (if nrm.x < 0.0 { 1.0 } else { 0.0 });
    } else {
        q.y = off.abs() * (if nrm.y < 0.0 { 1.0 } else { 0.0 });
    }
    q
}

/// Liang–Barsky clip of the segment `[p, q]` to the rectangle.
fn clip_segment(p: Vec2, q: Vec2, rect: Rect) -> Option<(Vec2, Vec2)> {
    if rect.contains(p) && rect.contains(q) {
        return Some((p, q));
    }
    let d = q - p;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (den, num) in [(-d.x, p.x), (d.x, rect.width - p.x), (-d.y, p.y), (d.y, rect.height - p.y)] {
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let a = p + d * t0;
    let b = p + d * t1;
    let clamp = |v: Vec2| Vec2::new(v.x.clamp(0.0, rect.width), v.y.clamp(0.0, rect.height));
    Some((clamp(a), clamp(b)))
}

/// Area and centroid of a CCW polygon (shoelace, relative to `origin`).
pub(crate) fn shoelace(poly: &[Vec2], origin: Vec2) -> (f64, Vec2) {
    let m = poly.len();
    let (mut a2, mut c) = (0.0, Vec2::zeros());
    for k in 0..m {
        let a = poly[k] - origin;
        let b = poly[(k + 1) % m] - origin;
        let cr = cross(a, b);
        a2 += cr;
        c += (a + b) * cr;
    }
    if a2 > 0.0 { (0.5 * a2, origin + c / (3.0 * a2)) } else { (0.0, origin) }
}

/// Mass and centroid over the fan triangulation (origin, v_k, v_{k+1}) of a convex polygon.
fn fan_quadrature(poly: &[Vec2], origin: Vec2, comps: &[GaussianComponent], rules: &QuadratureRules) -> (f64, Vec2) {
    let m = poly.len();
    let (mut mass, mut first) = (0.0, Vec2::zeros());
    for k in 0..m {
        let a = poly[k] - origin;
        let b = poly[(k + 1) % m] - origin;
        let area = 0.5 * cross(a, b);
        if area <= 0.0 {
            continue;
        }
        for &(bc, w) in &rules.triangle {
            let rel = a * bc[1] + b * bc[2];
            let f = area * w * gaussian_value(comps, origin + rel);
            mass += f;
            first += rel * f;
        }
    }
    (mass, origin + first / mass)
}

/// `∫_{[a,b]} (q − c)(q − r)ᵀ dq` exactly (uniform density).
#[inline]
fn segment_moment(a: Vec2, b: Vec2, len: f64, c: Vec2, r: Vec2) -> Mat2 {
    let (ac, bc, ar, br) = (a - c, b - c, a - r, b - r);
    (ac * ar.transpose() * 2.0 + ac * br.transpose() + bc * ar.transpose() + bc * br.transpose() * 2.0) * (len / 6.0)
}

/// `∫_{[a,b]} φ (q − c)(q − r)ᵀ dq` for r = `rj` and r = `ri`, by Gauss–Legendre.
#[inline]
fn segment_moment_weighted(
    a: Vec2,
    b: Vec2,
    len: f64,
    c: Vec2,
    rj: Vec2,
    ri: Vec2,
    comps: &[GaussianComponent],
    rules: &QuadratureRules,
) -> (Mat2, Mat2) {
    let (mut sj, mut si) = (Mat2::zeros(), Mat2::zeros());
    for &(t, w) in &rules.edge {
        let q = a + (b - a) * t;
        let f = w * gaussian_value(comps, q);
        let qc = (q - c) * f;
        sj += qc * (q - rj).transpose();
        si += qc * (q - ri).transpose();
    }
    (sj * len, si * len)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_clip_and_polygon_clip_agree_on_a_simple_case() {
        let r = Rect::new(2.0, 1.0);
        let (a, b) = clip_segment(Vec2::new(-1.0, 0.5), Vec2::new(3.0, 0.5), r).unwrap();
        assert_eq!((a, b), (Vec2::new(0.0, 0.5), Vec2::new(2.0, 0.5)));
        assert!(clip_segment(Vec2::new(-1.0, 2.0), Vec2::new(3.0, 2.0), r).is_none());
        let mut poly = vec![Vec2::new(-1.0, -1.0), Vec2::new(3.0, -1.0), Vec2::new(3.0, 2.0), Vec2::new(-1.0, 2.0)];
        clip_to_rect(&mut poly, &mut Vec::new(), r);
        let (area, c) = shoelace(&poly, Vec2::new(0.3, 0.3));
        assert!((area - 2.0).abs() < 1e-15);
        assert!((c - Vec2::new(1.0, 0.5)).norm() < 1e-15);
    }

    #[test]
    fn circumcenter_is_equidistant() {
        let (a, b, c) = (Vec2::new(0.1, 0.2), Vec2::new(1.3, 0.1), Vec2::new(0.4, 0.9));
        let o = circumcenter(a, b, c);
        let (ra, rb, rc) = ((o - a).norm(), (o - b).norm(), (o - c).norm());
        assert!((ra - rb).abs() < 1e-14 && (ra - rc).abs() < 1e-14);
    }
}
