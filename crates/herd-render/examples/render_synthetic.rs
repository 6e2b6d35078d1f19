//! Renders every figure of a synthetic run into a folder, to look at them.
//!
//! ```text
//! cargo run -p herd-render --example render_synthetic -- [OUT_DIR] [FRAMES] [FOLLOWERS] [online]
//! ```
//! Defaults: `target/herd-render-example`, 400 frames (0.05 s apart), 200 followers; `online`
//! draws the recording planned online (path versions, obstacles sensed late, a moving and a
//! non-convex obstacle, springs coloured by strain).

use std::path::PathBuf;
use std::time::Instant;

#[path = "../src/synthetic.rs"]
mod synthetic;

use herd_render::{FigureSelection, PATH_SVG, render_path_svg, render_run_files};
use synthetic::synthetic_recording;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().unwrap_or_else(|| "target/herd-render-example".into()));
    let frames: usize = args.next().map_or(Ok(400), |s| s.parse())?;
    let followers: usize = args.next().map_or(Ok(200), |s| s.parse())?;

    let online = args.next().as_deref() == Some("online");
    let started = Instant::now();
    let rec = if online {
        synthetic::synthetic_online_recording(frames, 0.05, followers)
    } else {
        synthetic_recording(frames, 0.05, followers)
    };
    // A staircase "grid path" next to the smoothed one, as a planner would give.
    let grid_path: Vec<_> =
        rec.scene.reference_path.iter().map(|p| herd_core::Vec2::new(p.x, (p.y * 4.0).round() / 4.0)).collect();
    std::fs::create_dir_all(&dir)?;
    std::fs::write(dir.join(PATH_SVG), render_path_svg(&rec.scene, &grid_path)?)?;
    let mut files = vec![dir.join(PATH_SVG)];
    for file in render_run_files(&rec, &FigureSelection::default())? {
        std::fs::write(dir.join(file.name), &file.bytes)?;
        files.push(dir.join(file.name));
    }
    for f in &files {
        println!("{:>12} bytes  {}", std::fs::metadata(f)?.len(), f.display());
    }
    println!("rendered in {:.2} s", started.elapsed().as_secs_f64());
    Ok(())
}
