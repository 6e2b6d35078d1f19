//! `herd render RUN_DIR`: the figures, the replay and optionally an animated GIF, drawn again
//! from what a finished run folder holds, without running anything.
//!
//! The recording is rebuilt from the resolved `scenario.toml` (world, counts, snapshot times),
//! `summary.json` (discovery times) and the tables (`leaders`, `followers`, `reference`,
//! `metrics`, `obstacles`, `path`, `paths`, `replans`, as CSV or Parquet, whichever
//! `output.format` wrote). A run records its figures from the values its tables hold
//! (`sink::figures`), so the SVG figures and the replay come out byte for byte as the run
//! wrote them. Two limits: `virtual.svg` needs the followers' final Voronoi cells, which no
//! table holds, so it is not redrawn; and a run with `output.followers = false` has no
//! follower positions, so it is drawn without followers (the report says so).

use crate::SimError;
use crate::output::{FolderLock, write_atomic};
use crate::scenario::{LoadedScenario, load_scenario};
use crate::sink::figures::{end_recording, new_recording};
use crate::sink::names;
use crate::sink::table::read_table;
use herd_core::Vec2;
use herd_render::{FigureSelection, MetricsSample, PathVersion, ReplayOptions, render_gif, render_run_files};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// An animated GIF to write as well.
#[derive(Clone, Debug, PartialEq)]
pub struct GifRequest {
    /// Where to write it.
    pub path: PathBuf,
    /// Pictures per second of simulated time (0.1 to 50).
    pub fps: f64,
    /// Width in pixels (160 to 2 400).
    pub width_px: u32,
}

/// What `herd render` did.
#[derive(Clone, Debug, Default)]
pub struct RenderReport {
    /// Files written.
    pub files: Vec<PathBuf>,
    /// What could not be drawn as the run drew it, one line each.
    pub notes: Vec<String>,
}

fn folder_error(path: &Path, message: impl std::fmt::Display) -> SimError {
    SimError::RunFolder(format!("{}: {message}", path.display()))
}

/// A table as columns of numbers by name (text cells parse as numbers; empty cells as NaN).
struct Table {
    path: PathBuf,
    names: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn read(dir: &Path, scenario: &LoadedScenario, stem: &str) -> Result<Option<Table>, SimError> {
        let path = dir.join(scenario.config.output.format.file_name(stem));
        if !path.is_file() {
            return Ok(None);
        }
        let (names, rows) = read_table(&path).map_err(|e| folder_error(&path, e))?;
        Ok(Some(Table { path, names, rows }))
    }

    fn column(&self, name: &str) -> Result<usize, SimError> {
        self.names.iter().position(|n| n == name).ok_or_else(|| folder_error(&self.path, format!("no column `{name}`")))
    }

    fn number(&self, row: usize, column: usize) -> Result<f64, SimError> {
        let cell = self.rows[row].get(column).map(String::as_str).unwrap_or("");
        if cell.is_empty() {
            return Ok(f64::NAN);
        }
        cell.parse().map_err(|_| folder_error(&self.path, format!("row {}: `{cell}` is not a number", row + 2)))
    }

    fn points(&self, x: &str, y: &str) -> Result<Vec<Vec2>, SimError> {
        let (cx, cy) = (self.column(x)?, self.column(y)?);
        (0..self.rows.len()).map(|r| Ok(Vec2::new(self.number(r, cx)?, self.number(r, cy)?))).collect()
    }
}

/// Redraws the figures (not `virtual.svg`) and `replay.html` of the run in `dir` into `dir`,
/// and the GIF if asked.
pub fn render_run_dir(dir: &Path, gif: Option<&GifRequest>) -> Result<RenderReport, SimError> {
    let summary_path = dir.join(names::SUMMARY_JSON);
    let summary: serde_json::Value = match std::fs::read(&summary_path) {
        Ok(bytes) => serde_json::from_slice(&bytes).map_err(|e| folder_error(&summary_path, e))?,
        Err(e) => return Err(folder_error(&summary_path, format!("{e} (not a finished run folder)"))),
    };
    let scenario = load_scenario(&dir.join(names::SCENARIO_TOML)).map_err(|e| SimError::RunFolder(e.to_string()))?;
    let mut report = RenderReport::default();
    let table = |stem: &str| Table::read(dir, &scenario, stem);
    let need = |t: Option<Table>, stem: &str| {
        t.ok_or_else(|| folder_error(&dir.join(scenario.config.output.format.file_name(stem)), "missing"))
    };
    let leaders = need(table("leaders")?, "leaders")?;
    let metrics = need(table("metrics")?, "metrics")?;
    let reference = need(table("reference")?, "reference")?;
    let path = need(table("path")?, "path")?;
    let followers = table("followers")?;
    let m = scenario.config.leaders.count;
    let frames = metrics.rows.len();
    if frames == 0 || leaders.rows.len() != frames * m || reference.rows.len() != frames {
        return Err(folder_error(
            dir,
            format!(
                "the tables do not fit together: {frames} metrics rows, {} leader rows for {m} leaders, {} reference rows",
                leaders.rows.len(),
                reference.rows.len()
            ),
        ));
    }
    let n = match &followers {
        Some(f) if f.rows.len() % frames == 0 => f.rows.len() / frames,
        Some(f) => {
            return Err(folder_error(&f.path, format!("{} rows are not {frames} frames of followers", f.rows.len())));
        }
        None => {
            if scenario.config.output.followers {
                report.notes.push("no followers table: drawn without followers".to_owned());
            } else {
                report
                    .notes
                    .push("output.followers = false: no follower positions, drawn without followers".to_owned());
            }
            0
        }
    };
    let (mut recording, moving) = new_recording(&scenario, path.points("x", "y")?, m, n, frames);
    let leader_xy = leaders.points("x", "y")?;
    let follower_xy = match &followers {
        Some(f) => f.points("x", "y")?,
        None => Vec::new(),
    };
    let reference_xy = reference.points("x", "y")?;
    let t_col = leaders.column("t")?;
    for k in 0..frames {
        let t_s = leaders.number(k * m, t_col)?;
        let fs = if n > 0 { &follower_xy[k * n..(k + 1) * n] } else { &[][..] };
        recording.push_frame(t_s, &leader_xy[k * m..(k + 1) * m], fs, Some(reference_xy[k]));
    }
    let col = |name: &str| metrics.column(name);
    let (t, e, c, s, cl, out) = (
        col("t")?,
        col("tracking_error")?,
        col("coverage_error")?,
        col("max_strain")?,
        col("min_clearance")?,
        col("followers_outside")?,
    );
    for r in 0..frames {
        recording.push_metrics(MetricsSample {
            t_s: metrics.number(r, t)?,
            tracking_error_m: metrics.number(r, e)?,
            coverage_error: metrics.number(r, c)?,
            max_strain: metrics.number(r, s)?,
            min_clearance_m: metrics.number(r, cl)?,
            followers_outside: metrics.number(r, out)? as usize,
        });
    }
    if !moving.is_empty() {
        let obstacles = need(table("obstacles")?, "obstacles")?;
        let (t, id) = (obstacles.column("t")?, obstacles.column("id")?);
        let xy = obstacles.points("x", "y")?;
        for (r, at) in xy.iter().enumerate() {
            let i = obstacles.number(r, id)? as usize;
            if let Some(k) = moving.iter().position(|(o, _)| *o == i) {
                recording.obstacle_tracks[k].offsets.push((obstacles.number(r, t)?, at - moving[k].1));
            }
        }
    }
    let versions = path_versions(&table("paths")?, &table("replans")?)?;
    let discovered: Vec<Option<f64>> = summary["obstacles_discovered_s"]
        .as_array()
        .map(|a| a.iter().map(serde_json::Value::as_f64).collect())
        .unwrap_or_default();
    end_recording(&mut recording, versions, discovered, scenario.config.output.snapshot_times_s.as_deref());
    let _lock = FolderLock::acquire(dir)?;
    let selection = FigureSelection { figures: true, virtual_view: false, replay: Some(ReplayOptions::default()) };
    for file in render_run_files(&recording, &selection)? {
        let target = dir.join(file.name);
        write_atomic(&target, &file.bytes)?;
        report.files.push(target);
    }
    if let Some(g) = gif {
        let bytes = render_gif(&recording, g.fps, g.width_px)?;
        write_atomic(&g.path, &bytes)?;
        report.files.push(g.path.clone());
    }
    Ok(report)
}

/// The path versions from `paths` (`version,s,x,y`) and `replans` (`t,version,…`).
fn path_versions(paths: &Option<Table>, replans: &Option<Table>) -> Result<Vec<PathVersion>, SimError> {
    let Some(paths) = paths else { return Ok(Vec::new()) };
    let mut planned_at: BTreeMap<usize, f64> = BTreeMap::new();
    if let Some(r) = replans {
        let (t, v) = (r.column("t")?, r.column("version")?);
        for row in 0..r.rows.len() {
            planned_at.insert(r.number(row, v)? as usize, r.number(row, t)?);
        }
    }
    let v = paths.column("version")?;
    let xy = paths.points("x", "y")?;
    let mut out: Vec<PathVersion> = Vec::new();
    for (row, p) in xy.into_iter().enumerate() {
        let version = paths.number(row, v)? as usize;
        match out.last_mut() {
            Some(last) if last.version == version => last.path.push(p),
            _ => out.push(PathVersion {
                version,
                planned_at_s: planned_at.get(&version).copied().unwrap_or(0.0),
                path: vec![p],
            }),
        }
    }
    Ok(out)
}
