//! Planning online in a world known only where the leaders have sensed it
//! (`planner.knowledge = "sensed"`, MATH.md §10.6), and the versions of the reference a run
//! followed.
//!
//! [`KnownWorld`] holds the obstacles some leader has sensed so far (within
//! `leaders.sensing_range_m`); the planner sees only those, unknown space is free. When a
//! newly sensed obstacle comes closer than the planner's clearance to the rest of the
//! reference ([`blocking`]), or the body stalls after something new was sensed, the run plans
//! again from the head's position on what is known and [`splice`]s the new path onto the
//! reference being followed: Γ and Γ̇ stay continuous. Every version is kept
//! ([`PlanVersion`]) for `path.csv` (what was followed), `paths.csv` (every plan) and
//! `replans.csv`.

use herd_core::{ReferencePath, ReferenceSample, ReferenceTrajectory, SplineError, Vec2, World};
use std::fmt;
use std::io::{self, Write};

/// How far beyond its point nearest to Γ(t) a new path is joined, metres: the spliced piece
/// turns from the old direction onto the new path over about this length.
pub const JOIN_M: f64 = 2.0;

/// Knot spacing of the spliced path along the new plan, metres.
pub const SPLICE_KNOT_SPACING_M: f64 = 0.25;

/// Spacing at which a reference is checked against newly sensed obstacles, metres.
pub const CHECK_SPACING_M: f64 = 0.05;

/// The obstacles of the world that some leader has sensed.
#[derive(Clone, Debug)]
pub struct KnownWorld {
    known: Vec<bool>,
    /// Discovered obstacles (walls not counted).
    count: usize,
    /// Walls of the bounds, known from the start.
    walls: usize,
    /// When each obstacle became known, seconds (`None`: not yet; walls: `Some(0)`).
    discovered_s: Vec<Option<f64>>,
    range_m: f64,
    world: World,
}

impl KnownWorld {
    /// What leaders at `leaders` sense of `truth` within `range_m`.
    pub fn sensed_from(truth: &World, range_m: f64, leaders: &[Vec2]) -> Self {
        let empty = World::new(truth.bounds(), Vec::new()).expect("the bounds of a valid world");
        // The map's walls (`world.bounds_are_walls`) are known from the start, not discovered.
        let n = truth.obstacles().len();
        let mut known = vec![false; n];
        known[n - truth.wall_count()..].iter_mut().for_each(|k| *k = true);
        let discovered_s = known.iter().map(|k| k.then_some(0.0)).collect();
        let mut known = Self { known, count: 0, walls: truth.wall_count(), discovered_s, range_m, world: empty };
        known.refresh(truth);
        known.sense(truth, leaders, &mut Vec::new(), 0.0);
        known
    }

    /// Marks every obstacle of `truth` closer than the range to a leader as known, appends
    /// the newly known ones (indices in `truth`) to `found`, and returns how many there were.
    /// Cheap once everything is known.
    /// `t_s` is when (the discovery time of [`KnownWorld::discovered_s`]).
    pub fn sense(&mut self, truth: &World, leaders: &[Vec2], found: &mut Vec<usize>, t_s: f64) -> usize {
        if self.count + self.walls == self.known.len() {
            return 0;
        }
        let before = found.len();
        let known = &mut self.known;
        for p in leaders {
            truth.for_each_within(*p, self.range_m, |c| {
                if !known[c.obstacle] {
                    known[c.obstacle] = true;
                    found.push(c.obstacle);
                }
            });
        }
        let new = found.len() - before;
        for &i in &found[before..] {
            self.discovered_s[i] = Some(t_s);
        }
        if new > 0 {
            self.count += new;
            self.refresh(truth);
        }
        new
    }

    /// Rebuilds the known world from `truth` as it is now (moving obstacles where they are).
    pub fn refresh(&mut self, truth: &World) {
        let obstacles = truth.obstacles().iter().zip(&self.known).filter(|(_, k)| **k).map(|(o, _)| o.clone());
        self.world = World::new(truth.bounds(), obstacles.collect()).expect("obstacles of a valid world");
    }

    /// The known world: the bounds and the known obstacles (in the world's order).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// When each listed obstacle (`world.obstacles[i]`, walls not included) became known,
    /// seconds; `None` if it never did.
    pub fn discovered_s(&self) -> &[Option<f64>] {
        &self.discovered_s[..self.discovered_s.len() - self.walls]
    }

    /// How many obstacles are known.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Whether obstacle `i` of the world is known.
    pub fn is_known(&self, i: usize) -> bool {
        self.known[i]
    }
}

/// Why a version of the reference was planned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlanReason {
    /// The plan before the run.
    Initial,
    /// A newly sensed obstacle (index in `world.obstacles`) came within `distance_m` of the
    /// rest of the reference, below the planner's clearance.
    Blocked {
        /// Index in `world.obstacles`.
        obstacle: usize,
        /// Its distance to the rest of the reference, metres.
        distance_m: f64,
    },
    /// The body made no progress for `sim.stall_s` after new obstacles were sensed.
    Stalled,
}

impl fmt::Display for PlanReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanReason::Initial => f.write_str("initial"),
            PlanReason::Blocked { obstacle, distance_m } => {
                write!(f, "world.obstacles[{obstacle}] sensed {distance_m:.3} m from the reference")
            }
            PlanReason::Stalled => f.write_str("stalled"),
        }
    }
}

/// One version of the reference: planned at `t_s` with the head at `head`.
#[derive(Clone, Debug)]
pub struct PlanVersion {
    /// 0 for the initial plan, then 1, 2, …
    pub version: usize,
    /// When it was planned (0 for the initial plan), seconds.
    pub t_s: f64,
    /// The head centre then, world frame, metres.
    pub head: Vec2,
    /// Why.
    pub reason: PlanReason,
    /// Γ: the path (starting at Γ(t_s) of the previous version) and its time law.
    pub trajectory: ReferenceTrajectory,
    /// The arc length of this version at which the next one took over (its length if none
    /// did), metres.
    pub followed_m: f64,
    /// The smallest distance from the path to a known obstacle when it was planned, metres
    /// (+∞ without obstacles).
    pub min_clearance_m: f64,
}

/// The reference taking over from the one being followed at the sample `now` (whose path
/// speed ṡ is `start_mps`) and joining `planned` (a new path from about the head to the goal)
/// [`JOIN_M`] beyond its point nearest to Γ(t): a spline through Γ(t) and the new path's
/// points from there on, leaving Γ(t) along τ(t), with a time law starting at ṡ. So Γ and Γ̇
/// are continuous at the splice.
pub fn splice(
    now: &ReferenceSample,
    start_mps: f64,
    planned: &ReferencePath,
    speed_mps: f64,
    ramp_time_s: f64,
) -> Result<ReferenceTrajectory, SplineError> {
    let (nearest_m, _) = planned.nearest(now.position);
    let join_m = nearest_m + JOIN_M;
    let mut points = vec![now.position];
    points.extend(planned.sample(SPLICE_KNOT_SPACING_M).into_iter().filter(|(s, _)| *s >= join_m).map(|(_, p)| p));
    if points.len() < 2 {
        points.push(planned.end());
    }
    let tangent = if now.tangent.norm() > 0.5 { now.tangent.normalize() } else { (points[1] - points[0]).normalize() };
    let path = ReferencePath::through_with_start_tangent(&points, tangent)?;
    Ok(ReferenceTrajectory::with_start_speed(path, start_mps, speed_mps, ramp_time_s))
}

/// The smallest distance from `path` to an obstacle of `world`, sampled every
/// [`CHECK_SPACING_M`] (+∞ without obstacles).
pub fn path_clearance_m(path: &ReferencePath, world: &World) -> f64 {
    if world.obstacles().is_empty() {
        return f64::INFINITY;
    }
    path.sample(CHECK_SPACING_M).iter().map(|(_, p)| world.distance(*p)).fold(f64::INFINITY, f64::min)
}

/// The newly sensed obstacle (index in `truth`) closest to `path` beyond arc length `from_m`,
/// if it is closer than `threshold_m`, with that distance.
pub fn blocking(
    path: &ReferencePath,
    from_m: f64,
    truth: &World,
    found: &[usize],
    threshold_m: f64,
) -> Option<(usize, f64)> {
    let mut worst: Option<(usize, f64)> = None;
    for (_, p) in path.sample(CHECK_SPACING_M).into_iter().filter(|(s, _)| *s >= from_m) {
        for &i in found {
            let d = truth.obstacles()[i].distance(p);
            if d < threshold_m && worst.is_none_or(|(_, w)| d < w) {
                worst = Some((i, d));
            }
        }
    }
    worst
}

/// Writes `path.csv` (`s,x,y`) of the reference actually followed: each version up to where
/// the next took over, `s` the arc length along the whole, at spacing ≤ `spacing_m`. With one
/// version this is the whole planned path.
pub fn write_followed_csv(plans: &[PlanVersion], spacing_m: f64, w: &mut dyn Write) -> io::Result<()> {
    writeln!(w, "s,x,y")?;
    followed(plans, spacing_m).into_iter().try_for_each(|(s, p)| write_row(w, None, s, p))
}

/// The reference actually followed, sampled at spacing ≤ `spacing_m`: (arc length along the
/// whole, point), each version up to where the next took over.
pub fn followed(plans: &[PlanVersion], spacing_m: f64) -> Vec<(f64, Vec2)> {
    let mut out = Vec::new();
    let mut offset_m = 0.0;
    for (k, plan) in plans.iter().enumerate() {
        let path = plan.trajectory.path();
        let last = k + 1 == plans.len();
        // The next version starts exactly where this one was left: its first row is that point.
        let kept = path.sample(spacing_m).into_iter().filter(|(s, _)| last || *s < plan.followed_m);
        out.extend(kept.map(|(s, p)| (offset_m + s, p)));
        offset_m += if last { path.length() } else { plan.followed_m };
    }
    out
}

/// Writes `paths.csv` (`version,s,x,y`): every planned version whole.
pub fn write_paths_csv(plans: &[PlanVersion], spacing_m: f64, w: &mut dyn Write) -> io::Result<()> {
    writeln!(w, "version,s,x,y")?;
    for plan in plans {
        for (s, p) in plan.trajectory.path().sample(spacing_m) {
            write_row(w, Some(plan.version), s, p)?;
        }
    }
    Ok(())
}

/// Writes `replans.csv` (`t,version,head_x,head_y,reason`): one row per version after the
/// first.
pub fn write_replans_csv(plans: &[PlanVersion], w: &mut dyn Write) -> io::Result<()> {
    use crate::format::shortest;
    writeln!(w, "t,version,head_x,head_y,reason")?;
    for plan in plans.iter().skip(1) {
        let mut t = String::new();
        crate::format::push_fixed(&mut t, plan.t_s, crate::format::TIME_DECIMALS);
        writeln!(w, "{t},{},{},{},{}", plan.version, shortest(plan.head.x), shortest(plan.head.y), plan.reason)?;
    }
    Ok(())
}

fn write_row(w: &mut dyn Write, version: Option<usize>, s: f64, p: Vec2) -> io::Result<()> {
    use crate::format::shortest;
    if let Some(v) = version {
        write!(w, "{v},")?;
    }
    writeln!(w, "{},{},{}", shortest(s), shortest(p.x), shortest(p.y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use herd_core::{Aabb2, Obstacle, ObstacleShape, ReferenceMode};

    fn world(obstacles: Vec<ObstacleShape>) -> World {
        let obstacles = obstacles.into_iter().map(|s| Obstacle::new(s).unwrap()).collect();
        World::new(Aabb2::new(Vec2::new(-10.0, -10.0), Vec2::new(10.0, 10.0)), obstacles).unwrap()
    }

    fn disk(x: f64, y: f64, r: f64) -> ObstacleShape {
        ObstacleShape::Circle { center: Vec2::new(x, y), radius: r }
    }

    #[test]
    fn obstacles_become_known_once_within_the_range_of_a_leader() {
        let truth = world(vec![disk(3.0, 0.0, 0.5), disk(-6.0, 0.0, 0.5)]);
        let mut known = KnownWorld::sensed_from(&truth, 1.0, &[Vec2::new(0.0, 0.0)]);
        assert_eq!((known.count(), known.world().obstacles().len()), (0, 0));
        let mut found = Vec::new();
        assert_eq!(known.sense(&truth, &[Vec2::new(1.6, 0.0)], &mut found, 2.5), 1);
        assert_eq!(found, vec![0]);
        assert!(known.is_known(0) && !known.is_known(1));
        assert_eq!(known.world().obstacles().len(), 1);
        // Sensed again: nothing new, and the discovery time stays the first.
        assert_eq!(known.sense(&truth, &[Vec2::new(1.6, 0.0)], &mut found, 3.0), 0);
        assert_eq!(known.discovered_s(), &[Some(2.5), None]);
    }

    #[test]
    fn a_splice_keeps_gamma_and_gamma_dot_continuous_and_joins_the_new_path() {
        let old = ReferenceTrajectory::new(
            ReferencePath::through(&[Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0)]).unwrap(),
            1.0,
            2.0,
        );
        let clock = herd_core::GovernedClock::new(ReferenceMode::Timed, 1.5);
        let t = 4.0;
        let now = clock.sample(&old, t);
        let speed = old.law().sample(t).speed_mps;
        // A new plan from just behind Γ(t) that bends up to (8, 4).
        let new_path =
            ReferencePath::through(&[Vec2::new(2.5, 0.0), Vec2::new(5.0, 1.0), Vec2::new(8.0, 4.0)]).unwrap();
        let spliced = splice(&now, speed, &new_path, 1.0, 2.0).unwrap();
        let first = spliced.sample(0.0);
        assert!((first.position - now.position).norm() < 1e-12);
        assert!((first.velocity - now.velocity).norm() < 1e-9, "{:?} vs {:?}", first.velocity, now.velocity);
        assert!((spliced.path().end() - Vec2::new(8.0, 4.0)).norm() < 1e-9);
        // Beyond the join the spliced path runs on the new one.
        let (s_far, _) = spliced.path().nearest(Vec2::new(6.5, 2.5));
        let far = spliced.path().position(s_far);
        let (_, off) = new_path.nearest(far);
        assert!(off < 0.01, "{off}");
    }

    #[test]
    fn a_newly_sensed_obstacle_near_the_rest_of_the_path_blocks_it() {
        let truth = world(vec![disk(5.0, 0.3, 0.5), disk(5.0, 5.0, 0.5)]);
        let path = ReferencePath::through(&[Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0)]).unwrap();
        let (i, d) = blocking(&path, 0.0, &truth, &[0, 1], 0.8).unwrap();
        assert_eq!(i, 0);
        assert!(d.abs() < 1e-9, "the path crosses the disk: {d}");
        assert!(blocking(&path, 6.5, &truth, &[0, 1], 0.8).is_none(), "behind the reference point");
        assert!(blocking(&path, 0.0, &truth, &[1], 0.8).is_none());
    }

    #[test]
    fn the_followed_path_is_each_version_up_to_where_the_next_took_over() {
        let straight = |a: Vec2, b: Vec2| ReferenceTrajectory::new(ReferencePath::through(&[a, b]).unwrap(), 1.0, 0.0);
        let v0 = PlanVersion {
            version: 0,
            t_s: 0.0,
            head: Vec2::zeros(),
            reason: PlanReason::Initial,
            trajectory: straight(Vec2::new(0.0, 0.0), Vec2::new(4.0, 0.0)),
            followed_m: 1.0,
            min_clearance_m: f64::INFINITY,
        };
        let v1 = PlanVersion {
            version: 1,
            t_s: 1.0,
            head: Vec2::new(0.9, 0.0),
            reason: PlanReason::Stalled,
            trajectory: straight(Vec2::new(1.0, 0.0), Vec2::new(1.0, 2.0)),
            followed_m: 2.0,
            min_clearance_m: f64::INFINITY,
        };
        let plans = [v0, v1];
        let mut out = Vec::new();
        write_followed_csv(&plans, 0.5, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(text, "s,x,y\n0,0,0\n0.5,0.5,0\n1,1,0\n1.5,1,0.5\n2,1,1\n2.5,1,1.5\n3,1,2\n");
        let mut out = Vec::new();
        write_replans_csv(&plans, &mut out).unwrap();
        assert_eq!(String::from_utf8(out).unwrap(), "t,version,head_x,head_y,reason\n1,1,0.9,0,stalled\n");
        let mut out = Vec::new();
        write_paths_csv(&plans, 2.0, &mut out).unwrap();
        assert_eq!(String::from_utf8(out).unwrap(), "version,s,x,y\n0,0,0,0\n0,2,2,0\n0,4,4,0\n1,0,1,0\n1,2,1,2\n");
    }
}
