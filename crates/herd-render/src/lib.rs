//! # herd-render: pictures of recorded swarm-herding runs
//!
//! This crate owns all rendering of the project, and only rendering. It reads plain recorded
//! data ([`RunRecording`], [`Scene`]) and renders:
//!
//! - `path.svg` — the planned path over the world ([`render_path_svg`]);
//! - `snapshots.svg` / `.png` — the paper's Fig. 3: an overview of the run and one panel per
//!   snapshot time (by default ¼, ½, ¾ and the end), each framing the swarm
//!   ([`render_snapshots_svg`], [`render_snapshots_png`]);
//! - `errors.svg` / `.png` — the paper's Fig. 4, E_Γ and E_c (log axis) over time
//!   ([`render_errors_svg`], [`render_errors_png`]);
//! - `strain.svg` / `.png` — the largest spring strain over time with the Lemma's bound e*
//!   ([`render_strain_svg`], [`render_strain_png`]);
//! - `virtual.svg` — Fig. 2(iii), the followers' Voronoi cells in the virtual rectangle
//!   ([`render_virtual_svg`]);
//! - `replay.html` — one self-contained animated page, no network access
//!   ([`render_replay_html`]);
//! - an animated GIF of the run ([`render_gif`]; not among [`render_run_files`]' outputs
//!   yet).
//!
//! [`render_run_files`] renders the run outputs a [`FigureSelection`] asks for, in the order
//! they are written, under the file names of this crate ([`SNAPSHOTS_SVG`], …); writing them
//! (atomically) is the caller's job: this crate does no file I/O.
//!
//! ```
//! use herd_core::{Aabb2, Vec2, World};
//! use herd_render::{FigureSelection, MetricsSample, RunRecording, Scene, render_run_files};
//!
//! let world = World::new(Aabb2::new(Vec2::new(-2.0, -3.0), Vec2::new(12.0, 3.0)), vec![])?;
//! let path: Vec<Vec2> = (0..=20).map(|i| Vec2::new(0.5 * i as f64, 0.0)).collect();
//! let scene = Scene::from_world(&world, 0.5, path, Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0), 0.5);
//!
//! // Four leaders (one mesh) driving along x, recorded twice a second.
//! let mut rec = RunRecording::new("demo", scene, 4, 0, (1.0, 1.0), 21);
//! for k in 0..=20 {
//!     let (t_s, x) = (0.5 * k as f64, 0.45 * k as f64);
//!     let leaders = [Vec2::new(x + 1.0, 0.5), Vec2::new(x + 1.0, -0.5), Vec2::new(x, 0.5), Vec2::new(x, -0.5)];
//!     rec.push_frame(t_s, &leaders, &[], Some(Vec2::new(x + 0.5, 0.0)));
//!     let (tracking_error_m, coverage_error, max_strain) = (0.0, f64::NAN, 0.0);
//!     let (min_clearance_m, followers_outside) = (f64::INFINITY, 0);
//!     rec.push_metrics(MetricsSample { t_s, tracking_error_m, coverage_error, max_strain, min_clearance_m, followers_outside });
//! }
//! let files = render_run_files(&rec, &FigureSelection { replay: None, ..FigureSelection::default() })?;
//! let names: Vec<_> = files.iter().map(|f| f.name).collect();
//! assert_eq!(names, ["snapshots.svg", "snapshots.png", "errors.svg", "errors.png", "strain.svg", "strain.png"]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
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

mod animation;
mod error;
mod figures;
mod model;
mod outputs;
mod plot;
mod replay;
pub mod sweep;
// The synthetic recording of the tests: compiled into the unit tests here, and into the
// integration tests and the example with `#[path = "../src/synthetic.rs"] mod synthetic;`
// (it names this crate `herd_render` so that the same file compiles in both places).
#[cfg(test)]
extern crate self as herd_render;
#[cfg(test)]
mod synthetic;

pub use animation::{MAX_GIF_FRAMES, render_gif};
pub use error::{RenderError, SweepDataError};
pub use figures::{
    render_errors_png, render_errors_svg, render_path_svg, render_snapshots_png, render_snapshots_svg,
    render_strain_png, render_strain_svg, render_virtual_svg,
};
pub use model::{
    Frame, MAX_SNAPSHOTS, MetricsSample, ObstacleTrack, PathVersion, RunRecording, Scene, VirtualSnapshot,
};
pub use outputs::{
    ERRORS_PNG, ERRORS_SVG, FigureSelection, PATH_SVG, REPLAY_GIF, REPLAY_HTML, RenderedFile, SNAPSHOTS_PNG,
    SNAPSHOTS_SVG, STRAIN_PNG, STRAIN_SVG, VIRTUAL_SVG, render_run_files,
};
pub use replay::{ReplayOptions, render_replay_html};
