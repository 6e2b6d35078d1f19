//! Shared test helpers: analytic leader domains.
#![allow(dead_code)]

use herd_core::domain::ladder_rest_positions;
use herd_core::geom::is_strictly_convex_ccw;
use herd_core::{Aabb2, LeaderDomain, Mesh, Obstacle, ObstacleShape, Vec2, World, ladder_meshes};
use rand::Rng;

/// A leader domain owned by the test.
#[derive(Clone, Debug)]
pub struct OwnedDomain {
    pub positions: Vec<Vec2>,
    pub velocities: Vec<Vec2>,
    pub meshes: Vec<Mesh>,
    pub spacing: f64,
}

impl LeaderDomain for OwnedDomain {
    fn positions_world(&self) -> &[Vec2] {
        &self.positions
    }
    fn velocities_world(&self) -> &[Vec2] {
        &self.velocities
    }
    fn meshes(&self) -> &[Mesh] {
        &self.meshes
    }
    fn spacing_m(&self) -> f64 {
        self.spacing
    }
}

/// A ladder at rest, zero velocities.
pub fn rest_domain(leaders: usize, center: Vec2, heading: f64, spacing: f64) -> OwnedDomain {
    OwnedDomain {
        positions: ladder_rest_positions(leaders, center, heading, spacing),
        velocities: vec![Vec2::zeros(); leaders],
        meshes: ladder_meshes(leaders),
        spacing,
    }
}

/// Random ladder: rest positions perturbed by up to `amp · spacing`, random velocities; all
/// meshes strictly convex.
pub fn random_convex_ladder<R: Rng>(rng: &mut R, leaders: usize, amp: f64) -> OwnedDomain {
    loop {
        let c = Vec2::new(rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0));
        let heading = rng.random_range(-3.1..3.1);
        let spacing = rng.random_range(0.5..2.0);
        let mut d = rest_domain(leaders, c, heading, spacing);
        for (p, v) in d.positions.iter_mut().zip(d.velocities.iter_mut()) {
            *p += Vec2::new(rng.random_range(-amp..amp), rng.random_range(-amp..amp)) * spacing;
            *v = Vec2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        }
        let convex = d.meshes.iter().all(|m| is_strictly_convex_ccw(&m.corners.map(|k| d.positions[k])));
        if convex {
            return d;
        }
    }
}

/// An analytic motion: x_k(t) = R(θ(t)) (s(t) ⊙ X_k) + c(t) with rest shape X_k, rotation
/// θ(t) = ω t, translation c(t) = c0 + v t, and an anisotropic deformation that also shears:
/// X ↦ (X.x (1 + a sin(Ω t) g(X.x)), X.y (1 + b sin(Ω t)) + e sin(Ω t) X.x²).
#[derive(Clone, Copy, Debug)]
pub struct Motion {
    pub omega: f64,
    pub velocity: Vec2,
    pub deform: f64,
    pub freq: f64,
}

pub fn moving_domain(leaders: usize, motion: Motion, t: f64) -> OwnedDomain {
    let rest = ladder_rest_positions(leaders, Vec2::zeros(), 0.0, 1.0);
    let meshes = ladder_meshes(leaders);
    let (th, thd) = (motion.omega * t, motion.omega);
    let (s, c) = th.sin_cos();
    let rot = |v: Vec2| Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y);
    let drot = |v: Vec2| Vec2::new(-s * v.x - c * v.y, c * v.x - s * v.y) * thd;
    let (sw, cw) = (motion.freq * t).sin_cos();
    let a = motion.deform;
    let mut positions = Vec::new();
    let mut velocities = Vec::new();
    for x in rest {
        // deformation (smooth, keeps the meshes convex for small a)
        let q =
            Vec2::new(x.x * (1.0 + a * sw * (1.0 + 0.3 * x.x)), x.y * (1.0 + 0.5 * a * sw) + 0.2 * a * sw * x.x * x.x);
        let qd = Vec2::new(
            x.x * a * cw * motion.freq * (1.0 + 0.3 * x.x),
            x.y * 0.5 * a * cw * motion.freq + 0.2 * a * cw * motion.freq * x.x * x.x,
        );
        positions.push(rot(q) + Vec2::new(3.0, -1.0) + motion.velocity * t);
        velocities.push(drot(q) + rot(qd) + motion.velocity);
    }
    OwnedDomain { positions, velocities, meshes, spacing: 1.0 }
}

/// Even-odd ray casting, independent of the crate's code.
pub fn point_in_polygon(poly: &[Vec2], p: Vec2) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Distance from p to the polygon boundary.
pub fn boundary_distance(poly: &[Vec2], p: Vec2) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let e = b - a;
            let t = ((p - a).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
            (p - (a + e * t)).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

/// `n` cell centres of a near-square grid over `[0, width] × [0, height]`, row by row (the
/// same grid as `init = "grid"`).
pub fn grid_points(n: usize, width: f64, height: f64) -> impl Iterator<Item = Vec2> {
    let cols = ((n as f64 * width / height).sqrt().round() as usize).clamp(1, n.max(1));
    let rows = n.div_ceil(cols).max(1);
    (0..n).map(move |k| {
        let (r, c) = (k / cols, k % cols);
        Vec2::new((c as f64 + 0.5) * width / cols as f64, (r as f64 + 0.5) * height / rows as f64)
    })
}

/// A world without obstacles (the safety filter then changes nothing but absurd speeds).
pub fn open_world() -> &'static World {
    static OPEN: std::sync::OnceLock<World> = std::sync::OnceLock::new();
    OPEN.get_or_init(|| world_with(Vec::new()))
}

/// A world with the given obstacles (bounds ±10³ m).
pub fn world_with(shapes: Vec<ObstacleShape>) -> World {
    let obstacles = shapes.into_iter().map(|s| Obstacle::new(s).expect("valid obstacle")).collect();
    World::new(Aabb2::new(Vec2::new(-1e3, -1e3), Vec2::new(1e3, 1e3)), obstacles).expect("valid bounds")
}
