//! The recorded data that this crate draws: plain, owned, serde-serialisable.
//!
//! Everything is world frame, metres and seconds, except [`VirtualSnapshot`], which lives in
//! the static virtual rectangle `[0, (M/2−1)ℓ] × [0, W]` (MATH.md §4.1). Leader `k` (1-based,
//! as in the paper) is index `k − 1` of [`Frame::leaders`]: odd leaders are the right rail,
//! even leaders the left rail, row 1 (leaders 1, 2) is the head.

use herd_core::{Aabb2, Vec2, World};
use serde::{Deserialize, Serialize};

use crate::RenderError;

/// Segments used to draw a circular obstacle.
const CIRCLE_SEGMENTS: usize = 64;
/// Arc segments per quarter turn on the corners of an inflated outline.
const ARC_SEGMENTS: usize = 8;
/// Most snapshot panels ([`RunRecording::snapshot_times_s`]).
pub const MAX_SNAPSHOTS: usize = 8;

/// The static part of a run: where things are, independent of time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Map limits, world frame.
    pub bounds: Aabb2,
    /// Obstacle outlines, closed polygons (the last point joins the first).
    pub obstacles: Vec<Vec<Vec2>>,
    /// Obstacle outlines grown by the planner's clearance; empty when there is none.
    pub inflated_obstacles: Vec<Vec<Vec2>>,
    /// The smoothed reference path Γ, as a polyline.
    pub reference_path: Vec<Vec2>,
    /// Start position.
    pub start: Vec2,
    /// Goal position.
    pub goal: Vec2,
    /// Goal radius, metres.
    pub goal_radius_m: f64,
    /// Every planned path version when planning online (issue 13), in version order: version
    /// 0 the initial plan, then one per replan. Drawn faint from the time each was planned;
    /// `reference_path` stays the reference actually followed. Empty: none drawn (today's
    /// figures).
    #[serde(default)]
    pub path_versions: Vec<PathVersion>,
    /// When the leaders first sensed each obstacle of `obstacles` (same order), seconds;
    /// `None`: never sensed. Obstacles not yet sensed at a drawn time are drawn dashed and
    /// faded. Empty: every obstacle known from the start (`planner.knowledge = "full"`).
    #[serde(default)]
    pub obstacle_discovered_s: Vec<Option<f64>>,
}

/// One planned version of the reference path (a row group of `paths.csv` with its
/// `replans.csv` time).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathVersion {
    /// 0 for the initial plan, then 1, 2, …
    pub version: usize,
    /// When it was planned, seconds (0 for the initial plan).
    pub planned_at_s: f64,
    /// The whole planned path, world frame, metres.
    pub path: Vec<Vec2>,
}

/// The motion of one moving obstacle: obstacles only translate, so its outline at time t is
/// the scene outline shifted by the offset at t (linear between samples, the first offset
/// before the first sample, the last after the last).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObstacleTrack {
    /// Index into [`Scene::obstacles`] (and [`Scene::inflated_obstacles`]).
    pub obstacle: usize,
    /// `(t_s, offset)` in time order: the offset of the obstacle from its scene outline,
    /// metres, at time `t_s`, seconds (`obstacles.csv`'s `x, y` minus the reference point
    /// of the scene's outline).
    pub offsets: Vec<(f64, Vec2)>,
}

impl ObstacleTrack {
    /// The offset at `t_s` (linear between samples, held outside them; zero without samples).
    pub fn offset_at(&self, t_s: f64) -> Vec2 {
        let o = &self.offsets;
        let after = o.partition_point(|s| s.0 <= t_s);
        match (after, o.len()) {
            (_, 0) => Vec2::zeros(),
            (0, _) => o[0].1,
            (a, n) if a == n => o[n - 1].1,
            (a, _) => {
                let ((t0, p0), (t1, p1)) = (o[a - 1], o[a]);
                let w = if t1 > t0 { (t_s - t0) / (t1 - t0) } else { 1.0 };
                p0 + (p1 - p0) * w
            }
        }
    }
}

/// One obstacle as drawn at a given time: its outline where it is, and whether it is known.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ObstacleAt {
    /// The outline, world frame.
    pub outline: Vec<Vec2>,
    /// The inflated outline (empty when the scene has none).
    pub inflated: Vec<Vec2>,
    /// Sensed by then (always with full knowledge).
    pub known: bool,
}

impl Scene {
    /// A scene from a [`World`]: obstacle outlines (circles as 64-gons) and, when
    /// `clearance_m > 0`, the outlines grown by `clearance_m`.
    pub fn from_world(
        world: &World,
        clearance_m: f64,
        reference_path: Vec<Vec2>,
        start: Vec2,
        goal: Vec2,
        goal_radius_m: f64,
    ) -> Self {
        let obstacles = world.obstacles().iter().map(|o| o.outline(CIRCLE_SEGMENTS)).collect();
        let inflated_obstacles = if clearance_m > 0.0 && clearance_m.is_finite() {
            world.obstacles().iter().map(|o| o.inflated_outline(clearance_m, ARC_SEGMENTS)).collect()
        } else {
            Vec::new()
        };
        Self {
            bounds: world.bounds(),
            obstacles,
            inflated_obstacles,
            reference_path,
            start,
            goal,
            goal_radius_m,
            path_versions: Vec::new(),
            obstacle_discovered_s: Vec::new(),
        }
    }

    /// Whether obstacle `i` is known at `t_s` (always, without discovery data).
    pub fn obstacle_known_at(&self, i: usize, t_s: f64) -> bool {
        match self.obstacle_discovered_s.get(i) {
            None => self.obstacle_discovered_s.is_empty(),
            Some(d) => d.is_some_and(|d| d <= t_s),
        }
    }

    /// The obstacles as drawn with full knowledge and no motion (`path.svg`).
    pub(crate) fn static_obstacles(&self) -> Vec<ObstacleAt> {
        (0..self.obstacles.len())
            .map(|i| ObstacleAt {
                outline: self.obstacles[i].clone(),
                inflated: self.inflated_obstacles.get(i).cloned().unwrap_or_default(),
                known: true,
            })
            .collect()
    }

    /// The path versions planned at or before `t_s`.
    pub(crate) fn versions_by(&self, t_s: f64) -> impl Iterator<Item = &PathVersion> {
        self.path_versions.iter().filter(move |v| v.planned_at_s <= t_s)
    }

    /// Checks that the bounds are a finite box of positive size, that discovery times (if
    /// any) are one per obstacle and finite, and that path versions are in planning order.
    pub fn validate(&self) -> Result<(), RenderError> {
        let b = self.bounds;
        let ok = [b.min.x, b.min.y, b.max.x, b.max.y].iter().all(|v| v.is_finite())
            && b.min.x < b.max.x
            && b.min.y < b.max.y;
        if !ok {
            return Err(RenderError::BadBounds { min_x: b.min.x, min_y: b.min.y, max_x: b.max.x, max_y: b.max.y });
        }
        let (n, found) = (self.obstacles.len(), self.obstacle_discovered_s.len());
        if found != 0 && found != n {
            return Err(RenderError::DiscoveryCount { expected: n, found });
        }
        if let Some((i, t)) = self
            .obstacle_discovered_s
            .iter()
            .enumerate()
            .find_map(|(i, d)| d.filter(|t| !t.is_finite()).map(|t| (i, t)))
        {
            return Err(RenderError::BadTime { what: "obstacle discovery", index: i, t_s: t });
        }
        let mut prev = f64::NEG_INFINITY;
        for (i, v) in self.path_versions.iter().enumerate() {
            if !v.planned_at_s.is_finite() || v.planned_at_s < prev {
                return Err(RenderError::BadTime { what: "path version", index: i, t_s: v.planned_at_s });
            }
            prev = v.planned_at_s;
        }
        Ok(())
    }
}

/// One recorded instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Time, seconds.
    pub t_s: f64,
    /// Leader positions, world frame; index `k − 1` is leader `k`.
    pub leaders: Vec<Vec2>,
    /// Follower positions, world frame.
    pub followers: Vec<Vec2>,
    /// The moving reference point Γ(t), when the run has one.
    pub reference_point: Option<Vec2>,
}

impl Frame {
    /// The head centre `c_x = (x_1 + x_2)/2`, or `None` with fewer than two leaders.
    pub fn head(&self) -> Option<Vec2> {
        match self.leaders.as_slice() {
            [x1, x2, ..] => Some(0.5 * (x1 + x2)),
            _ => None,
        }
    }
}

/// The metrics of one instant (MATH.md §6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricsSample {
    /// Time, seconds.
    pub t_s: f64,
    /// E_Γ: distance from the head centre to the reference path, metres.
    pub tracking_error_m: f64,
    /// E_c = Σ‖C̃_i − p̃_i‖ in the virtual rectangle (virtual metres).
    pub coverage_error: f64,
    /// Largest relative spring strain |‖x_k − x_l‖ − l_kl| / l_kl.
    pub max_strain: f64,
    /// Smallest leader-obstacle clearance, metres.
    pub min_clearance_m: f64,
    /// Followers outside the leader domain.
    pub followers_outside: usize,
}

/// The followers and their Voronoi cells in the virtual rectangle at one instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VirtualSnapshot {
    /// Time, seconds.
    pub t_s: f64,
    /// Follower positions p̃_i, virtual frame `(u, v)`.
    pub followers_uv: Vec<Vec2>,
    /// Voronoi cell of each follower, closed polygons in the virtual frame (same order).
    pub cells: Vec<Vec<Vec2>>,
}

/// Everything recorded from one run, as the renderers read it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecording {
    /// Run name (shown in titles).
    pub name: String,
    /// The static scene.
    pub scene: Scene,
    /// Number of leaders M (even, ≥ 4).
    pub leader_count: usize,
    /// Number of followers N (may be 0).
    pub follower_count: usize,
    /// Virtual rectangle `(length, width)` = `((M/2 − 1) ℓ, W)`, metres.
    pub virtual_size: (f64, f64),
    /// Recorded frames in time order.
    pub frames: Vec<Frame>,
    /// Metrics in time order (their times need not match the frames').
    pub metrics: Vec<MetricsSample>,
    /// The followers in the virtual rectangle at the end of the run, if recorded.
    pub final_virtual: Option<VirtualSnapshot>,
    /// The moving obstacles' offsets over time (`obstacles.csv`); empty: a static world.
    #[serde(default)]
    pub obstacle_tracks: Vec<ObstacleTrack>,
    /// Times of the snapshot panels, seconds: finite, within the run, increasing. `None`:
    /// ¼, ½ and ¾ of the run and its end (the paper's Fig. 3).
    #[serde(default)]
    pub snapshot_times_s: Option<Vec<f64>>,
    /// The Lemma's strain bound e* (MATH §3, `herd_leaders::LEMMA_STRAIN_BOUND` = 3 − 2√2):
    /// springs are coloured by |strain| / e* and the strain figure draws the line. The rest
    /// lengths come from `virtual_size` (rails ℓ, rungs W, diagonals √(ℓ² + W²)). `None`:
    /// springs drawn in one colour, no `strain.svg` line.
    #[serde(default)]
    pub strain_bound: Option<f64>,
}

impl RunRecording {
    /// An empty recording, ready for [`RunRecording::push_frame`] and
    /// [`RunRecording::push_metrics`]; `frame_capacity` pre-allocates the frame list.
    pub fn new(
        name: impl Into<String>,
        scene: Scene,
        leader_count: usize,
        follower_count: usize,
        virtual_size: (f64, f64),
        frame_capacity: usize,
    ) -> Self {
        Self {
            name: name.into(),
            scene,
            leader_count,
            follower_count,
            virtual_size,
            frames: Vec::with_capacity(frame_capacity),
            metrics: Vec::with_capacity(frame_capacity),
            final_virtual: None,
            obstacle_tracks: Vec::new(),
            snapshot_times_s: None,
            strain_bound: None,
        }
    }

    /// Every obstacle as drawn at `t_s`: where it is (moved by its track) and whether it is
    /// known by then.
    pub(crate) fn obstacles_at(&self, t_s: f64) -> Vec<ObstacleAt> {
        let scene = &self.scene;
        let mut out = scene.static_obstacles();
        for (i, o) in out.iter_mut().enumerate() {
            o.known = scene.obstacle_known_at(i, t_s);
        }
        for track in &self.obstacle_tracks {
            if let Some(o) = out.get_mut(track.obstacle) {
                let d = track.offset_at(t_s);
                o.outline.iter_mut().chain(o.inflated.iter_mut()).for_each(|p| *p += d);
            }
        }
        out
    }

    /// The rest lengths of the ladder springs `(rung W, rail ℓ, diagonal √(ℓ² + W²))`, metres,
    /// from `virtual_size`; `None` when it is not finite and positive.
    pub(crate) fn rest_lengths(&self) -> Option<(f64, f64, f64)> {
        self.validate_virtual_size().ok()?;
        let meshes = herd_core::mesh_count(self.leader_count).max(1) as f64;
        let (ell, w) = (self.virtual_size.0 / meshes, self.virtual_size.1);
        Some((w, ell, ell.hypot(w)))
    }

    /// Records one frame, copying the positions once (nothing else is allocated).
    pub fn push_frame(&mut self, t_s: f64, leaders: &[Vec2], followers: &[Vec2], reference_point: Option<Vec2>) {
        self.frames.push(Frame { t_s, leaders: leaders.to_vec(), followers: followers.to_vec(), reference_point });
    }

    /// Records one metrics sample.
    pub fn push_metrics(&mut self, sample: MetricsSample) {
        self.metrics.push(sample);
    }

    /// Checks the structure every renderer relies on: at least one frame, an even leader
    /// count ≥ 4, every frame with the declared numbers of leaders and followers, finite
    /// non-decreasing times, and a valid scene. Positions may be NaN: renderers skip them.
    pub fn validate(&self) -> Result<(), RenderError> {
        self.scene.validate()?;
        if self.frames.is_empty() {
            return Err(RenderError::NoFrames { name: self.name.clone() });
        }
        if self.leader_count < 4 || !self.leader_count.is_multiple_of(2) {
            return Err(RenderError::LeaderCount { count: self.leader_count });
        }
        let mut prev = f64::NEG_INFINITY;
        for (i, f) in self.frames.iter().enumerate() {
            if !f.t_s.is_finite() || f.t_s < prev {
                return Err(RenderError::BadTime { what: "frame", index: i, t_s: f.t_s });
            }
            prev = f.t_s;
            for (what, expected, found) in
                [("leaders", self.leader_count, f.leaders.len()), ("followers", self.follower_count, f.followers.len())]
            {
                if expected != found {
                    return Err(RenderError::FrameShape { frame: i, t_s: f.t_s, what, expected, found });
                }
            }
        }
        let mut prev = f64::NEG_INFINITY;
        for (i, m) in self.metrics.iter().enumerate() {
            if !m.t_s.is_finite() || m.t_s < prev {
                return Err(RenderError::BadTime { what: "metrics sample", index: i, t_s: m.t_s });
            }
            prev = m.t_s;
        }
        for (k, track) in self.obstacle_tracks.iter().enumerate() {
            if track.obstacle >= self.scene.obstacles.len() {
                return Err(RenderError::ObstacleTrack { track: k, problem: "names no obstacle of the scene" });
            }
            let mut prev = f64::NEG_INFINITY;
            for &(t, d) in &track.offsets {
                if !t.is_finite() || t < prev {
                    return Err(RenderError::ObstacleTrack {
                        track: k,
                        problem: "has a time not finite or going back",
                    });
                }
                if !(d.x.is_finite() && d.y.is_finite()) {
                    return Err(RenderError::ObstacleTrack { track: k, problem: "has a non-finite offset" });
                }
                prev = t;
            }
        }
        if let Some(e) = self.strain_bound.filter(|e| !(e.is_finite() && *e > 0.0)) {
            return Err(RenderError::BadStrainBound { value: e });
        }
        Ok(())
    }

    /// Checks the virtual rectangle size.
    pub fn validate_virtual_size(&self) -> Result<(), RenderError> {
        let (length, width) = self.virtual_size;
        if length.is_finite() && width.is_finite() && length > 0.0 && width > 0.0 {
            Ok(())
        } else {
            Err(RenderError::BadVirtualSize { length, width })
        }
    }

    /// Index of the frame whose time is nearest to `t_s` (ties go to the earlier frame);
    /// `None` without frames.
    pub fn nearest_frame(&self, t_s: f64) -> Option<usize> {
        if self.frames.is_empty() {
            return None;
        }
        let after = self.frames.partition_point(|f| f.t_s < t_s);
        if after == 0 {
            return Some(0);
        }
        if after == self.frames.len() {
            return Some(after - 1);
        }
        let before = after - 1;
        if (t_s - self.frames[before].t_s) <= (self.frames[after].t_s - t_s) { Some(before) } else { Some(after) }
    }

    /// The snapshot frames: nearest to each of [`RunRecording::snapshot_times_s`], or by
    /// default (the paper's Fig. 3) nearest to ¼, ½ and ¾ of the run and the last frame.
    /// Times are measured from the first frame. Given times must be finite, within the run
    /// and increasing, at least one and at most [`MAX_SNAPSHOTS`].
    pub fn snapshot_frames(&self) -> Result<Vec<usize>, RenderError> {
        self.validate()?;
        let t0 = self.frames[0].t_s;
        let last = self.frames.len() - 1;
        let t1 = self.frames[last].t_s;
        let Some(times) = &self.snapshot_times_s else {
            let pick = |q: f64| self.nearest_frame(t0 + q * (t1 - t0)).unwrap_or(last);
            return Ok(vec![pick(0.25), pick(0.5), pick(0.75), last]);
        };
        if times.is_empty() || times.len() > MAX_SNAPSHOTS {
            return Err(RenderError::SnapshotTimes { index: 0, t_s: f64::NAN, problem: "count is not 1 to 8" });
        }
        let mut prev = f64::NEG_INFINITY;
        let mut out = Vec::with_capacity(times.len());
        for (i, &t) in times.iter().enumerate() {
            let problem = if !t.is_finite() {
                "is not finite"
            } else if t < t0 - 1e-9 || t > t1 + 1e-9 {
                "is outside the run"
            } else if t <= prev {
                "is not after the previous time"
            } else {
                prev = t;
                out.push(self.nearest_frame(t).unwrap_or(last));
                continue;
            };
            return Err(RenderError::SnapshotTimes { index: i, t_s: t, problem });
        }
        Ok(out)
    }

    /// The head trajectory `c_x(t)` for frames `0..=last` (`None` entries never occur:
    /// validated recordings have at least four leaders).
    pub fn head_trajectory(&self, last: usize) -> Vec<Vec2> {
        self.frames.iter().take(last.saturating_add(1)).filter_map(Frame::head).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::synthetic_recording;

    #[test]
    fn snapshot_frames_are_nearest_to_quarters_and_the_end() {
        // 41 frames at 0.5 s: t = 0..20 s, quarters at 5, 10, 15 s = frames 10, 20, 30.
        let rec = synthetic_recording(41, 0.5, 6);
        assert_eq!(rec.snapshot_frames().unwrap(), [10, 20, 30, 40]);
        // Irregular times: nearest, not floor.
        let mut rec = synthetic_recording(5, 1.0, 0);
        for (f, t) in rec.frames.iter_mut().zip([0.0, 1.0, 2.4, 2.6, 8.0]) {
            f.t_s = t;
        }
        // Quarters of 8 s: 2, 4, 6 → nearest frames 2 (2.4), 3 (2.6), 4 (8.0 is nearer to 6 than 2.6).
        assert_eq!(rec.snapshot_frames().unwrap(), [2, 3, 4, 4]);
    }

    #[test]
    fn snapshot_times_are_configurable_and_checked() {
        let mut rec = synthetic_recording(41, 0.5, 3);
        rec.snapshot_times_s = Some(vec![0.0, 7.3, 20.0]);
        assert_eq!(rec.snapshot_frames().unwrap(), [0, 15, 40]);
        for (times, index, problem) in [
            (vec![1.0, f64::NAN], 1, "is not finite"),
            (vec![-1.0], 0, "is outside the run"),
            (vec![5.0, 25.0], 1, "is outside the run"),
            (vec![5.0, 5.0], 1, "is not after the previous time"),
            (vec![], 0, "count is not 1 to 8"),
        ] {
            rec.snapshot_times_s = Some(times);
            let err = rec.snapshot_frames().unwrap_err();
            assert!(
                matches!(err, RenderError::SnapshotTimes { index: i, problem: p, .. } if i == index && p == problem),
                "{err}"
            );
        }
    }

    #[test]
    fn obstacles_are_drawn_where_they_are_and_as_known_then() {
        use crate::synthetic::{MOVER_SPEED_MPS, synthetic_online_recording};
        let rec = synthetic_online_recording(41, 0.5, 0);
        rec.validate().unwrap();
        let at = |t: f64| rec.obstacles_at(t);
        let known = |t: f64| at(t).iter().map(|o| o.known).collect::<Vec<_>>();
        assert_eq!(known(0.0), [true, false, false, false, false, true]);
        assert_eq!(known(9.5), [true, true, true, false, false, true]);
        assert_eq!(known(20.0), [true, true, true, false, true, true]);
        // The mover translates; the others stay.
        let d = at(7.25)[5].outline[0] - rec.scene.obstacles[5][0];
        assert!((d - Vec2::new(MOVER_SPEED_MPS * 7.25, 0.0)).norm() < 1e-12, "{d:?}");
        assert_eq!(at(7.25)[4].outline, rec.scene.obstacles[4]);
        // Held outside the samples.
        let track = &rec.obstacle_tracks[0];
        assert_eq!(track.offset_at(-3.0), track.offsets[0].1);
        assert_eq!(track.offset_at(99.0), track.offsets.last().unwrap().1);
        // Without discovery data every obstacle is known.
        let mut full = rec.clone();
        full.scene.obstacle_discovered_s.clear();
        assert!(full.obstacles_at(0.0).iter().all(|o| o.known));
        // Malformed data are errors naming the problem.
        let mut bad = rec.clone();
        bad.scene.obstacle_discovered_s.pop();
        assert!(matches!(bad.validate(), Err(RenderError::DiscoveryCount { expected: 6, found: 5 })));
        let mut bad = rec.clone();
        bad.obstacle_tracks[0].obstacle = 6;
        assert!(matches!(bad.validate(), Err(RenderError::ObstacleTrack { track: 0, .. })));
        let mut bad = rec.clone();
        bad.obstacle_tracks[0].offsets[3].0 = f64::NAN;
        assert!(bad.validate().unwrap_err().to_string().contains("time not finite"));
        let mut bad = rec.clone();
        bad.scene.path_versions[2].planned_at_s = 0.0;
        assert!(matches!(bad.validate(), Err(RenderError::BadTime { what: "path version", index: 2, .. })));
        let mut bad = rec;
        bad.strain_bound = Some(-1.0);
        assert!(matches!(bad.validate(), Err(RenderError::BadStrainBound { .. })));
    }

    #[test]
    fn one_frame_gives_four_identical_panels() {
        let rec = synthetic_recording(1, 0.1, 3);
        assert_eq!(rec.snapshot_frames().unwrap(), [0, 0, 0, 0]);
    }

    #[test]
    fn validate_names_the_problem() {
        let mut rec = synthetic_recording(3, 0.1, 3);
        rec.frames.clear();
        assert!(matches!(rec.validate(), Err(RenderError::NoFrames { .. })));
        let mut rec = synthetic_recording(3, 0.1, 3);
        rec.frames[1].followers.pop();
        let msg = rec.validate().unwrap_err().to_string();
        assert!(msg.contains("frame 1") && msg.contains("2 followers, expected 3"), "{msg}");
        let mut rec = synthetic_recording(3, 0.1, 3);
        rec.frames[2].t_s = f64::NAN;
        assert!(matches!(rec.validate(), Err(RenderError::BadTime { index: 2, .. })));
        let mut rec = synthetic_recording(3, 0.1, 3);
        rec.leader_count = 3;
        assert!(matches!(rec.validate(), Err(RenderError::LeaderCount { count: 3 })));
        let mut rec = synthetic_recording(3, 0.1, 3);
        rec.scene.bounds.max.x = rec.scene.bounds.min.x;
        assert!(matches!(rec.validate(), Err(RenderError::BadBounds { .. })));
    }

    #[test]
    fn head_is_the_midpoint_of_leaders_one_and_two() {
        let f = Frame {
            t_s: 0.0,
            leaders: vec![Vec2::new(1.0, -0.5), Vec2::new(1.0, 0.5), Vec2::zeros(), Vec2::zeros()],
            followers: vec![],
            reference_point: None,
        };
        assert_eq!(f.head(), Some(Vec2::new(1.0, 0.0)));
    }

    #[test]
    fn recording_round_trips_through_json() {
        let rec = synthetic_recording(4, 0.1, 2);
        let text = serde_json::to_string(&rec).unwrap();
        let back: RunRecording = serde_json::from_str(&text).unwrap();
        // serde_json (without `float_roundtrip`) parses floats to within an ulp or so.
        assert_eq!((back.frames.len(), back.leader_count, back.follower_count), (4, 10, 2));
        assert!((back.frames[3].leaders[9] - rec.frames[3].leaders[9]).norm() < 1e-12);
    }
}
