//! The figures and the replay: frames are kept in a [`RunRecording`] and drawn by
//! `herd-render` when the run ends.

use super::{Frame, RunEnd, RunStart, Sink, SinkError, names};
use crate::output::write_atomic;
use crate::plan::scene;
use herd_render::{MetricsSample, ReplayOptions, RunRecording, VirtualSnapshot};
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
}

impl FigureSink {
    /// A sink writing into `dir`.
    pub fn new(dir: &Path, figures: bool, replay: bool) -> Self {
        Self { dir: dir.to_owned(), figures, replay, recording: None }
    }
}

impl Sink for FigureSink {
    fn name(&self) -> &str {
        "figures and replay"
    }

    fn begin(&mut self, start: &RunStart<'_>) -> Result<(), SinkError> {
        let meshes = start.meshes.len() as f64;
        let frames = (start.max_steps / start.record_every_steps + 1).min(MAX_RESERVED_FRAMES);
        self.recording = Some(RunRecording::new(
            start.scenario.config.name.clone(),
            scene(start.scenario, start.trajectory.path()),
            start.leader_count,
            start.follower_count,
            (meshes * start.spacing_m, start.spacing_m),
            frames as usize,
        ));
        Ok(())
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let Some(recording) = self.recording.as_mut() else { return Ok(()) };
        let followers = frame.followers.map_or(&[][..], |f| f.positions);
        recording.push_frame(frame.t_s, frame.leader_positions, followers, Some(frame.reference.position));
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
        if let Some(c) = end.final_followers {
            recording.final_virtual = Some(VirtualSnapshot {
                t_s: end.summary.sim_time_s,
                followers_uv: c.locations().iter().map(|l| l.p_virtual).collect(),
                cells: (0..c.len()).map(|i| c.cell_virtual(i).to_vec()).collect(),
            });
        }
        let mut files = Vec::new();
        let mut put = |name: &str, bytes: &[u8]| -> Result<(), SinkError> {
            let p = self.dir.join(name);
            write_atomic(&p, bytes)?;
            files.push(p);
            Ok(())
        };
        if recording.frames.is_empty() {
            return Ok(files);
        }
        if self.figures {
            put(names::SNAPSHOTS_SVG, herd_render::render_snapshots_svg(recording)?.as_bytes())?;
            put(names::SNAPSHOTS_PNG, &herd_render::render_snapshots_png(recording)?)?;
            put(names::ERRORS_SVG, herd_render::render_errors_svg(recording)?.as_bytes())?;
            put(names::ERRORS_PNG, &herd_render::render_errors_png(recording)?)?;
            if recording.follower_count > 0 && recording.final_virtual.is_some() {
                put(names::VIRTUAL_SVG, herd_render::render_virtual_svg(recording)?.as_bytes())?;
            }
        }
        if self.replay {
            put(names::REPLAY_HTML, herd_render::render_replay_html(recording, &ReplayOptions::default())?.as_bytes())?;
        }
        Ok(files)
    }
}
