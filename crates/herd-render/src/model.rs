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
        Self { bounds: world.bounds(), obstacles, inflated_obstacles, reference_path, start, goal, goal_radius_m }
    }

    /// Checks that the bounds are a finite box of positive size.
    pub fn validate(&self) -> Result<(), RenderError> {
        let b = self.bounds;
        let ok = [b.min.x, b.min.y, b.max.x, b.max.y].iter().all(|v| v.is_finite())
            && b.min.x < b.max.x
            && b.min.y < b.max.y;
        if ok {
            Ok(())
        } else {
            Err(RenderError::BadBounds { min_x: b.min.x, min_y: b.min.y, max_x: b.max.x, max_y: b.max.y })
        }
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
        }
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

    /// The four snapshot frames of the paper's Fig. 3: nearest to ¼, ½ and ¾ of the run and
    /// the last frame. Times are measured from the first frame.
    pub fn snapshot_frames(&self) -> Result<[usize; 4], RenderError> {
        self.validate()?;
        let t0 = self.frames[0].t_s;
        let last = self.frames.len() - 1;
        let t1 = self.frames[last].t_s;
        let pick = |q: f64| self.nearest_frame(t0 + q * (t1 - t0)).unwrap_or(last);
        Ok([pick(0.25), pick(0.5), pick(0.75), last])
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
