//! The world a run may change between steps: the [`WorldModel`] seam.
//!
//! The simulation brings its world model to t = 0 when it is built and to t_k after every
//! step k (the world the next step starts from); the leaders and followers sense, and the
//! collision checks and metrics measure against, the world it returns. Today's
//! scenarios are static ([`StaticWorld`]); moving obstacles and worlds discovered online are
//! new implementations of this trait, not edits to the run loop.

use herd_core::{InvalidKey, Obstacle, ObstacleMotion, ObstacleShape, Vec2, World, WorldConfig};

/// A world that may change between steps.
pub trait WorldModel: Send + std::fmt::Debug {
    /// The world as it is now.
    fn world(&self) -> &World;

    /// Brings the world to time `t_s` (the start of the next step: 0 when the run is built,
    /// then the end of every step). Returns true when it changed. Called once per step, so it
    /// must be cheap when nothing moves.
    fn advance_to(&mut self, t_s: f64) -> bool;
}

/// A world that never changes: the scenario's `[world]`.
#[derive(Clone, Debug)]
pub struct StaticWorld(pub World);

impl WorldModel for StaticWorld {
    fn world(&self) -> &World {
        &self.0
    }

    fn advance_to(&mut self, _t_s: f64) -> bool {
        false
    }
}

/// The scenario's world with its moving obstacles (`velocity_mps` or `track`, MATH.md
/// §10.7): before each step every moving obstacle is put where its motion has it at the
/// step's start, with the velocity that takes it to where it is at the step's end, so the
/// safety filters see the exact translation of the step.
#[derive(Clone, Debug)]
pub struct MovingWorld {
    world: World,
    moving: Vec<(usize, ObstacleMotion, ObstacleShape, Vec2)>,
    dt_s: f64,
    t_s: f64,
}

impl MovingWorld {
    /// The world of `config` for steps of `dt_s`, or `None` when nothing moves.
    pub fn from_config(config: &WorldConfig, dt_s: f64) -> Result<Option<Self>, InvalidKey> {
        let motions = config.motions().map_err(|e| e.within("world"))?;
        if motions.is_empty() {
            return Ok(None);
        }
        let world = config.build().map_err(|e| e.within("world"))?;
        let moving = motions.into_iter().map(|(i, m, shape)| (i, m, shape.clone(), shape.reference_point())).collect();
        let mut model = Self { world, moving, dt_s, t_s: f64::NAN };
        model.advance_to(0.0);
        Ok(Some(model))
    }

    /// The indices (in `world.obstacles`) of the moving obstacles.
    pub fn moving_indices(&self) -> impl Iterator<Item = usize> + '_ {
        self.moving.iter().map(|(i, ..)| *i)
    }
}

impl WorldModel for MovingWorld {
    fn world(&self) -> &World {
        &self.world
    }

    fn advance_to(&mut self, t_s: f64) -> bool {
        if t_s == self.t_s {
            return false;
        }
        self.t_s = t_s;
        for (i, motion, shape, reference) in &self.moving {
            let now = motion.offset_at(*reference, t_s);
            let next = motion.offset_at(*reference, t_s + self.dt_s);
            let velocity = (next - now) / self.dt_s;
            // The shapes were validated when the scenario was loaded, so moving one cannot fail.
            let obstacle = Obstacle::new(shape.translated(now))
                .and_then(|o| o.with_velocity(velocity))
                .expect("a validated shape, translated by a finite offset, at a finite velocity");
            self.world.set_obstacle(*i, obstacle);
        }
        true
    }
}

/// Whether any obstacle of `config` moves.
pub fn has_moving_obstacles(config: &WorldConfig) -> bool {
    config.obstacles.iter().any(|o| o.velocity_mps.is_some() || o.track.is_some())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_moving_obstacle_is_where_its_motion_says_with_the_steps_velocity() {
        let config: WorldConfig = toml::from_str(
            r#"
            bounds = [[-10.0, -10.0], [10.0, 10.0]]
            [[obstacles]]
            shape = "circle"
            center = [0.0, 0.0]
            radius = 1.0
            velocity_mps = [1.0, 0.5]
            [[obstacles]]
            shape = "rectangle"
            center = [5.0, 5.0]
            half_extents = [1.0, 0.5]
            track = [[1.0, 5.0, 5.0], [3.0, 5.0, 1.0]]
            [[obstacles]]
            shape = "circle"
            center = [-5.0, 0.0]
            radius = 0.5
            "#,
        )
        .unwrap();
        let mut w = MovingWorld::from_config(&config, 0.01).unwrap().unwrap();
        assert_eq!(w.moving_indices().collect::<Vec<_>>(), vec![0, 1]);
        let at = |w: &MovingWorld, i: usize| w.world().obstacles()[i].shape().reference_point();
        assert!(w.advance_to(2.0));
        assert!((at(&w, 0) - Vec2::new(2.0, 1.0)).norm() < 1e-12);
        assert!((w.world().obstacles()[0].velocity_mps() - Vec2::new(1.0, 0.5)).norm() < 1e-9);
        assert!((at(&w, 1) - Vec2::new(5.0, 3.0)).norm() < 1e-12);
        assert!((w.world().obstacles()[1].velocity_mps() - Vec2::new(0.0, -2.0)).norm() < 1e-9);
        // Held at the ends of the track; the static one never moves.
        w.advance_to(10.0);
        assert!((at(&w, 1) - Vec2::new(5.0, 1.0)).norm() < 1e-12);
        assert_eq!(w.world().obstacles()[1].velocity_mps(), Vec2::zeros());
        assert_eq!(at(&w, 2), Vec2::new(-5.0, 0.0));
        assert!(!w.advance_to(10.0), "the same time again changes nothing");
        assert!((w.world().max_obstacle_speed_mps() - 1.25f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn bad_tracks_and_velocities_name_their_keys() {
        let bad = |extra: &str| {
            let text = format!(
                "bounds = [[-10.0, -10.0], [10.0, 10.0]]\n[[obstacles]]\nshape = \"circle\"\ncenter = [0.0, 0.0]\nradius = 1.0\n{extra}"
            );
            let config: WorldConfig = toml::from_str(&text).unwrap();
            MovingWorld::from_config(&config, 0.01).unwrap_err()
        };
        let e = bad("track = [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]\n");
        assert_eq!(e.key, "world.obstacles[0].track[1][0]");
        assert!(e.message.contains("times must increase"), "{e:?}");
        let e = bad("velocity_mps = [1.0, 0.0]\ntrack = [[0.0, 0.0, 0.0]]\n");
        assert_eq!(e.key, "world.obstacles[0].track");
        let e = bad("velocity_mps = [5000.0, 0.0]\n");
        assert_eq!(e.key, "world.obstacles[0].velocity_mps");
        let e = bad("track = []\n");
        assert!(e.message.contains("at least one point"), "{e:?}");
    }
}
