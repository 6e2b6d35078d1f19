//! The world: rectangular bounds and obstacles (circles, rotated rectangles, simple polygons,
//! convex or not), with exact geometric queries.
//!
//! A non-convex polygon is split into strictly convex pieces ([`Obstacle::convex_parts`],
//! MATH.md §10.8): distances, contacts and inside tests are exact for the whole polygon
//! (distance from outside = least distance to a piece; inside, the nearest point of the
//! polygon's own edges), while the safety filters take one condition per convex piece
//! ([`World::for_each_part_within`]), which is what their proofs need.
//!
//! Obstacle geometry is delegated to `parry2d-f64`. Since parry 0.26 its math types are glam
//! (`DVec2`, `Pose2`); this module is the one boundary where the project's nalgebra [`Vec2`]
//! is converted, so no other module or crate ever sees glam.

use crate::error::Short;
use crate::geom::{Aabb2, Vec2, cross, signed_area};
use crate::polygon::{self, MAX_POLYGON_POINTS, NotSimple};
use parry2d_f64::math::{Pose, Vector as GVec};
use parry2d_f64::query;
use parry2d_f64::shape::{Ball, ConvexPolygon, Cuboid, Segment, Shape};

#[inline]
fn to_glam(v: Vec2) -> GVec {
    GVec::new(v.x, v.y)
}

#[inline]
fn from_glam(v: GVec) -> Vec2 {
    Vec2::new(v.x, v.y)
}

/// Errors building a [`World`] or an [`Obstacle`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// `bounds` min corner is not strictly below and left of the max corner.
    #[error("bounds must satisfy min < max in x and y, got min = ({}, {}), max = ({}, {})", Short(*min_x), Short(*min_y), Short(*max_x), Short(*max_y))]
    BadBounds {
        /// min corner x
        min_x: f64,
        /// min corner y
        min_y: f64,
        /// max corner x
        max_x: f64,
        /// max corner y
        max_y: f64,
    },
    /// A circle radius or rectangle half extent that is not finite and positive.
    #[error("{what} must be finite and > 0, got {}", Short(*value))]
    NonPositive {
        /// which quantity
        what: &'static str,
        /// offending value
        value: f64,
    },
    /// A polygon that is not simple, has fewer than 3 or too many points, or has (nearly) zero
    /// area.
    #[error("polygon is {reason}")]
    BadPolygon {
        /// why it was rejected
        reason: PolygonDefect,
    },
    /// A non-finite coordinate.
    #[error("coordinates must be finite numbers")]
    NonFinite,
}

/// Why a polygon cannot be an obstacle (the `reason` of [`WorldError::BadPolygon`]).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PolygonDefect {
    /// Fewer than 3 points.
    #[error("given by {points} points; at least 3 are needed")]
    TooFewPoints {
        /// How many points were given.
        points: usize,
    },
    /// (Nearly) zero signed area.
    #[error("degenerate: its area {area_m2:.3e} m² is (nearly) zero")]
    ZeroArea {
        /// The signed area, m².
        area_m2: f64,
    },
    /// Rejected as degenerate by the geometry library.
    #[error("degenerate")]
    Degenerate,
    /// Two consecutive points are the same point.
    #[error("not simple: points {index} and {next} are the same point")]
    RepeatedPoint {
        /// Index of the first of the two, 0-based, as given.
        index: usize,
        /// Index of the second (the one after, 0 after the last).
        next: usize,
    },
    /// Two edges cross or touch: the polygon is not simple (edge k runs from point k to
    /// point k + 1, the last back to point 0; indices as given).
    #[error("self-intersecting: edge {edge_a} (points {edge_a}→{}) and edge {edge_b} (points {edge_b}→{}) meet at ({}, {})", (edge_a + 1) % points, (edge_b + 1) % points, Short(*x), Short(*y))]
    SelfIntersecting {
        /// The first edge, 0-based.
        edge_a: usize,
        /// The second edge, 0-based.
        edge_b: usize,
        /// Number of points of the polygon.
        points: usize,
        /// x where they meet, metres.
        x: f64,
        /// y where they meet, metres.
        y: f64,
    },
    /// More points than a non-convex polygon may have.
    #[error("given by {points} points; a non-convex polygon may have at most {max}")]
    TooManyPoints {
        /// How many points were given.
        points: usize,
        /// The limit ([`crate::polygon::MAX_POLYGON_POINTS`]).
        max: usize,
    },
}

/// The geometric description of one obstacle, world frame, metres and radians.
#[derive(Clone, Debug, PartialEq)]
pub enum ObstacleShape {
    /// A disk.
    Circle {
        /// Centre.
        center: Vec2,
        /// Radius, > 0.
        radius: f64,
    },
    /// A rotated rectangle.
    Rectangle {
        /// Centre.
        center: Vec2,
        /// Half width and half height before rotation, > 0.
        half_extents: Vec2,
        /// Rotation about the centre, radians, counter-clockwise.
        rotation_rad: f64,
    },
    /// A simple polygon, convex or not, stored counter-clockwise.
    Polygon {
        /// Vertices, counter-clockwise, no two edges meeting except consecutive ones at
        /// their shared point.
        points: Vec<Vec2>,
    },
}

impl ObstacleShape {
    /// The same shape moved by `offset`.
    pub fn translated(&self, offset: Vec2) -> Self {
        match self {
            ObstacleShape::Circle { center, radius } => {
                ObstacleShape::Circle { center: center + offset, radius: *radius }
            }
            ObstacleShape::Rectangle { center, half_extents, rotation_rad } => ObstacleShape::Rectangle {
                center: center + offset,
                half_extents: *half_extents,
                rotation_rad: *rotation_rad,
            },
            ObstacleShape::Polygon { points } => {
                ObstacleShape::Polygon { points: points.iter().map(|p| p + offset).collect() }
            }
        }
    }

    /// The point a track places: the centre of a circle or rectangle, the mean of a polygon's
    /// vertices.
    pub fn reference_point(&self) -> Vec2 {
        match self {
            ObstacleShape::Circle { center, .. } | ObstacleShape::Rectangle { center, .. } => *center,
            ObstacleShape::Polygon { points } => points.iter().sum::<Vec2>() / points.len() as f64,
        }
    }
}

#[derive(Clone, Debug)]
enum ParryShape {
    Ball(Ball),
    Cuboid(Cuboid),
    Polygon(ConvexPolygon),
}

impl ParryShape {
    fn as_shape(&self) -> &dyn Shape {
        match self {
            ParryShape::Ball(s) => s,
            ParryShape::Cuboid(s) => s,
            ParryShape::Polygon(s) => s,
        }
    }
}

/// What an obstacle looks like from a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObstacleContact {
    /// Index of the obstacle in [`World::obstacles`].
    pub obstacle: usize,
    /// Nearest point of the obstacle's boundary, world frame.
    pub point: Vec2,
    /// Distance from the query point to the obstacle (0 when inside).
    pub distance: f64,
    /// Unit vector pointing away from the obstacle: `(p − o)/‖p − o‖` outside, the outward
    /// surface normal at `point` when the query point is inside or on the boundary.
    pub normal_outward: Vec2,
    /// True when the query point lies inside the obstacle.
    pub inside: bool,
}

impl ObstacleContact {
    /// Signed distance: positive outside, negative inside.
    pub fn signed_distance(&self, query: Vec2) -> f64 {
        if self.inside { -(self.point - query).norm() } else { self.distance }
    }
}

/// One convex part of an obstacle: its parry shape, pose and bounding box.
#[derive(Clone, Debug)]
struct Convex {
    parry: ParryShape,
    pose: Pose,
    aabb: Aabb2,
}

impl Convex {
    fn polygon(points: &[Vec2]) -> Result<Self, WorldError> {
        let poly = ConvexPolygon::from_convex_polyline_unmodified(points.iter().map(|p| to_glam(*p)).collect())
            .ok_or(WorldError::BadPolygon { reason: PolygonDefect::Degenerate })?;
        Ok(Self { parry: ParryShape::Polygon(poly), pose: Pose::new(GVec::new(0.0, 0.0), 0.0), aabb: aabb_of(points) })
    }

    /// Nearest boundary point of this part and whether `p` is inside it.
    fn project(&self, p: Vec2) -> (Vec2, bool) {
        let proj = self.parry.as_shape().project_point(&self.pose, to_glam(p), false);
        (from_glam(proj.point), proj.is_inside)
    }

    fn contact(&self, p: Vec2, index: usize, fallback: impl Fn(Vec2) -> Vec2) -> ObstacleContact {
        let (point, is_inside) = self.project(p);
        let offset = p - point;
        let dist = offset.norm();
        let normal_outward = if is_inside {
            // p is inside: the nearest boundary point lies in the outward direction.
            if dist > 1e-12 { (point - p) / dist } else { fallback(p) }
        } else if dist > 1e-12 {
            offset / dist
        } else {
            fallback(p)
        };
        ObstacleContact {
            obstacle: index,
            point,
            distance: if is_inside { 0.0 } else { dist },
            normal_outward,
            inside: is_inside,
        }
    }

    fn distance(&self, p: Vec2) -> f64 {
        self.parry.as_shape().distance_to_point(&self.pose, to_glam(p), true)
    }

    fn contains(&self, p: Vec2) -> bool {
        self.parry.as_shape().contains_point(&self.pose, to_glam(p))
    }

    fn segment_distance(&self, a: Vec2, b: Vec2) -> f64 {
        let seg = Segment::new(to_glam(a), to_glam(b));
        let identity = Pose::new(GVec::new(0.0, 0.0), 0.0);
        match query::distance(&identity, &seg, &self.pose, self.parry.as_shape()) {
            Ok(d) => d.distance,
            // Every pair used here is supported by parry; fall back to sampling if not.
            Err(_) => sample_segment_distance(a, b, |q| self.distance(q)),
        }
    }
}

/// One obstacle: its exact shape and the convex parts its queries run on (one part for a
/// circle, a rectangle or a strictly convex polygon; the pieces of a non-convex polygon).
#[derive(Clone, Debug)]
pub struct Obstacle {
    shape: ObstacleShape,
    parts: Vec<Convex>,
    /// The pieces as shapes (counter-clockwise strictly convex polygons); empty when the
    /// obstacle is convex (its one part is `shape`).
    piece_shapes: Vec<ObstacleShape>,
    aabb: Aabb2,
    centroid: Vec2,
    /// Translation velocity over the current step, m/s (zero for a static obstacle).
    velocity: Vec2,
}

impl Obstacle {
    /// Builds an obstacle, checking the shape (positive sizes; a polygon simple with non-zero
    /// area; a non-convex one is split into convex pieces). Polygons may be given in either
    /// orientation; they are stored counter-clockwise.
    pub fn new(shape: ObstacleShape) -> Result<Self, WorldError> {
        match shape {
            ObstacleShape::Circle { center, radius } => {
                finite(&[center])?;
                positive("radius", radius)?;
                let r = Vec2::new(radius, radius);
                let aabb = Aabb2::new(center - r, center + r);
                Ok(Self {
                    parts: vec![Convex {
                        parry: ParryShape::Ball(Ball::new(radius)),
                        pose: Pose::new(to_glam(center), 0.0),
                        aabb,
                    }],
                    piece_shapes: Vec::new(),
                    aabb,
                    centroid: center,
                    shape: ObstacleShape::Circle { center, radius },
                    velocity: Vec2::zeros(),
                })
            }
            ObstacleShape::Rectangle { center, half_extents, rotation_rad } => {
                finite(&[center, half_extents])?;
                positive("half_extents[0]", half_extents.x)?;
                positive("half_extents[1]", half_extents.y)?;
                if !rotation_rad.is_finite() {
                    return Err(WorldError::NonFinite);
                }
                let shape = ObstacleShape::Rectangle { center, half_extents, rotation_rad };
                let corners = rectangle_corners(center, half_extents, rotation_rad);
                let aabb = aabb_of(&corners);
                Ok(Self {
                    parts: vec![Convex {
                        parry: ParryShape::Cuboid(Cuboid::new(to_glam(half_extents))),
                        pose: Pose::new(to_glam(center), rotation_rad),
                        aabb,
                    }],
                    piece_shapes: Vec::new(),
                    aabb,
                    centroid: center,
                    shape,
                    velocity: Vec2::zeros(),
                })
            }
            ObstacleShape::Polygon { points } => {
                finite(&points)?;
                let points = simple_ccw(points)?;
                let centroid = points.iter().sum::<Vec2>() / points.len() as f64;
                let aabb = aabb_of(&points);
                let (parts, piece_shapes) = if crate::geom::is_strictly_convex_ccw(&points) {
                    (vec![Convex::polygon(&points)?], Vec::new())
                } else {
                    let pieces = polygon::convex_pieces(&points);
                    let parts = pieces.iter().map(|p| Convex::polygon(p)).collect::<Result<Vec<_>, _>>()?;
                    (parts, pieces.into_iter().map(|points| ObstacleShape::Polygon { points }).collect())
                };
                Ok(Self {
                    parts,
                    piece_shapes,
                    aabb,
                    centroid,
                    shape: ObstacleShape::Polygon { points },
                    velocity: Vec2::zeros(),
                })
            }
        }
    }

    /// The obstacle's geometric description.
    pub fn shape(&self) -> &ObstacleShape {
        &self.shape
    }

    /// True for a circle, a rectangle or a strictly convex polygon; false for a polygon
    /// split into pieces.
    pub fn is_convex(&self) -> bool {
        self.piece_shapes.is_empty()
    }

    /// The convex parts whose union is the obstacle: the shape itself when it is convex, the
    /// pieces (counter-clockwise, strictly convex polygons) of a non-convex polygon. The
    /// safety filters take one condition per part.
    pub fn convex_parts(&self) -> &[ObstacleShape] {
        if self.piece_shapes.is_empty() { std::slice::from_ref(&self.shape) } else { &self.piece_shapes }
    }

    /// The velocity at which the obstacle translates over the current step, world frame, m/s
    /// (zero for a static one). The safety filters keep (v − v_obstacle)·n ≥ −α(d − d_min).
    pub fn velocity_mps(&self) -> Vec2 {
        self.velocity
    }

    /// The same obstacle moving at `velocity_mps` (finite; zero = static).
    pub fn with_velocity(mut self, velocity_mps: Vec2) -> Result<Self, WorldError> {
        finite(&[velocity_mps])?;
        self.velocity = velocity_mps;
        Ok(self)
    }

    /// The same obstacle moved by `offset` (same velocity; a non-convex polygon keeps its
    /// pieces, moved, rather than being split again).
    pub fn translated(&self, offset: Vec2) -> Result<Self, WorldError> {
        let velocity = self.velocity;
        if self.piece_shapes.is_empty() {
            return Obstacle::new(self.shape.translated(offset))?.with_velocity(velocity);
        }
        finite(&[offset])?;
        let piece_shapes: Vec<ObstacleShape> = self.piece_shapes.iter().map(|s| s.translated(offset)).collect();
        let parts = piece_shapes
            .iter()
            .map(|s| match s {
                ObstacleShape::Polygon { points } => Convex::polygon(points),
                _ => unreachable!("pieces are polygons"),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let moved = Aabb2::new(self.aabb.min + offset, self.aabb.max + offset);
        Ok(Self {
            shape: self.shape.translated(offset),
            parts,
            piece_shapes,
            aabb: moved,
            centroid: self.centroid + offset,
            velocity,
        })
    }

    /// Axis-aligned bounding box.
    pub fn aabb(&self) -> Aabb2 {
        self.aabb
    }

    /// Nearest boundary point, distance and outward direction from `p`, exact for the whole
    /// obstacle (for a non-convex polygon, not for one of its pieces).
    pub fn contact(&self, p: Vec2, index: usize) -> ObstacleContact {
        let fallback = |q: Vec2| self.fallback_normal(q);
        if self.piece_shapes.is_empty() {
            return self.parts[0].contact(p, index, fallback);
        }
        if self.contains(p) {
            // Inside: the nearest point of the polygon's own edges (not of a piece's diagonal).
            let ObstacleShape::Polygon { points } = &self.shape else { unreachable!("pieces belong to polygons") };
            let n = points.len();
            let (mut best, mut edge) = ((f64::INFINITY, p), 0);
            for k in 0..n {
                let q = closest_on_segment(points[k], points[(k + 1) % n], p);
                let d2 = (q - p).norm_squared();
                if d2 < best.0 {
                    (best, edge) = ((d2, q), k);
                }
            }
            let dist = best.0.sqrt();
            let normal_outward = if dist > 1e-12 {
                (best.1 - p) / dist
            } else {
                outward_edge_normal(points[edge], points[(edge + 1) % n])
            };
            return ObstacleContact { obstacle: index, point: best.1, distance: 0.0, normal_outward, inside: true };
        }
        let mut best: Option<ObstacleContact> = None;
        for part in &self.parts {
            let c = part.contact(p, index, fallback);
            if best.is_none_or(|b| c.distance < b.distance) {
                best = Some(c);
            }
        }
        best.expect("a polygon has at least one piece")
    }

    /// The contact of each convex part with `p` whose distance is below `range_m` (cheap box
    /// rejection first): for a convex obstacle its [`Obstacle::contact`], for a non-convex one
    /// each piece's own (a piece's nearest point may lie on a diagonal inside the polygon).
    pub fn for_each_part_within(&self, p: Vec2, index: usize, range_m: f64, mut f: impl FnMut(ObstacleContact)) {
        let fallback = |q: Vec2| self.fallback_normal(q);
        for part in &self.parts {
            if !part.aabb.loosened(range_m).contains(p) {
                continue;
            }
            let c = part.contact(p, index, fallback);
            if c.distance < range_m {
                f(c);
            }
        }
    }

    /// Distance from `p` to the obstacle (0 inside).
    pub fn distance(&self, p: Vec2) -> f64 {
        self.parts.iter().map(|part| part.distance(p)).fold(f64::INFINITY, f64::min)
    }

    /// True when `p` is inside or on the obstacle.
    pub fn contains(&self, p: Vec2) -> bool {
        match self.parts.as_slice() {
            [one] => one.contains(p),
            parts => parts.iter().any(|part| part.aabb.contains(p) && part.contains(p)),
        }
    }

    /// Distance between the segment `[a, b]` and the obstacle (0 when they touch).
    pub fn segment_distance(&self, a: Vec2, b: Vec2) -> f64 {
        self.parts.iter().map(|part| part.segment_distance(a, b)).fold(f64::INFINITY, f64::min)
    }

    /// The outline as a closed polygon (a circle as a `segments`-gon), for drawing.
    pub fn outline(&self, segments: usize) -> Vec<Vec2> {
        match &self.shape {
            ObstacleShape::Circle { center, radius } => (0..segments.max(8))
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / segments.max(8) as f64;
                    center + *radius * Vec2::new(a.cos(), a.sin())
                })
                .collect(),
            ObstacleShape::Rectangle { center, half_extents, rotation_rad } => {
                rectangle_corners(*center, *half_extents, *rotation_rad).to_vec()
            }
            ObstacleShape::Polygon { points } => points.clone(),
        }
    }

    /// The boundary of the obstacle grown by `margin` (its Minkowski sum with a disk), as a
    /// closed polygon for drawing; convex corners are rounded with `arc_segments` per quarter
    /// turn, reflex corners mitred.
    pub fn inflated_outline(&self, margin: f64, arc_segments: usize) -> Vec<Vec2> {
        match &self.shape {
            ObstacleShape::Circle { center, radius } => {
                Obstacle::new(ObstacleShape::Circle { center: *center, radius: radius + margin })
                    .map(|o| o.outline(4 * arc_segments.max(2)))
                    .unwrap_or_default()
            }
            _ => {
                let poly = self.outline(0);
                let n = poly.len();
                let mut out = Vec::with_capacity(n * (arc_segments + 1));
                for i in 0..n {
                    let prev = poly[(i + n - 1) % n];
                    let cur = poly[i];
                    let next = poly[(i + 1) % n];
                    let n_in = outward_edge_normal(prev, cur);
                    let n_out = outward_edge_normal(cur, next);
                    if cross(cur - prev, next - cur) < 0.0 {
                        // A reflex corner: the two offset edges meet at the mitre point.
                        out.push(cur + margin * (n_in + n_out) / (1.0 + n_in.dot(&n_out)).max(1e-9));
                        continue;
                    }
                    let a0 = n_in.y.atan2(n_in.x);
                    let mut a1 = n_out.y.atan2(n_out.x);
                    while a1 < a0 {
                        a1 += std::f64::consts::TAU;
                    }
                    let k = arc_segments.max(1);
                    for j in 0..=k {
                        let a = a0 + (a1 - a0) * j as f64 / k as f64;
                        out.push(cur + margin * Vec2::new(a.cos(), a.sin()));
                    }
                }
                out
            }
        }
    }

    fn fallback_normal(&self, p: Vec2) -> Vec2 {
        let d = p - self.centroid;
        if d.norm() > 1e-12 { d.normalize() } else { Vec2::new(1.0, 0.0) }
    }
}

fn closest_on_segment(a: Vec2, b: Vec2, p: Vec2) -> Vec2 {
    let e = b - a;
    let t = ((p - a).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
    a + e * t
}

fn outward_edge_normal(a: Vec2, b: Vec2) -> Vec2 {
    // For a CCW polygon the outward normal of edge a→b is the right-hand normal.
    let d = (b - a).normalize();
    Vec2::new(d.y, -d.x)
}

fn sample_segment_distance(a: Vec2, b: Vec2, f: impl Fn(Vec2) -> f64) -> f64 {
    (0..=256).map(|i| f(a + (b - a) * (i as f64 / 256.0))).fold(f64::INFINITY, f64::min)
}

fn finite(points: &[Vec2]) -> Result<(), WorldError> {
    if points.iter().all(|p| p.x.is_finite() && p.y.is_finite()) { Ok(()) } else { Err(WorldError::NonFinite) }
}

fn positive(what: &'static str, value: f64) -> Result<(), WorldError> {
    if value.is_finite() && value > 0.0 { Ok(()) } else { Err(WorldError::NonPositive { what, value }) }
}

fn rectangle_corners(center: Vec2, half: Vec2, rotation_rad: f64) -> [Vec2; 4] {
    let (s, c) = rotation_rad.sin_cos();
    let rot = |v: Vec2| Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y);
    [
        center + rot(Vec2::new(-half.x, -half.y)),
        center + rot(Vec2::new(half.x, -half.y)),
        center + rot(Vec2::new(half.x, half.y)),
        center + rot(Vec2::new(-half.x, half.y)),
    ]
}

fn aabb_of(points: &[Vec2]) -> Aabb2 {
    let mut min = Vec2::new(f64::INFINITY, f64::INFINITY);
    let mut max = -min;
    for p in points {
        min = min.inf(p);
        max = max.sup(p);
    }
    Aabb2::new(min, max)
}

/// Checks a polygon is simple and non-degenerate; returns it counter-clockwise.
fn simple_ccw(mut points: Vec<Vec2>) -> Result<Vec<Vec2>, WorldError> {
    if points.len() < 3 {
        return Err(WorldError::BadPolygon { reason: PolygonDefect::TooFewPoints { points: points.len() } });
    }
    if points.len() > MAX_POLYGON_POINTS && !crate::geom::is_strictly_convex_ccw(&points) {
        return Err(WorldError::BadPolygon {
            reason: PolygonDefect::TooManyPoints { points: points.len(), max: MAX_POLYGON_POINTS },
        });
    }
    let area = signed_area(&points);
    let scale = aabb_of(&points).extents().norm_squared().max(f64::MIN_POSITIVE);
    let zero_area = WorldError::BadPolygon { reason: PolygonDefect::ZeroArea { area_m2: area } };
    // Points all on one line fold back on themselves; call that zero area, not a crossing.
    let far = points.iter().copied().max_by(|a, b| (a - points[0]).norm().total_cmp(&(b - points[0]).norm()));
    let far = far.unwrap_or(points[0]) - points[0];
    if points.iter().all(|p| cross(far, p - points[0]).abs() <= 1e-9 * scale) {
        return Err(zero_area);
    }
    // Indices in errors are those of the points as given.
    let n = points.len();
    polygon::check_simple(&points).map_err(|e| WorldError::BadPolygon {
        reason: match e {
            NotSimple::RepeatedPoint { index } => PolygonDefect::RepeatedPoint { index, next: (index + 1) % n },
            NotSimple::Crossing { a, b, at } => {
                PolygonDefect::SelfIntersecting { edge_a: a, edge_b: b, points: n, x: at.x, y: at.y }
            }
        },
    })?;
    if area.abs() <= 1e-9 * scale {
        return Err(zero_area);
    }
    if area < 0.0 {
        points.reverse();
    }
    Ok(points)
}

/// A side of the map, as a wall (`world.bounds_are_walls`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum WallSide {
    /// x = min x.
    Left,
    /// x = max x.
    Right,
    /// y = min y.
    Bottom,
    /// y = max y.
    Top,
}

impl WallSide {
    /// The four, in the order [`World::with_walls`] appends them.
    pub const ALL: [WallSide; 4] = [WallSide::Left, WallSide::Right, WallSide::Bottom, WallSide::Top];

    /// `left`, `right`, `bottom` or `top`.
    pub fn name(self) -> &'static str {
        match self {
            WallSide::Left => "left",
            WallSide::Right => "right",
            WallSide::Bottom => "bottom",
            WallSide::Top => "top",
        }
    }
}

/// Which obstacle an index of [`World::obstacles`] is: a `[[world.obstacles]]` entry, or one
/// of the walls that `world.bounds_are_walls` adds after them. Displays with the scenario key
/// (`obstacle world.obstacles[3]`, `the left wall (world.bounds_are_walls)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ObstacleRef {
    /// Entry `i` of `[[world.obstacles]]` (0-based).
    Listed(usize),
    /// A wall on a side of the map.
    Wall(WallSide),
}

impl std::fmt::Display for ObstacleRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ObstacleRef::Listed(i) => write!(f, "obstacle world.obstacles[{i}]"),
            ObstacleRef::Wall(side) => write!(f, "the {} wall (world.bounds_are_walls)", side.name()),
        }
    }
}

/// The environment: bounds and obstacles. Immutable once built.
#[derive(Clone, Debug)]
pub struct World {
    bounds: Aabb2,
    obstacles: Vec<Obstacle>,
    max_obstacle_speed_mps: f64,
    /// How many of the obstacles, at the end of the list, are the walls of the bounds.
    walls: usize,
}

impl World {
    /// A world with the given bounds and obstacles.
    pub fn new(bounds: Aabb2, obstacles: Vec<Obstacle>) -> Result<Self, WorldError> {
        finite(&[bounds.min, bounds.max])?;
        if !(bounds.min.x < bounds.max.x && bounds.min.y < bounds.max.y) {
            return Err(WorldError::BadBounds {
                min_x: bounds.min.x,
                min_y: bounds.min.y,
                max_x: bounds.max.x,
                max_y: bounds.max.y,
            });
        }
        let max_obstacle_speed_mps = obstacles.iter().map(|o| o.velocity.norm()).fold(0.0, f64::max);
        Ok(Self { bounds, obstacles, max_obstacle_speed_mps, walls: 0 })
    }

    /// The same world with the map limits as obstacles (`world.bounds_are_walls`): four
    /// rectangles just outside the bounds, appended after the other obstacles in the order of
    /// [`WallSide::ALL`], each as thick as the map is large (so nothing reaches past one) and
    /// overlapping at the corners. Sensed, filtered against and planned around like any
    /// obstacle. Calling it twice adds nothing.
    pub fn with_walls(mut self) -> Self {
        if self.walls > 0 {
            return self;
        }
        let (lo, hi) = (self.bounds.min, self.bounds.max);
        let size = hi - lo;
        let t = size.x.max(size.y);
        let centre = 0.5 * (lo + hi);
        let half = 0.5 * size;
        let rect = |center: Vec2, half_extents: Vec2| {
            Obstacle::new(ObstacleShape::Rectangle { center, half_extents, rotation_rad: 0.0 })
                .expect("walls of valid bounds are valid rectangles")
        };
        for side in WallSide::ALL {
            let wall = match side {
                WallSide::Left => rect(Vec2::new(lo.x - 0.5 * t, centre.y), Vec2::new(0.5 * t, half.y + t)),
                WallSide::Right => rect(Vec2::new(hi.x + 0.5 * t, centre.y), Vec2::new(0.5 * t, half.y + t)),
                WallSide::Bottom => rect(Vec2::new(centre.x, lo.y - 0.5 * t), Vec2::new(half.x + t, 0.5 * t)),
                WallSide::Top => rect(Vec2::new(centre.x, hi.y + 0.5 * t), Vec2::new(half.x + t, 0.5 * t)),
            };
            self.obstacles.push(wall);
        }
        self.walls = WallSide::ALL.len();
        self
    }

    /// The same world without its walls (for drawing: they lie outside the map).
    pub fn without_walls(&self) -> World {
        let mut w = self.clone();
        w.obstacles.truncate(w.obstacles.len() - w.walls);
        w.walls = 0;
        w.max_obstacle_speed_mps = w.obstacles.iter().map(|o| o.velocity.norm()).fold(0.0, f64::max);
        w
    }

    /// How many obstacles are walls of the bounds (0 or 4; they come last).
    pub fn wall_count(&self) -> usize {
        self.walls
    }

    /// The obstacles that are not walls (the `[[world.obstacles]]` entries, in order).
    pub fn listed_obstacles(&self) -> &[Obstacle] {
        &self.obstacles[..self.obstacles.len() - self.walls]
    }

    /// Which obstacle index `i` of [`World::obstacles`] is.
    pub fn obstacle_ref(&self, i: usize) -> ObstacleRef {
        let listed = self.obstacles.len() - self.walls;
        if i < listed { ObstacleRef::Listed(i) } else { ObstacleRef::Wall(WallSide::ALL[(i - listed) % 4]) }
    }

    /// The map limits.
    pub fn bounds(&self) -> Aabb2 {
        self.bounds
    }

    /// The fastest obstacle's speed, m/s (0 when none moves).
    pub fn max_obstacle_speed_mps(&self) -> f64 {
        self.max_obstacle_speed_mps
    }

    /// Replaces obstacle `index` (a moving obstacle's pose and velocity for the next step).
    /// Panics if `index` is out of range.
    pub fn set_obstacle(&mut self, index: usize, obstacle: Obstacle) {
        self.obstacles[index] = obstacle;
        self.max_obstacle_speed_mps = self.obstacles.iter().map(|o| o.velocity.norm()).fold(0.0, f64::max);
    }

    /// All obstacles, in scenario order.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// Distance from `p` to the nearest obstacle (0 inside one; +∞ with no obstacles).
    pub fn distance(&self, p: Vec2) -> f64 {
        self.obstacles.iter().map(|o| o.distance(p)).fold(f64::INFINITY, f64::min)
    }

    /// Signed distance to the nearest obstacle surface: negative inside an obstacle.
    pub fn signed_distance(&self, p: Vec2) -> f64 {
        self.obstacles.iter().enumerate().map(|(i, o)| o.contact(p, i).signed_distance(p)).fold(f64::INFINITY, f64::min)
    }

    /// The nearest obstacle's contact, if there is any obstacle.
    pub fn nearest(&self, p: Vec2) -> Option<ObstacleContact> {
        let mut best: Option<ObstacleContact> = None;
        for (i, o) in self.obstacles.iter().enumerate() {
            let c = o.contact(p, i);
            if best.is_none_or(|b| c.signed_distance(p) < b.signed_distance(p)) {
                best = Some(c);
            }
        }
        best
    }

    /// Calls `f` with the contact of every obstacle closer to `p` than `range_m`,
    /// in obstacle order. Allocates nothing; cheap bounding-box rejection first.
    pub fn for_each_within(&self, p: Vec2, range_m: f64, mut f: impl FnMut(ObstacleContact)) {
        for (i, o) in self.obstacles.iter().enumerate() {
            if !o.aabb.loosened(range_m).contains(p) {
                continue;
            }
            let c = o.contact(p, i);
            if c.distance < range_m {
                f(c);
            }
        }
    }

    /// Calls `f` with the contact of every convex part (see [`Obstacle::convex_parts`])
    /// closer to `p` than `range_m`, in obstacle order, each naming its obstacle. For convex
    /// obstacles the same as [`World::for_each_within`]; the safety filters use this, one
    /// condition per part. Allocates nothing.
    pub fn for_each_part_within(&self, p: Vec2, range_m: f64, mut f: impl FnMut(ObstacleContact)) {
        for (i, o) in self.obstacles.iter().enumerate() {
            if o.aabb.loosened(range_m).contains(p) {
                o.for_each_part_within(p, i, range_m, &mut f);
            }
        }
    }

    /// True when `p` lies inside (or on) any obstacle.
    pub fn in_obstacle(&self, p: Vec2) -> bool {
        self.obstacles.iter().any(|o| o.aabb.contains(p) && o.contains(p))
    }

    /// Smallest distance between the segment `[a, b]` and any obstacle (+∞ with none).
    pub fn segment_distance(&self, a: Vec2, b: Vec2) -> f64 {
        let seg_box = Aabb2::new(a.inf(&b), a.sup(&b));
        let mut best = f64::INFINITY;
        for o in &self.obstacles {
            // Bounding-box gap is a lower bound on the true distance.
            let gap = box_gap(&seg_box, &o.aabb);
            if gap >= best {
                continue;
            }
            best = best.min(o.segment_distance(a, b));
        }
        best
    }

    /// The gap between obstacles `i` and `j`: the distance between their closest points
    /// (0 when they touch), metres: the least gap between a convex part of one and of the
    /// other, each from alternating projections started at `near` (they converge to the
    /// closest pair of two convex sets).
    pub fn gap_between(&self, i: usize, j: usize, near: Vec2) -> f64 {
        let (a, b) = (&self.obstacles[i], &self.obstacles[j]);
        let mut best = f64::INFINITY;
        for pa in &a.parts {
            for pb in &b.parts {
                best = best.min(convex_gap(pa, pb, near));
            }
        }
        best
    }

    /// How deep the segment `[a, b]` reaches into the obstacles: the largest depth
    /// `−signed_distance` of any of its points inside any obstacle, metres; 0 when it touches
    /// none. With `obstacle`, which obstacle holds the deepest point.
    ///
    /// The signed distance to a convex set is a convex function, so along the segment it has
    /// one minimum, found by golden-section search to 1e-9 of the segment's length.
    pub fn segment_penetration(&self, a: Vec2, b: Vec2) -> (f64, Option<usize>) {
        let seg_box = Aabb2::new(a.inf(&b), a.sup(&b));
        let mut best = (0.0, None);
        for (i, o) in self.obstacles.iter().enumerate() {
            if box_gap(&seg_box, &o.aabb) > 0.0 || o.segment_distance(a, b) > 0.0 {
                continue;
            }
            let depth = |t: f64| {
                let p = a + t * (b - a);
                -o.contact(p, i).signed_distance(p)
            };
            let d = if o.is_convex() {
                let t = deepest_along(depth);
                depth(t).max(depth(0.0)).max(depth(1.0))
            } else {
                // The depth into a non-convex polygon need not have one maximum: take the
                // deepest point of the segment in each convex piece, measured in the polygon.
                let mut d = depth(0.0).max(depth(1.0));
                for part in &o.parts {
                    if part.segment_distance(a, b) > 0.0 {
                        continue;
                    }
                    let t = deepest_along(|t| {
                        let p = a + t * (b - a);
                        let (q, inside) = part.project(p);
                        if inside { (q - p).norm() } else { -(q - p).norm() }
                    });
                    d = d.max(depth(t));
                }
                d
            };
            if d > best.0 {
                best = (d, Some(i));
            }
        }
        best
    }

    /// True when the segment keeps at least `clearance_m` from every obstacle and stays
    /// inside the bounds.
    pub fn segment_is_clear(&self, a: Vec2, b: Vec2, clearance_m: f64) -> bool {
        self.bounds.contains(a) && self.bounds.contains(b) && self.segment_distance(a, b) >= clearance_m
    }
}

/// Where on [0, 1] the concave `depth` is largest, by golden-section search to 1e-9.
fn deepest_along(depth: impl Fn(f64) -> f64) -> f64 {
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let (mut x1, mut x2) = (hi - INV_PHI * (hi - lo), lo + INV_PHI * (hi - lo));
    let (mut f1, mut f2) = (depth(x1), depth(x2));
    while hi - lo > 1e-9 {
        // Maximise the depth (minimise the convex signed distance).
        if f1 > f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - INV_PHI * (hi - lo);
            f1 = depth(x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + INV_PHI * (hi - lo);
            f2 = depth(x2);
        }
    }
    0.5 * (lo + hi)
}

/// The distance between two convex parts (0 when they touch), alternating projections from
/// `near`.
fn convex_gap(a: &Convex, b: &Convex, near: Vec2) -> f64 {
    let mut pb = b.project(near).0;
    let mut pa = a.project(pb).0;
    for _ in 0..64 {
        let nb = b.project(pa).0;
        let na = a.project(nb).0;
        let moved = (na - pa).norm() + (nb - pb).norm();
        (pa, pb) = (na, nb);
        if moved < 1e-12 {
            break;
        }
    }
    if a.contains(pb) || b.contains(pa) { 0.0 } else { (pa - pb).norm() }
}

fn box_gap(a: &Aabb2, b: &Aabb2) -> f64 {
    let dx = (b.min.x - a.max.x).max(a.min.x - b.max.x).max(0.0);
    let dy = (b.min.y - a.max.y).max(a.min.y - b.max.y).max(0.0);
    (dx * dx + dy * dy).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    use crate::test_util::v;

    fn world() -> World {
        World::new(
            Aabb2::new(v(-10.0, -10.0), v(10.0, 10.0)),
            vec![
                Obstacle::new(ObstacleShape::Circle { center: v(0.0, 0.0), radius: 1.0 }).unwrap(),
                Obstacle::new(ObstacleShape::Rectangle {
                    center: v(5.0, 0.0),
                    half_extents: v(1.0, 0.5),
                    rotation_rad: std::f64::consts::FRAC_PI_2,
                })
                .unwrap(),
                Obstacle::new(ObstacleShape::Polygon { points: vec![v(-5.0, -5.0), v(-5.0, -3.0), v(-3.0, -5.0)] })
                    .unwrap(),
            ],
        )
        .unwrap()
    }

    #[test]
    fn the_gap_between_two_obstacles_is_their_distance() {
        let w = World::new(
            Aabb2::new(v(-10.0, -10.0), v(10.0, 10.0)),
            vec![
                Obstacle::new(ObstacleShape::Circle { center: v(0.0, 1.3), radius: 0.6 }).unwrap(),
                Obstacle::new(ObstacleShape::Circle { center: v(0.0, -1.4), radius: 0.6 }).unwrap(),
                Obstacle::new(ObstacleShape::Rectangle {
                    center: v(5.0, 0.0),
                    half_extents: v(1.0, 0.5),
                    rotation_rad: 0.0,
                })
                .unwrap(),
            ],
        )
        .unwrap();
        assert_relative_eq!(w.gap_between(0, 1, v(-2.0, 0.0)), 1.5, epsilon = 1e-9);
        // Circle to box: from (0, -1.4) r 0.6 to the box's left face at x = 4.
        let d = w.gap_between(1, 2, v(2.0, 0.0));
        let exact = (v(4.0, -0.5) - v(0.0, -1.4)).norm() - 0.6;
        assert_relative_eq!(d, exact, epsilon = 1e-6);
    }

    #[test]
    fn segment_penetration_is_the_deepest_point() {
        let w = world();
        // Through the unit circle's centre: 1 m deep.
        let (d, o) = w.segment_penetration(v(-3.0, 0.0), v(3.0, 0.0));
        assert_relative_eq!(d, 1.0, epsilon = 1e-8);
        assert_eq!(o, Some(0));
        // A chord at y = 0.6: depth 1 − 0.6.
        let (d, _) = w.segment_penetration(v(-2.0, 0.6), v(2.0, 0.6));
        assert_relative_eq!(d, 0.4, epsilon = 1e-8);
        // Clear of every obstacle, and one that only starts inside.
        assert_eq!(w.segment_penetration(v(-2.0, 1.5), v(2.0, 1.5)), (0.0, None));
        let (d, _) = w.segment_penetration(v(0.0, 0.5), v(0.0, 5.0));
        assert_relative_eq!(d, 0.5, epsilon = 1e-8);
    }

    #[test]
    fn circle_contact_is_exact_and_points_away() {
        let w = world();
        let c = w.obstacles()[0].contact(v(3.0, 0.0), 0);
        assert_relative_eq!(c.distance, 2.0, epsilon = 1e-12);
        assert_relative_eq!(c.point, v(1.0, 0.0), epsilon = 1e-12);
        assert_relative_eq!(c.normal_outward, v(1.0, 0.0), epsilon = 1e-12);
        let inside = w.obstacles()[0].contact(v(0.5, 0.0), 0);
        assert!(inside.inside);
        assert_eq!(inside.distance, 0.0);
        assert_relative_eq!(inside.normal_outward, v(1.0, 0.0), epsilon = 1e-12);
        assert_relative_eq!(inside.signed_distance(v(0.5, 0.0)), -0.5, epsilon = 1e-12);
    }

    #[test]
    fn rotated_rectangle_distance() {
        let w = world();
        // Rotated by 90°: the long side is vertical, 0.5 m half width in x.
        assert_relative_eq!(w.obstacles()[1].distance(v(7.0, 0.0)), 1.5, epsilon = 1e-12);
        assert_relative_eq!(w.obstacles()[1].distance(v(5.0, 3.0)), 2.0, epsilon = 1e-12);
    }

    #[test]
    fn clockwise_polygon_is_stored_ccw_and_bad_polygons_rejected() {
        let w = world();
        let ObstacleShape::Polygon { points } = w.obstacles()[2].shape() else { panic!() };
        assert!(signed_area(points) > 0.0);
        assert!(w.obstacles()[2].is_convex());
        let dart =
            Obstacle::new(ObstacleShape::Polygon { points: vec![v(0.0, 0.0), v(2.0, 0.0), v(0.5, 0.5), v(0.0, 2.0)] })
                .unwrap();
        assert!(!dart.is_convex());
        assert_eq!(dart.convex_parts().len(), 2);
        let err = Obstacle::new(ObstacleShape::Polygon { points: vec![v(0.0, 0.0), v(1.0, 0.0)] }).unwrap_err();
        assert_eq!(err.to_string(), "polygon is given by 2 points; at least 3 are needed");
        let err =
            Obstacle::new(ObstacleShape::Polygon { points: vec![v(0.0, 0.0), v(1.0, 1.0), v(2.0, 2.0)] }).unwrap_err();
        assert!(err.to_string().contains("is (nearly) zero"), "{err}");
        let bow = vec![v(0.0, 0.0), v(2.0, 2.0), v(2.0, 0.0), v(0.0, 2.0)];
        let err = Obstacle::new(ObstacleShape::Polygon { points: bow }).unwrap_err();
        assert_eq!(
            err.to_string(),
            "polygon is self-intersecting: edge 0 (points 0→1) and edge 2 (points 2→3) meet at (1, 1)"
        );
        let twice = vec![v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 0.0)];
        let err = Obstacle::new(ObstacleShape::Polygon { points: twice }).unwrap_err();
        assert_eq!(err.to_string(), "polygon is not simple: points 3 and 0 are the same point");
    }

    /// An L: the 4 × 3 box without [1, 4] × [1, 3].
    fn l_shape() -> Obstacle {
        let pts = vec![v(0.0, 0.0), v(4.0, 0.0), v(4.0, 1.0), v(1.0, 1.0), v(1.0, 3.0), v(0.0, 3.0)];
        Obstacle::new(ObstacleShape::Polygon { points: pts }).unwrap()
    }

    #[test]
    fn a_non_convex_polygon_answers_for_the_whole_polygon() {
        let l = l_shape();
        // In the notch: two edges are 1 m away.
        let p = v(2.0, 1.8);
        let c = l.contact(p, 0);
        assert_relative_eq!(c.distance, 0.8, epsilon = 1e-12);
        assert!((c.point - v(2.0, 1.0)).norm() < 1e-12 && !c.inside);
        assert_relative_eq!(l.distance(p), 0.8, epsilon = 1e-12);
        // Inside, next to the piece diagonal: the nearest point is on the polygon's edge.
        let q = v(0.9, 2.0);
        let c = l.contact(q, 0);
        assert!(c.inside && l.contains(q));
        assert_relative_eq!((c.point - q).norm(), 0.1, epsilon = 1e-12);
        assert_relative_eq!(c.signed_distance(q), -0.1, epsilon = 1e-12);
        assert!(!l.contains(v(2.0, 2.0)) && l.contains(v(0.5, 2.5)) && l.contains(v(3.5, 0.5)));
        // Each piece reports its own condition.
        let mut parts = 0;
        l.for_each_part_within(v(1.5, 1.5), 0, 1.0, |c| {
            parts += 1;
            assert!(c.distance < 1.0);
        });
        assert_eq!(parts, 2);
        // A segment across the notch does not touch; one through the corner does.
        assert!(l.segment_distance(v(1.5, 2.9), v(3.9, 1.5)) > 0.3);
        assert_relative_eq!(l.segment_distance(v(0.5, 0.5), v(3.0, 3.0)), 0.0);
        let w = World::new(
            Aabb2::new(v(-5.0, -5.0), v(5.0, 5.0)),
            vec![l.clone(), Obstacle::new(ObstacleShape::Circle { center: v(3.0, 2.5), radius: 0.5 }).unwrap()],
        )
        .unwrap();
        assert_relative_eq!(w.gap_between(0, 1, v(2.0, 2.0)), 1.5 - 0.5, epsilon = 1e-9);
        let (depth, o) = w.segment_penetration(v(0.5, -1.0), v(0.5, 4.0));
        assert_relative_eq!(depth, 0.5, epsilon = 1e-6);
        assert_eq!(o, Some(0));
        // Moving keeps the pieces.
        let moved = l.translated(v(10.0, 0.0)).unwrap();
        assert_relative_eq!(moved.distance(v(12.0, 1.8)), 0.8, epsilon = 1e-12);
        assert_eq!(moved.convex_parts().len(), 2);
    }

    fn brute_distance(points: &[Vec2], p: Vec2) -> f64 {
        (0..points.len())
            .map(|k| (closest_on_segment(points[k], points[(k + 1) % points.len()], p) - p).norm())
            .fold(f64::INFINITY, f64::min)
    }

    fn winding(p: &[Vec2], q: Vec2) -> bool {
        crate::test_util::winding_number(p, q) != 0
    }

    proptest::proptest! {
        #[test]
        fn star_polygon_queries_are_exact(
            radii in proptest::collection::vec(0.3f64..3.0, 3..30),
            probes in proptest::collection::vec((-4.0f64..4.0, -4.0f64..4.0), 40),
        ) {
            let n = radii.len();
            let pts: Vec<Vec2> = radii.iter().enumerate().map(|(i, r)| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                v(r * a.cos(), r * a.sin())
            }).collect();
            let Ok(o) = Obstacle::new(ObstacleShape::Polygon { points: pts.clone() }) else { return Ok(()) };
            for (x, y) in probes {
                let p = v(x, y);
                let exact = brute_distance(&pts, p);
                let inside = winding(&pts, p);
                if exact < 1e-9 { continue; }
                proptest::prop_assert_eq!(o.contains(p), inside, "{:?}", p);
                let c = o.contact(p, 0);
                proptest::prop_assert!((c.point - p).norm() - exact < 1e-9 && exact - (c.point - p).norm() < 1e-9);
                proptest::prop_assert_eq!(c.inside, inside);
                let want = if inside { 0.0 } else { exact };
                proptest::prop_assert!((o.distance(p) - want).abs() < 1e-9);
                // The normal points away from the obstacle along the line to the nearest point:
                // from it to p outside, from p to it inside. (A step along it need not increase
                // the distance to a non-convex polygon: near its medial axis, the other side
                // of a notch comes closer.)
                let towards = if inside { c.point - p } else { p - c.point };
                proptest::prop_assert!((towards / exact - c.normal_outward).norm() < 1e-6, "{:?}", p);
            }
        }
    }

    #[test]
    fn segment_distance_matches_sampling() {
        let w = world();
        let (a, b) = (v(-3.0, 2.0), v(3.0, 2.0));
        assert_relative_eq!(w.segment_distance(a, b), 1.0, epsilon = 1e-9);
        let sampled = sample_segment_distance(v(-6.0, 4.0), v(8.0, -3.0), |q| w.distance(q));
        assert!(w.segment_distance(v(-6.0, 4.0), v(8.0, -3.0)) <= sampled + 1e-12);
        assert_eq!(w.segment_distance(v(-3.0, 0.0), v(3.0, 0.0)), 0.0);
    }

    #[test]
    fn for_each_within_reports_only_near_obstacles() {
        let w = world();
        let mut seen = vec![];
        w.for_each_within(v(2.5, 0.0), 2.0, |c| seen.push(c.obstacle));
        // The rectangle is exactly 2.0 m away: outside a range of 2.0, inside 2.1.
        assert_eq!(seen, vec![0]);
        seen.clear();
        w.for_each_within(v(2.5, 0.0), 2.1, |c| seen.push(c.obstacle));
        assert_eq!(seen, vec![0, 1]);
        assert!(w.in_obstacle(v(5.0, 0.9)));
        assert!(!w.in_obstacle(v(5.6, 0.0)));
    }

    #[test]
    fn inflated_outline_keeps_margin() {
        let w = world();
        for o in w.obstacles() {
            for p in o.inflated_outline(0.5, 8) {
                assert_relative_eq!(o.distance(p), 0.5, epsilon = 1e-9);
            }
        }
    }

    #[test]
    fn bad_bounds_rejected() {
        assert!(World::new(Aabb2::new(v(1.0, 0.0), v(0.0, 1.0)), vec![]).is_err());
    }
}
