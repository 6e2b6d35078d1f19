//! The obstacles as the safety filter sees them: exact, closed-form contacts with the three
//! convex shapes of `herd_core::ObstacleShape`, each returning a supporting half-plane. A
//! non-convex polygon enters as its convex pieces (`Obstacle::convex_parts`), one entry and
//! one condition each (MATH.md §10.8).
//!
//! Why not `herd_core::Obstacle::contact` (parry): the filter asks every step for every
//! follower near an obstacle, and parry's dispatch through `dyn Shape` and its pose costs
//! about 120 instructions per query (callgrind), against 15–40 here; inside a polygon parry
//! also runs EPA, which allocates. The answers agree with parry's to rounding (unit test),
//! and the property tests of `tests/safety.rs` measure the guarantee with parry's distances.

use herd_core::{Aabb2, ObstacleShape, Vec2, World};

/// What one obstacle looks like from a point `p`: the outward unit normal `n` of a line that
/// supports the obstacle at its boundary point nearest `p`, and `signed_m = n·(p − π)` with π
/// that point, which is the signed distance of `p` (negative inside). Since the obstacle lies
/// in `{q : n·(q − π) ≤ 0}`, its signed distance at any `q` is at least `signed_m + n·(q − p)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Support {
    pub normal: Vec2,
    pub signed_m: f64,
}

impl Support {
    /// The distance (0 inside).
    #[inline]
    pub fn distance_m(&self) -> f64 {
        self.signed_m.max(0.0)
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Circle {
        center: Vec2,
        radius: f64,
    },
    /// Rotation by θ: local = Rᵀ (p − centre), with (cos θ, sin θ).
    Rectangle {
        center: Vec2,
        half: Vec2,
        rotation_rad: f64,
        cos: f64,
        sin: f64,
    },
    /// Vertices `points[start..start + len]` (counter-clockwise) and the outward unit normals
    /// of the edges that start at them.
    Polygon {
        start: usize,
        len: usize,
    },
}

/// One convex part of an obstacle: its closed form, its bounding box, and that box grown by
/// the sensing range.
#[derive(Clone, Debug, PartialEq)]
struct Entry {
    kind: Kind,
    aabb: Aabb2,
    sensing_box: Aabb2,
    /// The obstacle's translation velocity over the step, m/s (zero when static).
    velocity: Vec2,
}

/// The convex parts of one world's obstacles, in world order, with the sensing range they
/// were built for.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Shapes {
    entries: Vec<Entry>,
    points: Vec<Vec2>,
    normals: Vec<Vec2>,
    bounds: Option<Aabb2>,
    range_m: f64,
    /// The fastest obstacle's speed, m/s (0 in a static world).
    max_speed_mps: f64,
}

impl Shapes {
    /// True when these are `world`'s obstacles for `range_m` (compared exactly: a world that
    /// moved an obstacle by one ulp is another world).
    pub fn describes(&self, world: &World, range_m: f64) -> bool {
        let mut entries = self.entries.iter();
        self.range_m == range_m
            && self.bounds == Some(world.bounds())
            && world.obstacles().iter().all(|o| {
                o.convex_parts()
                    .iter()
                    .all(|part| entries.next().is_some_and(|e| e.velocity == o.velocity_mps() && self.same(e, part)))
            })
            && entries.next().is_none()
    }

    fn same(&self, e: &Entry, shape: &ObstacleShape) -> bool {
        match (&e.kind, shape) {
            (Kind::Circle { center, radius }, ObstacleShape::Circle { center: c, radius: r }) => {
                center == c && radius == r
            }
            (
                Kind::Rectangle { center, half, rotation_rad, .. },
                ObstacleShape::Rectangle { center: c, half_extents, rotation_rad: r },
            ) => center == c && half == half_extents && rotation_rad == r,
            (Kind::Polygon { start, len }, ObstacleShape::Polygon { points }) => {
                self.points[*start..start + len] == points[..]
            }
            _ => false,
        }
    }

    /// Rebuilds from `world` (allocates only when the world holds more than before).
    pub fn rebuild(&mut self, world: &World, range_m: f64) {
        self.entries.clear();
        self.points.clear();
        self.normals.clear();
        self.bounds = Some(world.bounds());
        self.range_m = range_m;
        for (o, part) in world.obstacles().iter().flat_map(|o| o.convex_parts().iter().map(move |p| (o, p))) {
            let kind = match part {
                ObstacleShape::Circle { center, radius } => Kind::Circle { center: *center, radius: *radius },
                ObstacleShape::Rectangle { center, half_extents, rotation_rad } => {
                    let (sin, cos) = rotation_rad.sin_cos();
                    Kind::Rectangle { center: *center, half: *half_extents, rotation_rad: *rotation_rad, cos, sin }
                }
                ObstacleShape::Polygon { points } => {
                    let start = self.points.len();
                    self.points.extend_from_slice(points);
                    for k in 0..points.len() {
                        let t = (points[(k + 1) % points.len()] - points[k]).normalize();
                        self.normals.push(Vec2::new(t.y, -t.x));
                    }
                    Kind::Polygon { start, len: points.len() }
                }
            };
            let velocity = o.velocity_mps();
            let aabb = part_aabb(part, o.aabb());
            self.entries.push(Entry { kind, aabb, sensing_box: aabb.loosened(range_m), velocity });
        }
        self.max_speed_mps = world.max_obstacle_speed_mps();
    }

    /// The fastest obstacle's speed, m/s (0 in a static world).
    pub fn max_speed_mps(&self) -> f64 {
        self.max_speed_mps
    }

    /// Number of convex parts (obstacles, a non-convex polygon counting its pieces).
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Calls `f` with the support and the velocity of every obstacle closer to `p` than the
    /// sensing range, in world order; the cheap box rejection first.
    #[inline]
    pub fn for_each_within(&self, p: Vec2, mut f: impl FnMut(Support, Vec2)) {
        for e in &self.entries {
            if e.sensing_box.contains(p) {
                let s = self.support(&e.kind, p);
                if s.signed_m < self.range_m {
                    f(s, e.velocity);
                }
            }
        }
    }

    /// A lower bound on the distance from `p` to every obstacle: exact (0 inside) for the
    /// obstacles whose sensing box holds `p`, the distance to the bounding box for the others
    /// (more than the range).
    #[inline]
    pub fn clearance_lower_m(&self, p: Vec2) -> f64 {
        let mut d = f64::INFINITY;
        for e in &self.entries {
            let here = if e.sensing_box.contains(p) {
                self.support(&e.kind, p).distance_m()
            } else {
                let gx = (e.aabb.min.x - p.x).max(p.x - e.aabb.max.x).max(0.0);
                let gy = (e.aabb.min.y - p.y).max(p.y - e.aabb.max.y).max(0.0);
                (gx * gx + gy * gy).sqrt()
            };
            d = d.min(here);
        }
        d
    }

    /// The distance (0 inside) to the nearest obstacle, at any range (+∞ without any).
    pub fn distance_m(&self, p: Vec2) -> f64 {
        self.entries.iter().map(|e| self.support(&e.kind, p).distance_m()).fold(f64::INFINITY, f64::min)
    }

    #[inline]
    fn support(&self, kind: &Kind, p: Vec2) -> Support {
        match kind {
            Kind::Circle { center, radius } => {
                let off = p - center;
                let r = off.norm();
                // At the centre every unit vector supports the disk.
                let normal = if r > 0.0 { off / r } else { Vec2::new(1.0, 0.0) };
                Support { normal, signed_m: r - radius }
            }
            Kind::Rectangle { center, half, cos, sin, .. } => {
                let d = p - center;
                let (x, y) = (cos * d.x + sin * d.y, -sin * d.x + cos * d.y);
                let (ex, ey) = (x.abs() - half.x, y.abs() - half.y);
                let (sx, sy) = (1f64.copysign(x), 1f64.copysign(y));
                let local = if ex > 0.0 || ey > 0.0 {
                    let (ox, oy) = (ex.max(0.0) * sx, ey.max(0.0) * sy);
                    let dist = (ox * ox + oy * oy).sqrt();
                    return Support { normal: rotate(Vec2::new(ox, oy) / dist, *cos, *sin), signed_m: dist };
                } else if ex >= ey {
                    (Vec2::new(sx, 0.0), ex)
                } else {
                    (Vec2::new(0.0, sy), ey)
                };
                Support { normal: rotate(local.0, *cos, *sin), signed_m: local.1 }
            }
            Kind::Polygon { start, len } => {
                let (pts, nus) = (&self.points[*start..start + len], &self.normals[*start..start + len]);
                let (mut best, mut face) = (f64::NEG_INFINITY, 0);
                for k in 0..*len {
                    let e = nus[k].dot(&(p - pts[k]));
                    if e > best {
                        (best, face) = (e, k);
                    }
                }
                if best <= 0.0 {
                    // Inside or on the boundary: the nearest boundary point lies on the nearest
                    // edge line, whose normal supports the polygon.
                    return Support { normal: nus[face], signed_m: best };
                }
                let (mut d2, mut nearest) = (f64::INFINITY, p);
                for k in 0..*len {
                    let (a, b) = (pts[k], pts[(k + 1) % len]);
                    let e = b - a;
                    let t = ((p - a).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
                    let q = a + e * t;
                    let dk = (p - q).norm_squared();
                    if dk < d2 {
                        (d2, nearest) = (dk, q);
                    }
                }
                let dist = d2.sqrt();
                let normal = if dist > 0.0 { (p - nearest) / dist } else { nus[face] };
                Support { normal, signed_m: dist }
            }
        }
    }
}

/// A polygon piece's own box (tighter than its obstacle's); the obstacle's box otherwise.
fn part_aabb(part: &ObstacleShape, obstacle_aabb: Aabb2) -> Aabb2 {
    match part {
        ObstacleShape::Polygon { points } => {
            let mut b = Aabb2::new(points[0], points[0]);
            for p in points {
                b = Aabb2::new(b.min.inf(p), b.max.sup(p));
            }
            b
        }
        _ => obstacle_aabb,
    }
}

#[inline]
fn rotate(v: Vec2, cos: f64, sin: f64) -> Vec2 {
    Vec2::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use herd_core::Obstacle;
    use proptest::prelude::*;

    /// The supporting inequality's right-hand side at `q`.
    fn lower_bound(s: &Support, p: Vec2, q: Vec2) -> f64 {
        s.signed_m + s.normal.dot(&(q - p))
    }

    fn world(shape: ObstacleShape) -> World {
        let o = Obstacle::new(shape).unwrap();
        World::new(Aabb2::new(Vec2::new(-50.0, -50.0), Vec2::new(50.0, 50.0)), vec![o]).unwrap()
    }

    fn shape() -> impl Strategy<Value = ObstacleShape> {
        let c = (-3.0f64..3.0, -3.0f64..3.0).prop_map(|(x, y)| Vec2::new(x, y));
        prop_oneof![
            (c.clone(), 0.1f64..2.0).prop_map(|(center, radius)| ObstacleShape::Circle { center, radius }),
            (c.clone(), 0.05f64..2.0, 0.05f64..2.0, -7.0f64..7.0).prop_map(|(center, hx, hy, rotation_rad)| {
                ObstacleShape::Rectangle { center, half_extents: Vec2::new(hx, hy), rotation_rad }
            }),
            (c, 0.2f64..2.0, -3.2f64..3.2, prop::collection::vec(-0.3f64..0.3, 3..9)).prop_map(|(c, r, turn, jit)| {
                let k = jit.len() as f64;
                let points = jit
                    .iter()
                    .enumerate()
                    .map(|(i, j)| {
                        let a = turn + (i as f64 + j) * std::f64::consts::TAU / k;
                        c + Vec2::new(a.cos(), a.sin()) * r
                    })
                    .collect();
                ObstacleShape::Polygon { points }
            }),
        ]
    }

    proptest! {
        /// The closed forms agree with parry (herd-core) on the signed distance, and their
        /// half-plane supports the obstacle: d(q) ≥ signed + n·(q − p) for every q.
        #[test]
        fn supports_agree_with_parry_and_bound_the_signed_distance_everywhere(
            shape in shape(),
            p in (-6.0f64..6.0, -6.0f64..6.0),
            qs in prop::collection::vec((-6.0f64..6.0, -6.0f64..6.0), 16),
        ) {
            let w = world(shape);
            let mut shapes = Shapes::default();
            shapes.rebuild(&w, 100.0);
            prop_assert!(shapes.describes(&w, 100.0) && !shapes.describes(&w, 1.0));
            let p = Vec2::new(p.0, p.1);
            let mut seen = Vec::new();
            shapes.for_each_within(p, |s, _| seen.push(s));
            prop_assert_eq!(seen.len(), 1);
            let s = seen[0];
            prop_assert!((s.normal.norm() - 1.0).abs() < 1e-12);
            let parry = w.obstacles()[0].contact(p, 0).signed_distance(p);
            prop_assert!((s.signed_m - parry).abs() < 1e-9, "{} vs parry {parry}", s.signed_m);
            for (x, y) in qs {
                let q = Vec2::new(x, y);
                let d = w.obstacles()[0].contact(q, 0).signed_distance(q);
                prop_assert!(d >= lower_bound(&s, p, q) - 1e-9, "d({q}) = {d} < {}", lower_bound(&s, p, q));
            }
        }
    }

    #[test]
    fn boundary_and_centre_points_get_supporting_normals() {
        // On a rectangle's long side near its end, herd-core's fallback (from the centre) is
        // not a supporting normal; the closed form gives the side's normal.
        let w = world(ObstacleShape::Rectangle {
            center: Vec2::zeros(),
            half_extents: Vec2::new(5.0, 0.1),
            rotation_rad: 0.0,
        });
        let mut shapes = Shapes::default();
        shapes.rebuild(&w, 1.0);
        let mut got = Vec::new();
        shapes.for_each_within(Vec2::new(4.9, 0.1), |s, _| got.push(s));
        assert_eq!(got, vec![Support { normal: Vec2::new(0.0, 1.0), signed_m: 0.0 }]);
        let w = world(ObstacleShape::Circle { center: Vec2::new(1.0, 1.0), radius: 0.5 });
        shapes.rebuild(&w, 1.0);
        got.clear();
        shapes.for_each_within(Vec2::new(1.0, 1.0), |s, _| got.push(s));
        assert_eq!(got, vec![Support { normal: Vec2::new(1.0, 0.0), signed_m: -0.5 }]);
    }
}
