//! The figures and the replay: frames are kept in a [`RunRecording`] and drawn by
//! `herd-render` when the run ends.

use super::{Frame, RunEnd, RunStart, Sink, SinkError};
use crate::output::write_atomic;
use crate::plan::scene;
use herd_core::Vec2;
use herd_render::{
    FigureSelection, MetricsSample, ObstacleTrack, PathVersion, ReplayOptions, RunRecording, VirtualSnapshot,
    render_run_files,
};
use std::path::{Path, PathBuf};

/// Frames reserved up front at most (the recording grows beyond this as needed).
const MAX_RESERVED_FRAMES: u64 = 1 << 14;

/// Records every frame and, at the end, writes `snapshots.svg/png`, `errors.svg/png`,
/// `virtual.svg` (with `figures`) and `replay.html` (with `replay`).
#[derive(Debug)]
pub struct FigureSink {
    dir: PathBuf,
    figures: bool,
    replay: bool,
    recording: Option<RunRecording>,
    /// Moving obstacles: index and reference point at t = 0 (where the scene draws them).
    moving: Vec<(usize, Vec2)>,
    /// `output.snapshot_times_s`.
    snapshot_times_s: Option<Vec<f64>>,
}

impl FigureSink {
    /// A sink writing into `dir`.
    pub fn new(dir: &Path, figures: bool, replay: bool) -> Self {
        Self { dir: dir.to_owned(), figures, replay, recording: None, moving: Vec::new(), snapshot_times_s: None }
    }
}

impl Sink for FigureSink {
    fn name(&self) -> &str {
        "figures and replay"
    }

    fn begin(&mut self, start: &RunStart<'_>) -> Result<(), SinkError> {
        let meshes = start.meshes.len() as f64;
        let frames = (start.max_steps / start.record_every_steps + 1).min(MAX_RESERVED_FRAMES);
        let mut recording = RunRecording::new(
            start.scenario.config.name.clone(),
            scene(start.scenario, start.trajectory.path()),
            start.leader_count,
            start.follower_count,
            (meshes * start.spacing_m, start.spacing_m),
            frames as usize,
        );
        recording.strain_bound = Some(herd_leaders::LEMMA_STRAIN_BOUND);
        let obstacles = start.scenario.world.obstacles();
        self.moving = super::moving_obstacles(start.scenario)
            .into_iter()
            .map(|i| (i, obstacles[i].shape().reference_point()))
            .collect();
        recording.obstacle_tracks =
            self.moving.iter().map(|&(obstacle, _)| ObstacleTrack { obstacle, offsets: Vec::new() }).collect();
        self.snapshot_times_s = start.scenario.config.output.snapshot_times_s.clone();
        self.recording = Some(recording);
        Ok(())
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let Some(recording) = self.recording.as_mut() else { return Ok(()) };
        let followers = frame.followers.map_or(&[][..], |f| f.positions);
        recording.push_frame(frame.t_s, frame.leader_positions, followers, Some(frame.reference.position));
        let obstacles = frame.world.obstacles();
        for (track, &(i, at_start)) in recording.obstacle_tracks.iter_mut().zip(&self.moving) {
            track.offsets.push((frame.t_s, obstacles[i].shape().reference_point() - at_start));
        }
        let m = frame.metrics;
        recording.push_metrics(MetricsSample {
            t_s: m.t_s,
            tracking_error_m: m.tracking_error_m,
            coverage_error: m.coverage_error.unwrap_or(f64::NAN),
            max_strain: m.max_strain,
            min_clearance_m: m.min_clearance_m,
            followers_outside: m.followers_outside,
        });
        Ok(())
    }

    fn finish(&mut self, end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        let Some(recording) = self.recording.as_mut() else { return Ok(Vec::new()) };
        if end.plans.len() > 1 {
            // Planning online: draw the reference actually followed (every version spliced).
            recording.scene.reference_path = crate::online::followed(end.plans, crate::plan::PATH_CSV_SPACING_M)
                .into_iter()
                .map(|(_, p)| p)
                .collect();
        }
        recording.scene.path_versions = end
            .plans
            .iter()
            .map(|p| PathVersion {
                version: p.version,
                planned_at_s: p.t_s,
                path: p.trajectory.path().sample(crate::plan::PATH_CSV_SPACING_M).into_iter().map(|(_, q)| q).collect(),
            })
            .filter(|_| end.plans.len() > 1)
            .collect();
        recording.scene.obstacle_discovered_s = end.discovered_s.map(<[_]>::to_vec).unwrap_or_default();
        // Snapshot times after the run's end (it may end early, at the goal) are drawn at the end.
        if let (Some(times), Some(last)) = (&self.snapshot_times_s, recording.frames.last()) {
            let mut clamped: Vec<f64> = times.iter().map(|t| t.min(last.t_s)).collect();
            clamped.dedup();
            recording.snapshot_times_s = Some(clamped);
        }
        if let Some(c) = end.final_followers {
            recording.final_virtual = Some(VirtualSnapshot {
                t_s: end.summary.sim_time_s,
                followers_uv: c.locations().iter().map(|l| l.p_virtual).collect(),
                cells: (0..c.len()).map(|i| c.cell_virtual(i).to_vec()).collect(),
            });
        }
        let selection = FigureSelection {
            figures: self.figures,
            virtual_view: recording.follower_count > 0,
            replay: self.replay.then(ReplayOptions::default),
        };
        let mut files = Vec::new();
        for file in render_run_files(recording, &selection)? {
            let path = self.dir.join(file.name);
            write_atomic(&path, &file.bytes)?;
            files.push(path);
        }
        Ok(files)
    }
}
