//! # herd-render: pictures of recorded swarm-herding runs
//!
//! This crate owns all rendering of the project, and only rendering. It reads plain recorded
//! data ([`RunRecording`], [`Scene`]) and writes:
//!
//! - `path.svg` — the planned path over the world ([`render_path_svg`]);
//! - `snapshots.svg` / `.png` — the paper's Fig. 3, four panels at ¼, ½, ¾ and the end of the
//!   run ([`render_snapshots_svg`], [`render_snapshots_png`]);
//! - `errors.svg` / `.png` — the paper's Fig. 4, E_Γ and E_c over time
//!   ([`render_errors_svg`], [`render_errors_png`]);
//! - `virtual.svg` — Fig. 2(iii), the followers' Voronoi cells in the virtual rectangle
//!   ([`render_virtual_svg`]);
//! - `replay.html` — one self-contained animated page, no network access
//!   ([`render_replay_html`]).
//!
//! Figures are drawn with `plotters` (SVG and bitmap backends, the embedded Noto Sans font);
//! PNGs are encoded with the `png` crate. The same input gives byte-identical output.
//!
//! ## Boundaries
//! `herd-render` depends on `herd-core` (for [`Vec2`](herd_core::Vec2),
//! [`Aabb2`](herd_core::Aabb2), [`World`](herd_core::World) and the ladder labelling) and on
//! nothing else of the workspace. It must never depend on `herd-planner`, `herd-leaders`,
//! `herd-followers` or `herd-sim`: the simulation records, this crate draws. Nothing here
//! computes a control law, a Voronoi tessellation of live data, or a metric.
#![warn(missing_docs)]

mod error;
mod figures;
mod model;
mod plot;
mod replay;
pub mod sweep;
pub mod synthetic;

use std::path::{Path, PathBuf};

pub use error::RenderError;
pub use figures::{
    render_errors_png, render_errors_svg, render_path_svg, render_snapshots_png, render_snapshots_svg,
    render_virtual_svg,
};
pub use model::{Frame, MetricsSample, RunRecording, Scene, VirtualSnapshot};
pub use replay::{ReplayOptions, render_replay_html};

fn write(dir: &Path, name: &str, bytes: &[u8], written: &mut Vec<PathBuf>) -> Result<(), RenderError> {
    let path = dir.join(name);
    std::fs::write(&path, bytes).map_err(|source| RenderError::Io { path: path.clone(), source })?;
    written.push(path);
    Ok(())
}

/// Writes every run figure into `dir` (created if missing): `snapshots.svg`,
/// `snapshots.png`, `errors.svg` and `errors.png` (when there are metrics), `virtual.svg`
/// (when there is a final virtual snapshot) and `replay.html`. Returns the files written,
/// in that order. Fails on the first error, naming the file for I/O errors.
pub fn write_run_outputs(rec: &RunRecording, dir: &Path, replay: &ReplayOptions) -> Result<Vec<PathBuf>, RenderError> {
    rec.validate()?;
    std::fs::create_dir_all(dir).map_err(|source| RenderError::Io { path: dir.to_path_buf(), source })?;
    let mut written = Vec::new();
    write(dir, "snapshots.svg", render_snapshots_svg(rec)?.as_bytes(), &mut written)?;
    write(dir, "snapshots.png", &render_snapshots_png(rec)?, &mut written)?;
    if !rec.metrics.is_empty() {
        write(dir, "errors.svg", render_errors_svg(rec)?.as_bytes(), &mut written)?;
        write(dir, "errors.png", &render_errors_png(rec)?, &mut written)?;
    }
    if rec.final_virtual.is_some() {
        write(dir, "virtual.svg", render_virtual_svg(rec)?.as_bytes(), &mut written)?;
    }
    write(dir, "replay.html", render_replay_html(rec, replay)?.as_bytes(), &mut written)?;
    Ok(written)
}
