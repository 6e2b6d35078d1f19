//! The figures and the replay: frames are kept in a [`RunRecording`] and drawn by
//! `herd-render` when the run ends.
//!
//! The recording holds what the run's tables hold: with `output.format = "csv"` every value
//! is rounded as the CSV writes it ([`crate::format::quantize`]: states to 6 decimals, times
//! and metrics to 9), with Parquet the full values. So `herd render RUN_DIR`
//! ([`crate::render`]), which builds the same recording from the tables, redraws the run's
//! figures and replay byte for byte.

use super::{Frame, RunEnd, RunStart, Sink, SinkError};
use crate::format::{STATE_DECIMALS, TIME_DECIMALS, quantize};
use crate::output::write_atomic;
use crate::scenario::LoadedScenario;
use crate::sink::table::TableFormat;
use herd_core::Vec2;
use herd_render::{
    FigureSelection, MetricsSample, ObstacleTrack, PathVersion, ReplayOptions, RunRecording, Scene, VirtualSnapshot,
    render_run_files,
};
use std::path::{Path, PathBuf};

/// Frames reserved up front at most (the recording grows beyond this as needed).
const MAX_RESERVED_FRAMES: u64 = 1 << 14;

/// Records every frame and, at the end, writes `snapshots.svg/png`, `errors.svg/png`,
/// `strain.svg/png`, `virtual.svg` (with `figures`) and `replay.html` (with `replay`).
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
    /// Round as the CSV tables do (`output.format = "csv"`).
    as_csv: bool,
    leaders: Vec<Vec2>,
    followers: Vec<Vec2>,
}

impl FigureSink {
    /// A sink writing into `dir`.
    pub fn new(dir: &Path, figures: bool, replay: bool) -> Self {
        Self {
            dir: dir.to_owned(),
            figures,
            replay,
            recording: None,
            moving: Vec::new(),
            snapshot_times_s: None,
            as_csv: true,
            leaders: Vec::new(),
            followers: Vec::new(),
        }
    }
}

/// A value as the tables hold it: rounded to `decimals` for CSV, whole for Parquet.
pub(crate) fn as_table(x: f64, decimals: usize, as_csv: bool) -> f64 {
    if as_csv { quantize(x, decimals) } else { x }
}

fn point_as_table(p: Vec2, as_csv: bool) -> Vec2 {
    Vec2::new(as_table(p.x, STATE_DECIMALS, as_csv), as_table(p.y, STATE_DECIMALS, as_csv))
}

/// The recording a run starts (shared with `herd render`): the scene with the followed path
/// `path` (world frame), the counts, the virtual rectangle, e*, the moving obstacles' tracks.
pub(crate) fn new_recording(
    scenario: &LoadedScenario,
    path: Vec<Vec2>,
    leader_count: usize,
    follower_count: usize,
    capacity: usize,
) -> (RunRecording, Vec<(usize, Vec2)>) {
    let cfg = &scenario.config;
    let scene = Scene::from_world(
        // The walls of `world.bounds_are_walls` lie outside the map: not drawn.
        &scenario.world.without_walls(),
        cfg.planner.clearance_m,
        path,
        scenario.start.position,
        scenario.goal,
        cfg.goal.radius,
    );
    let spacing = cfg.leaders.spacing_m;
    let meshes = (leader_count / 2).saturating_sub(1) as f64;
    let mut recording =
        RunRecording::new(cfg.name.clone(), scene, leader_count, follower_count, (meshes * spacing, spacing), capacity);
    recording.strain_bound = Some(herd_leaders::LEMMA_STRAIN_BOUND);
    let obstacles = scenario.world.obstacles();
    let moving: Vec<(usize, Vec2)> =
        super::moving_obstacles(scenario).into_iter().map(|i| (i, obstacles[i].shape().reference_point())).collect();
    recording.obstacle_tracks =
        moving.iter().map(|&(obstacle, _)| ObstacleTrack { obstacle, offsets: Vec::new() }).collect();
    (recording, moving)
}

/// What the end of a run adds (shared with `herd render`): the path versions (drawn when
/// there are several), the discovery times, the snapshot times (a time after the last frame
/// drawn at it).
pub(crate) fn end_recording(
    recording: &mut RunRecording,
    versions: Vec<PathVersion>,
    discovered_s: Vec<Option<f64>>,
    snapshot_times_s: Option<&[f64]>,
) {
    recording.scene.path_versions = if versions.len() > 1 { versions } else { Vec::new() };
    recording.scene.obstacle_discovered_s = discovered_s;
    if let (Some(times), Some(last)) = (snapshot_times_s, recording.frames.last()) {
        let mut clamped: Vec<f64> = times.iter().map(|t| t.min(last.t_s)).collect();
        clamped.dedup();
        recording.snapshot_times_s = Some(clamped);
    }
}

impl Sink for FigureSink {
    fn name(&self) -> &str {
        "figures and replay"
    }

    fn begin(&mut self, start: &RunStart<'_>) -> Result<(), SinkError> {
        let frames = (start.max_steps / start.record_every_steps + 1).min(MAX_RESERVED_FRAMES);
        let output = &start.scenario.config.output;
        self.as_csv = output.format == TableFormat::Csv;
        let path =
            start.trajectory.path().sample(crate::plan::PATH_CSV_SPACING_M).into_iter().map(|(_, p)| p).collect();
        let (recording, moving) =
            new_recording(start.scenario, path, start.leader_count, start.follower_count, frames as usize);
        self.moving = moving;
        self.snapshot_times_s = output.snapshot_times_s.clone();
        self.recording = Some(recording);
        Ok(())
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let Some(recording) = self.recording.as_mut() else { return Ok(()) };
        let as_csv = self.as_csv;
        self.leaders.clear();
        self.leaders.extend(frame.leader_positions.iter().map(|p| point_as_table(*p, as_csv)));
        self.followers.clear();
        if let Some(f) = frame.followers {
            self.followers.extend(f.positions.iter().map(|p| point_as_table(*p, as_csv)));
        }
        let t_s = as_table(frame.t_s, TIME_DECIMALS, as_csv);
        recording.push_frame(
            t_s,
            &self.leaders,
            &self.followers,
            Some(point_as_table(frame.reference.position, as_csv)),
        );
        let obstacles = frame.world.obstacles();
        for (track, &(i, at_start)) in recording.obstacle_tracks.iter_mut().zip(&self.moving) {
            let at = point_as_table(obstacles[i].shape().reference_point(), as_csv);
            track.offsets.push((t_s, at - at_start));
        }
        let m = frame.metrics;
        let metric = |x: f64| as_table(x, TIME_DECIMALS, as_csv);
        recording.push_metrics(MetricsSample {
            t_s: metric(m.t_s),
            tracking_error_m: metric(m.tracking_error_m),
            coverage_error: m.coverage_error.map_or(f64::NAN, metric),
            max_strain: metric(m.max_strain),
            min_clearance_m: metric(m.min_clearance_m),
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
        let versions = end
            .plans
            .iter()
            .map(|p| PathVersion {
                version: p.version,
                planned_at_s: as_table(p.t_s, TIME_DECIMALS, self.as_csv),
                path: p.trajectory.path().sample(crate::plan::PATH_CSV_SPACING_M).into_iter().map(|(_, q)| q).collect(),
            })
            .collect();
        let discovered = end.discovered_s.map(<[_]>::to_vec).unwrap_or_default();
        end_recording(recording, versions, discovered, self.snapshot_times_s.as_deref());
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
