//! The per-mesh maps of the whole leader domain and point location (MATH.md §4.1, §4.6).

use crate::config::TransformKind;
use crate::error::FollowerError;
use crate::homography::{Bilinear, Homography, rung_jump};
use crate::rect::Rect;
use herd_core::{LeaderDomain, Vec2};

/// Hysteresis band: a follower keeps its previous mesh while its virtual u stays within this
/// fraction of ℓ beyond the mesh's interval (and it is inside the domain).
pub const HYSTERESIS_FRACTION: f64 = 0.02;

/// One mesh's map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MeshMap {
    /// Perspective map.
    Perspective(Homography),
    /// Bilinear map.
    Bilinear(Bilinear),
}

impl MeshMap {
    /// World → virtual; `None` where the map is not valid (w ≤ 0, or Newton fails).
    #[inline]
    pub fn to_virtual(&self, p_world: Vec2) -> Option<Vec2> {
        match self {
            MeshMap::Perspective(h) => {
                let (t, w) = h.to_virtual_with_weight(p_world);
                (w > 0.0 && t.x.is_finite() && t.y.is_finite()).then_some(t)
            }
            MeshMap::Bilinear(b) => b.to_virtual(p_world),
        }
    }

    /// Virtual → world.
    #[inline]
    pub fn to_world(&self, p_virtual: Vec2) -> Vec2 {
        match self {
            MeshMap::Perspective(h) => h.to_world(p_virtual),
            MeshMap::Bilinear(b) => b.to_world(p_virtual),
        }
    }

    /// Map back `ṗ = J_G(p̃) p̃̇ + V(p̃)`.
    #[inline]
    pub fn world_velocity(&self, p_virtual: Vec2, v_virtual: Vec2) -> Vec2 {
        match self {
            MeshMap::Perspective(h) => h.world_velocity(p_virtual, v_virtual),
            MeshMap::Bilinear(b) => b.world_velocity(p_virtual, v_virtual),
        }
    }
}

/// Where a world point is, as seen by the follower layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Location {
    /// 0-based index of the mesh whose map is used.
    pub mesh: usize,
    /// True when the point lies in the physical domain S(t) (closed, tiny tolerance).
    pub inside: bool,
    /// Virtual coordinates by that mesh's map (not clipped).
    pub p_virtual: Vec2,
    /// World offset `p − q*` when the map could not be evaluated at `p` itself and the nearest
    /// boundary point `q*` was used instead; zero otherwise.
    pub world_offset: Vec2,
}

/// The maps of every mesh of the leader domain at one instant, rebuilt in place.
#[derive(Clone, Debug)]
pub struct DomainMaps {
    transform: TransformKind,
    spacing: f64,
    rect: Rect,
    corners: Vec<[Vec2; 4]>,
    maps: Vec<MeshMap>,
    max_rung_jump: f64,
}

impl DomainMaps {
    /// Empty maps of the given kind; call [`Self::rebuild`].
    pub fn new(transform: TransformKind) -> Self {
        Self { transform, spacing: 1.0, rect: Rect::new(1.0, 1.0), corners: vec![], maps: vec![], max_rung_jump: 0.0 }
    }

    /// The map kind.
    pub fn transform(&self) -> TransformKind {
        self.transform
    }

    /// Rebuilds every mesh map from the domain's current positions and velocities.
    pub fn rebuild(&mut self, domain: &dyn LeaderDomain) -> Result<(), FollowerError> {
        let pos = domain.positions_world();
        let vel = domain.velocities_world();
        let meshes = domain.meshes();
        let spacing = domain.spacing_m();
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(FollowerError::BadSpacing(spacing));
        }
        if vel.len() != pos.len() {
            return Err(FollowerError::VelocityCount { positions: pos.len(), velocities: vel.len() });
        }
        if meshes.is_empty() {
            return Err(FollowerError::NoMeshes { leaders: pos.len() });
        }
        for (index, (p, v)) in pos.iter().zip(vel).enumerate() {
            if !(p.x.is_finite() && p.y.is_finite() && v.x.is_finite() && v.y.is_finite()) {
                return Err(FollowerError::NonFiniteLeader { index, px: p.x, py: p.y, vx: v.x, vy: v.y });
            }
        }
        let (ell, w) = (spacing, spacing);
        self.spacing = spacing;
        self.rect = Rect::new(meshes.len() as f64 * ell, w);
        self.corners.clear();
        self.maps.clear();
        for (position, m) in meshes.iter().enumerate() {
            if m.number != position + 1 {
                return Err(FollowerError::MeshOrder { position, number: m.number, expected: position + 1 });
            }
            if let Some(&index) = m.corners.iter().find(|&&k| k >= pos.len()) {
                return Err(FollowerError::BadMeshIndex { mesh: m.number, index, leaders: pos.len() });
            }
            let c = m.corners.map(|k| pos[k]);
            let cv = m.corners.map(|k| vel[k]);
            let a = position as f64 * ell;
            let virt = [Vec2::new(a, w), Vec2::new(a, 0.0), Vec2::new(a + ell, 0.0), Vec2::new(a + ell, w)];
            // The perspective map is built for both kinds: it validates the mesh and gives the
            // rung jump of the paper's map.
            let h = Homography::from_corners(&c, &cv, &virt, m.number)?;
            self.maps.push(match self.transform {
                TransformKind::Perspective => MeshMap::Perspective(h),
                TransformKind::Bilinear => MeshMap::Bilinear(Bilinear::new(c, cv, a, ell, w)),
            });
            self.corners.push(c);
        }
        self.max_rung_jump = 0.0;
        if self.transform == TransformKind::Perspective {
            for k in 0..self.maps.len().saturating_sub(1) {
                if let (MeshMap::Perspective(a), MeshMap::Perspective(b)) = (&self.maps[k], &self.maps[k + 1]) {
                    let jump = rung_jump(a, b, self.corners[k][3], self.corners[k][2], w);
                    self.max_rung_jump = if jump.is_nan() { f64::NAN } else { self.max_rung_jump.max(jump) };
                }
            }
        }
        Ok(())
    }

    /// The virtual rectangle Q̃ = [0, (M/2 − 1) ℓ] × [0, W].
    pub fn rect(&self) -> Rect {
        self.rect
    }

    /// ℓ = W = the domain's spacing.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Number of meshes.
    pub fn mesh_count(&self) -> usize {
        self.maps.len()
    }

    /// The map of mesh `h` (0-based).
    pub fn map(&self, h: usize) -> Option<&MeshMap> {
        self.maps.get(h)
    }

    /// World corners of mesh `h` (0-based), CCW.
    pub fn corners(&self, h: usize) -> Option<&[Vec2; 4]> {
        self.corners.get(h)
    }

    /// Largest tangential rung jump of the perspective maps, metres in Q̃ (0 for bilinear maps,
    /// NaN if a weight is not positive on a rung, i.e. a non-convex mesh).
    pub fn max_rung_jump(&self) -> f64 {
        self.max_rung_jump
    }

    /// True when `p` lies in mesh `h` (closed, by four CCW edge tests with a tolerance of
    /// 1e-12 ℓ).
    #[inline]
    pub fn contains(&self, h: usize, p: Vec2) -> bool {
        let Some(c) = self.corners.get(h) else { return false };
        let tol = 1e-12 * self.spacing;
        (0..4).all(|k| {
            let (a, b) = (c[k], c[(k + 1) % 4]);
            let e = b - a;
            e.x * (p.y - a.y) - e.y * (p.x - a.x) >= -tol * e.norm()
        })
    }

    /// Distance from `p` to mesh `h` and the nearest point of its boundary.
    fn boundary_distance(&self, h: usize, p: Vec2) -> (f64, Vec2) {
        let c = &self.corners[h];
        let mut best = (f64::INFINITY, c[0]);
        for k in 0..4 {
            let (a, b) = (c[k], c[(k + 1) % 4]);
            let e = b - a;
            let t = if e.norm_squared() > 0.0 { ((p - a).dot(&e) / e.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
            let q = a + e * t;
            let d = (p - q).norm();
            if d < best.0 {
                best = (d, q);
            }
        }
        best
    }

    /// Locates `p` (MATH.md §4.6): keeps `previous` (0-based) while `p` is inside it or inside
    /// the domain within the hysteresis band; otherwise the first mesh containing `p`
    /// (neighbours of `previous` first); otherwise `p` is outside and the nearest mesh's map
    /// (its extension) is used.
    /// Before the first successful [`Self::rebuild`] every point is reported outside, at its
    /// own coordinates.
    pub fn locate(&self, p: Vec2, previous: Option<usize>) -> Location {
        let nm = self.maps.len();
        if nm == 0 {
            return Location { mesh: 0, inside: false, p_virtual: p, world_offset: Vec2::zeros() };
        }
        let found = |h: usize, inside: bool| self.finish(h, inside, p);
        let prev = previous.filter(|&h| h < nm);
        if let Some(h) = prev {
            if self.contains(h, p) {
                return found(h, true);
            }
            if let Some(t) = self.maps[h].to_virtual(p) {
                let a = h as f64 * self.spacing;
                let band = HYSTERESIS_FRACTION * self.spacing;
                if t.y >= 0.0 && t.y <= self.rect.height && t.x >= a - band && t.x <= a + self.spacing + band {
                    let side = if t.x < a { h.checked_sub(1) } else { Some(h + 1).filter(|&k| k < nm) };
                    if side.is_some_and(|k| self.contains(k, p)) {
                        return Location { mesh: h, inside: true, p_virtual: t, world_offset: Vec2::zeros() };
                    }
                }
            }
            for k in [h.wrapping_sub(1), h + 1] {
                if k < nm && self.contains(k, p) {
                    return found(k, true);
                }
            }
        }
        for k in 0..nm {
            if self.contains(k, p) {
                return found(k, true);
            }
        }
        let mut best = (f64::INFINITY, 0);
        for k in 0..nm {
            let d = self.boundary_distance(k, p).0;
            if d < best.0 {
                best = (d, k);
            }
        }
        found(best.1, false)
    }

    fn finish(&self, h: usize, inside: bool, p: Vec2) -> Location {
        match self.maps[h].to_virtual(p) {
            Some(t) => Location { mesh: h, inside, p_virtual: t, world_offset: Vec2::zeros() },
            None => {
                let q = self.boundary_distance(h, p).1;
                let t = self.maps[h].to_virtual(q).unwrap_or_else(|| {
                    // Cannot happen for a convex mesh; fall back to the mesh's virtual centre.
                    Vec2::new((h as f64 + 0.5) * self.spacing, 0.5 * self.rect.height)
                });
                Location { mesh: h, inside, p_virtual: t, world_offset: p - q }
            }
        }
    }

    /// Virtual → world through mesh `h`'s map (`h` clamped to the mesh range; `None` before
    /// the first successful [`Self::rebuild`]).
    pub fn to_world(&self, h: usize, p_virtual: Vec2) -> Option<Vec2> {
        self.maps.get(h.min(self.maps.len().saturating_sub(1))).map(|m| m.to_world(p_virtual))
    }

    /// The mesh (0-based) whose virtual square holds `u`.
    pub fn mesh_of_u(&self, u: f64) -> usize {
        let k = (u / self.spacing).floor();
        if k.is_finite() && k > 0.0 { (k as usize).min(self.maps.len().saturating_sub(1)) } else { 0 }
    }
}
