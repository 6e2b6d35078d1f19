//! The scenario sections every layer shares: `[world]`, `[start]` and `[goal]`.
//!
//! These keys are read by tools outside the project, so their names are fixed (see
//! `docs/scenarios.md`). Parsing is serde with `deny_unknown_fields`; [`WorldConfig::build`]
//! validates once and returns the [`World`], naming the key of any problem.

use crate::error::{InvalidKey, Short, require_coordinate, require_finite, require_length};
use crate::geom::{Aabb2, Vec2};
use crate::world::{Obstacle, ObstacleShape, World, WorldError};
use serde::{Deserialize, Serialize};

/// `[world]`: bounds and obstacles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldConfig {
    /// `[min corner, max corner]`, metres. Required.
    #[serde(deserialize_with = "crate::exact::corners")]
    pub bounds: [[f64; 2]; 2],
    /// `[[world.obstacles]]`, default none.
    #[serde(default)]
    pub obstacles: Vec<ObstacleConfig>,
    /// The map limits are walls too: sensed by the leaders, kept away from by every safety
    /// filter and the planners' clearance (`World::with_walls`); default false (the limits
    /// only bound the planners' search).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub bounds_are_walls: bool,
}

/// The `shape` of an obstacle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeKind {
    /// `center`, `radius`.
    Circle,
    /// `center`, `half_extents`, optional `rotation_deg` (default 0).
    Rectangle,
    /// `points`: a simple polygon (no two edges cross), convex or not, either orientation.
    Polygon,
}

/// One `[[world.obstacles]]` entry.
///
/// Flat on purpose: every key is known to serde, so an unknown key is reported at its own
/// line, and [`ObstacleConfig::to_shape`] names a key that does not belong to the shape.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleConfig {
    /// `circle | rectangle | polygon`.
    pub shape: ShapeKind,
    /// Centre (circle, rectangle).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "crate::exact::opt_pair")]
    pub center: Option<[f64; 2]>,
    /// Radius (circle), metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Half width and half height (rectangle), metres.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "crate::exact::opt_pair")]
    pub half_extents: Option<[f64; 2]>,
    /// Rotation (rectangle), degrees counter-clockwise; default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_deg: Option<f64>,
    /// Vertices (polygon), simple, convex or not, clockwise or counter-clockwise.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "crate::exact::opt_pairs")]
    pub points: Option<Vec<[f64; 2]>>,
    /// A moving obstacle: constant velocity `[vx, vy]`, m/s; the shape as written is where it
    /// is at t = 0. Not with `track`.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "crate::exact::opt_pair")]
    pub velocity_mps: Option<[f64; 2]>,
    /// A moving obstacle: `[[t_s, x, y], …]`, times strictly increasing: where its reference
    /// point (a circle's or rectangle's centre, a polygon's vertex mean) is at each time,
    /// linear in between, held at the first point before the first time and at the last after
    /// the last. The shape as written gives its form. Not with `velocity_mps`.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "crate::exact::opt_triples")]
    pub track: Option<Vec<[f64; 3]>>,
}

/// The fastest an obstacle may move, m/s.
pub const MAX_OBSTACLE_SPEED_MPS: f64 = 1000.0;

/// How an obstacle moves (translation only; MATH.md §10.7).
#[derive(Clone, Debug, PartialEq)]
pub enum ObstacleMotion {
    /// At a constant velocity from where the shape is written, m/s.
    Velocity(Vec2),
    /// Along a piecewise-linear track of (t_s, reference point), times increasing.
    Track(Vec<(f64, Vec2)>),
}

impl ObstacleMotion {
    /// The obstacle's displacement at `t_s` from the shape as written (whose reference point
    /// is `reference`).
    pub fn offset_at(&self, reference: Vec2, t_s: f64) -> Vec2 {
        match self {
            ObstacleMotion::Velocity(v) => v * t_s,
            ObstacleMotion::Track(points) => track_position(points, t_s) - reference,
        }
    }
}

/// Where a piecewise-linear track is at `t_s` (held at its ends).
fn track_position(points: &[(f64, Vec2)], t_s: f64) -> Vec2 {
    let (first, last) = (points[0], points[points.len() - 1]);
    if t_s <= first.0 {
        return first.1;
    }
    if t_s >= last.0 {
        return last.1;
    }
    let i = points.partition_point(|(t, _)| *t <= t_s);
    let ((t0, p0), (t1, p1)) = (points[i - 1], points[i]);
    p0 + (p1 - p0) * ((t_s - t0) / (t1 - t0))
}

fn vec2(a: [f64; 2]) -> Vec2 {
    Vec2::new(a[0], a[1])
}

fn finite2(key: &str, a: [f64; 2]) -> Result<Vec2, InvalidKey> {
    require_coordinate(&format!("{key}[0]"), a[0])?;
    require_coordinate(&format!("{key}[1]"), a[1])?;
    Ok(vec2(a))
}

impl ObstacleConfig {
    /// How this obstacle moves (`None`: static), validated. Key paths are relative to this
    /// obstacle's table.
    pub fn motion(&self) -> Result<Option<ObstacleMotion>, InvalidKey> {
        match (&self.velocity_mps, &self.track) {
            (Some(_), Some(_)) => Err(InvalidKey::new("track", "give either velocity_mps or track, not both")),
            (Some(v), None) => {
                let v = finite2("velocity_mps", *v)?;
                if v.norm() > MAX_OBSTACLE_SPEED_MPS {
                    return Err(InvalidKey::new(
                        "velocity_mps",
                        format!("speed {} m/s is above {MAX_OBSTACLE_SPEED_MPS} m/s", Short(v.norm())),
                    ));
                }
                Ok(Some(ObstacleMotion::Velocity(v)))
            }
            (None, Some(track)) => {
                if track.is_empty() {
                    return Err(InvalidKey::new("track", "needs at least one point [t_s, x, y]"));
                }
                let mut points: Vec<(f64, Vec2)> = Vec::with_capacity(track.len());
                for (i, [t, x, y]) in track.iter().copied().enumerate() {
                    require_finite(&format!("track[{i}][0]"), t)?;
                    let p = finite2(&format!("track[{i}]"), [x, y])?;
                    if let Some(&(t_prev, p_prev)) = points.last() {
                        if t <= t_prev {
                            return Err(InvalidKey::new(
                                format!("track[{i}][0]"),
                                format!("times must increase: {} s after {} s", Short(t), Short(t_prev)),
                            ));
                        }
                        let speed = (p - p_prev).norm() / (t - t_prev);
                        if speed > MAX_OBSTACLE_SPEED_MPS {
                            return Err(InvalidKey::new(
                                format!("track[{i}]"),
                                format!("speed {} m/s is above {MAX_OBSTACLE_SPEED_MPS} m/s", Short(speed)),
                            ));
                        }
                    }
                    points.push((t, p));
                }
                Ok(Some(ObstacleMotion::Track(points)))
            }
            (None, None) => Ok(None),
        }
    }

    /// Fills documented defaults (`rotation_deg = 0` for rectangles).
    pub fn resolve(&mut self) {
        if self.shape == ShapeKind::Rectangle && self.rotation_deg.is_none() {
            self.rotation_deg = Some(0.0);
        }
    }

    /// The validated shape. Key paths are relative to this obstacle's table.
    pub fn to_shape(&self) -> Result<ObstacleShape, InvalidKey> {
        let allowed: &[&str] = match self.shape {
            ShapeKind::Circle => &["center", "radius"],
            ShapeKind::Rectangle => &["center", "half_extents", "rotation_deg"],
            ShapeKind::Polygon => &["points"],
        };
        let present = [
            ("center", self.center.is_some()),
            ("radius", self.radius.is_some()),
            ("half_extents", self.half_extents.is_some()),
            ("rotation_deg", self.rotation_deg.is_some()),
            ("points", self.points.is_some()),
        ];
        let shape_name = match self.shape {
            ShapeKind::Circle => "circle",
            ShapeKind::Rectangle => "rectangle",
            ShapeKind::Polygon => "polygon",
        };
        for (key, is_set) in present {
            if is_set && !allowed.contains(&key) {
                return Err(InvalidKey::new(
                    key,
                    format!("not used by shape = \"{shape_name}\" (it takes {})", allowed.join(", ")),
                ));
            }
        }
        let need = |key: &str| InvalidKey::new(key, format!("missing: shape = \"{shape_name}\" needs it"));
        match self.shape {
            ShapeKind::Circle => {
                let center = finite2("center", self.center.ok_or_else(|| need("center"))?)?;
                let radius = self.radius.ok_or_else(|| need("radius"))?;
                require_length("radius", radius)?;
                Ok(ObstacleShape::Circle { center, radius })
            }
            ShapeKind::Rectangle => {
                let center = finite2("center", self.center.ok_or_else(|| need("center"))?)?;
                let half = self.half_extents.ok_or_else(|| need("half_extents"))?;
                require_length("half_extents[0]", half[0])?;
                require_length("half_extents[1]", half[1])?;
                let rotation_deg = self.rotation_deg.unwrap_or(0.0);
                require_finite("rotation_deg", rotation_deg)?;
                Ok(ObstacleShape::Rectangle {
                    center,
                    half_extents: vec2(half),
                    rotation_rad: rotation_deg.to_radians(),
                })
            }
            ShapeKind::Polygon => {
                let pts = self.points.as_ref().ok_or_else(|| need("points"))?;
                let points = pts
                    .iter()
                    .enumerate()
                    .map(|(i, p)| finite2(&format!("points[{i}]"), *p))
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(ObstacleShape::Polygon { points })
            }
        }
    }
}

impl WorldConfig {
    /// The moving obstacles: (index, motion, the shape as written), validated.
    pub fn motions(&self) -> Result<Vec<(usize, ObstacleMotion, ObstacleShape)>, InvalidKey> {
        let mut out = Vec::new();
        for (i, oc) in self.obstacles.iter().enumerate() {
            let at = format!("obstacles[{i}]");
            if let Some(m) = oc.motion().map_err(|e| e.within(&at))? {
                out.push((i, m, oc.to_shape().map_err(|e| e.within(&at))?));
            }
        }
        Ok(out)
    }

    /// Fills documented defaults in place.
    pub fn resolve(&mut self) {
        self.obstacles.iter_mut().for_each(ObstacleConfig::resolve);
    }

    /// Validates and builds the world. Key paths are relative to `[world]`.
    pub fn build(&self) -> Result<World, InvalidKey> {
        let min = finite2("bounds[0]", self.bounds[0])?;
        let max = finite2("bounds[1]", self.bounds[1])?;
        if !(min.x < max.x && min.y < max.y) {
            return Err(InvalidKey::new(
                "bounds",
                format!(
                    "min corner [{}, {}] must be below and left of max corner [{}, {}]",
                    Short(min.x),
                    Short(min.y),
                    Short(max.x),
                    Short(max.y)
                ),
            ));
        }
        let mut obstacles = Vec::with_capacity(self.obstacles.len());
        for (i, oc) in self.obstacles.iter().enumerate() {
            let at = format!("obstacles[{i}]");
            let shape = oc.to_shape().map_err(|e| e.within(&at))?;
            let key = match oc.shape {
                ShapeKind::Polygon => "points",
                ShapeKind::Circle => "radius",
                ShapeKind::Rectangle => "half_extents",
            };
            let motion = oc.motion().map_err(|e| e.within(&at))?;
            // A tracked obstacle starts where its track is at t = 0.
            let shape = match &motion {
                Some(m @ ObstacleMotion::Track(_)) => {
                    let offset = m.offset_at(shape.reference_point(), 0.0);
                    shape.translated(offset)
                }
                _ => shape,
            };
            let obstacle =
                Obstacle::new(shape).map_err(|e: WorldError| InvalidKey::new(key, e.to_string()).within(&at))?;
            obstacles.push(obstacle);
        }
        let world =
            World::new(Aabb2::new(min, max), obstacles).map_err(|e| InvalidKey::new("bounds", e.to_string()))?;
        Ok(if self.bounds_are_walls { world.with_walls() } else { world })
    }
}

/// `[start]`: where the swarm starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartConfig {
    /// Head centre at t = 0, metres. Required.
    #[serde(deserialize_with = "crate::exact::pair")]
    pub position: [f64; 2],
    /// Initial travel direction, degrees counter-clockwise from +x; default 0.
    #[serde(default)]
    pub heading_deg: f64,
}

impl StartConfig {
    /// Validated start pose. Key paths are relative to `[start]`.
    pub fn pose(&self) -> Result<crate::geom::Pose2, InvalidKey> {
        let position = finite2("position", self.position)?;
        require_finite("heading_deg", self.heading_deg)?;
        Ok(crate::geom::Pose2 { position, heading_rad: self.heading_deg.to_radians() })
    }
}

/// `[goal]`: where the swarm should go.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalConfig {
    /// Goal point, metres. Required.
    #[serde(deserialize_with = "crate::exact::pair")]
    pub position: [f64; 2],
    /// Arrival radius for the head centre, metres; default 0.5.
    #[serde(default = "GoalConfig::default_radius")]
    pub radius: f64,
}

impl GoalConfig {
    /// Default arrival radius, metres.
    pub const DEFAULT_RADIUS_M: f64 = 0.5;

    fn default_radius() -> f64 {
        Self::DEFAULT_RADIUS_M
    }

    /// Validated goal point. Key paths are relative to `[goal]`.
    pub fn point(&self) -> Result<Vec2, InvalidKey> {
        let p = finite2("position", self.position)?;
        require_length("radius", self.radius)?;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(center: [f64; 2], radius: f64) -> ObstacleConfig {
        ObstacleConfig {
            shape: ShapeKind::Circle,
            center: Some(center),
            radius: Some(radius),
            half_extents: None,
            rotation_deg: None,
            points: None,
            velocity_mps: None,
            track: None,
        }
    }

    #[test]
    fn builds_world_and_names_bad_keys() {
        let mut cfg = WorldConfig {
            bounds: [[0.0, 0.0], [10.0, 5.0]],
            obstacles: vec![circle([2.0, 2.0], 1.0), circle([5.0, 2.0], -1.0)],
            bounds_are_walls: false,
        };
        let err = cfg.build().unwrap_err().within("world");
        assert_eq!(err.key, "world.obstacles[1].radius");
        assert!(err.message.contains("-1"), "{err}");
        cfg.obstacles[1].radius = Some(1.0);
        cfg.obstacles[1].points = Some(vec![[0.0, 0.0]]);
        let err = cfg.build().unwrap_err();
        assert_eq!(err.key, "obstacles[1].points");
        assert!(err.message.contains("not used by shape = \"circle\""), "{err}");
        cfg.obstacles[1].points = None;
        assert_eq!(cfg.build().unwrap().obstacles().len(), 2);
        cfg.bounds = [[0.0, 0.0], [0.0, 5.0]];
        assert_eq!(cfg.build().unwrap_err().key, "bounds");
    }

    #[test]
    fn bounds_as_walls_are_four_obstacles_after_the_listed_ones() {
        let cfg = WorldConfig {
            bounds: [[0.0, 0.0], [10.0, 4.0]],
            obstacles: vec![circle([2.0, 2.0], 1.0)],
            bounds_are_walls: true,
        };
        let w = cfg.build().unwrap();
        assert_eq!((w.obstacles().len(), w.wall_count(), w.listed_obstacles().len()), (5, 4, 1));
        assert_eq!(w.obstacle_ref(0).to_string(), "obstacle world.obstacles[0]");
        assert_eq!(w.obstacle_ref(1).to_string(), "the left wall (world.bounds_are_walls)");
        assert_eq!(w.obstacle_ref(4).to_string(), "the top wall (world.bounds_are_walls)");
        // Inside the bounds the distance to the walls is the distance to the map's edge.
        let p = Vec2::new(9.0, 3.5);
        let mut near = Vec::new();
        w.for_each_within(p, 1.01, |c| near.push((c.obstacle, c.distance)));
        assert_eq!(near.len(), 2);
        assert!((near[0].1 - 1.0).abs() < 1e-12 && near[0].0 == 2);
        assert!((near[1].1 - 0.5).abs() < 1e-12 && near[1].0 == 4);
        // Corners are closed and nothing outside is free.
        for q in [Vec2::new(-0.1, -0.1), Vec2::new(10.5, 4.5), Vec2::new(-9.0, 2.0), Vec2::new(5.0, 13.9)] {
            assert!(w.in_obstacle(q), "{q:?}");
        }
        assert!(!w.in_obstacle(Vec2::new(0.01, 0.01)));
        assert_eq!(w.clone().with_walls().obstacles().len(), 5);
    }

    #[test]
    fn polygon_problems_name_the_points_key() {
        let cfg = WorldConfig {
            bounds: [[0.0, 0.0], [10.0, 5.0]],
            obstacles: vec![ObstacleConfig {
                shape: ShapeKind::Polygon,
                center: None,
                radius: None,
                half_extents: None,
                rotation_deg: None,
                points: Some(vec![[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]]),
                velocity_mps: None,
                track: None,
            }],
            bounds_are_walls: false,
        };
        let err = cfg.build().unwrap_err();
        assert_eq!(err.key, "obstacles[0].points");
        assert!(err.message.contains("edge 0 (points 0→1) and edge 2 (points 2→3) meet at (1, 1)"), "{err}");
    }

    #[test]
    fn rectangle_rotation_defaults_to_zero() {
        let mut o = ObstacleConfig {
            shape: ShapeKind::Rectangle,
            center: Some([1.0, 1.0]),
            radius: None,
            half_extents: Some([1.0, 0.5]),
            rotation_deg: None,
            points: None,
            velocity_mps: None,
            track: None,
        };
        o.resolve();
        assert_eq!(o.rotation_deg, Some(0.0));
        assert!(matches!(o.to_shape().unwrap(), ObstacleShape::Rectangle { rotation_rad, .. } if rotation_rad == 0.0));
    }
}
