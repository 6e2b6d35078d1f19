//! The figures of a run: their file names, and the one list of them in the order they are
//! written. Writing is the caller's (the simulation writes each file atomically).

use crate::figures::{
    render_errors_png, render_errors_svg, render_snapshots_png, render_snapshots_svg, render_strain_png,
    render_strain_svg, render_virtual_svg,
};
use crate::replay::{ReplayOptions, render_replay_html};
use crate::{RenderError, RunRecording};

/// The planned path over the world ([`crate::render_path_svg`], written by `herd plan`).
pub const PATH_SVG: &str = "path.svg";
/// The paper's Fig. 3 as SVG ([`crate::render_snapshots_svg`]).
pub const SNAPSHOTS_SVG: &str = "snapshots.svg";
/// The paper's Fig. 3 as PNG ([`crate::render_snapshots_png`]).
pub const SNAPSHOTS_PNG: &str = "snapshots.png";
/// The paper's Fig. 4 as SVG ([`crate::render_errors_svg`]).
pub const ERRORS_SVG: &str = "errors.svg";
/// The paper's Fig. 4 as PNG ([`crate::render_errors_png`]).
pub const ERRORS_PNG: &str = "errors.png";
/// The largest spring strain over time with the Lemma's bound, SVG ([`crate::render_strain_svg`]).
pub const STRAIN_SVG: &str = "strain.svg";
/// [`STRAIN_SVG`] as PNG ([`crate::render_strain_png`]).
pub const STRAIN_PNG: &str = "strain.png";
/// Fig. 2(iii), the virtual rectangle ([`crate::render_virtual_svg`]).
pub const VIRTUAL_SVG: &str = "virtual.svg";
/// The animated replay page ([`crate::render_replay_html`]).
pub const REPLAY_HTML: &str = "replay.html";
/// The run as an animated GIF ([`crate::render_gif`]; not rendered by [`render_run_files`]
/// yet: [`FigureSelection`] has no field for it, so that its callers' struct literals keep
/// compiling).
pub const REPLAY_GIF: &str = "replay.gif";

/// Which run outputs [`render_run_files`] renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FigureSelection {
    /// The static figures: snapshots, errors and strain (SVG and PNG), and `virtual.svg` if
    /// `virtual_view` is set.
    pub figures: bool,
    /// With `figures`: also `virtual.svg`, when the recording has a final virtual snapshot
    /// (a run with followers).
    pub virtual_view: bool,
    /// `replay.html` with these size caps, or no replay.
    pub replay: Option<ReplayOptions>,
}

impl Default for FigureSelection {
    /// Everything: the figures, the virtual view and the replay with default caps.
    fn default() -> Self {
        Self { figures: true, virtual_view: true, replay: Some(ReplayOptions::default()) }
    }
}

/// One rendered output file: its name (one of the constants of this module) and its bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RenderedFile {
    /// File name, e.g. [`SNAPSHOTS_SVG`].
    pub name: &'static str,
    /// The content.
    pub bytes: Vec<u8>,
}

/// Renders the outputs of a recorded run that `selection` asks for, in the order they are
/// to be written: [`SNAPSHOTS_SVG`], [`SNAPSHOTS_PNG`], [`ERRORS_SVG`], [`ERRORS_PNG`],
/// [`STRAIN_SVG`], [`STRAIN_PNG`], [`VIRTUAL_SVG`] (figures), then [`REPLAY_HTML`].
///
/// Everything drawn comes from the recording, which a run's recorded outputs determine: the
/// frames (`leaders.csv`, `followers.csv`), the metrics (`metrics.csv`), the followed path
/// (`path.csv`), the path versions (`paths.csv`, `replans.csv`), the moving obstacles
/// (`obstacles.csv`), the scene and snapshot times (`scenario.toml`), the final virtual
/// snapshot and the discovery times; so the same recording gives the same bytes. A recording without frames gives none;
/// `virtual.svg` needs `virtual_view` and a final virtual snapshot. Fails on the first
/// figure that cannot be rendered.
pub fn render_run_files(rec: &RunRecording, selection: &FigureSelection) -> Result<Vec<RenderedFile>, RenderError> {
    let mut files = Vec::new();
    if rec.frames.is_empty() {
        return Ok(files);
    }
    let mut put = |name: &'static str, bytes: Vec<u8>| files.push(RenderedFile { name, bytes });
    if selection.figures {
        put(SNAPSHOTS_SVG, render_snapshots_svg(rec)?.into_bytes());
        put(SNAPSHOTS_PNG, render_snapshots_png(rec)?);
        put(ERRORS_SVG, render_errors_svg(rec)?.into_bytes());
        put(ERRORS_PNG, render_errors_png(rec)?);
        put(STRAIN_SVG, render_strain_svg(rec)?.into_bytes());
        put(STRAIN_PNG, render_strain_png(rec)?);
        if selection.virtual_view && rec.final_virtual.is_some() {
            put(VIRTUAL_SVG, render_virtual_svg(rec)?.into_bytes());
        }
    }
    if let Some(options) = &selection.replay {
        put(REPLAY_HTML, render_replay_html(rec, options)?.into_bytes());
    }
    Ok(files)
}
