//! The run as an animated GIF (the world view, one picture per 1/fps seconds of
//! simulated time), encoded by the pure-Rust `gif` crate with a fixed palette, so the same
//! recording gives the same bytes.

use std::borrow::Cow;

use herd_core::Aabb2;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::RenderError;
use crate::model::RunRecording;
use crate::plot::{
    FONT, Figure, SpringStyle, colour, draw_path_versions, draw_polyline, draw_start_goal, draw_swarm, draw_world,
    equal_aspect_chart, ladder_edges, render_rgb,
};

/// Most frames of a GIF (lower the frame rate for longer runs).
pub const MAX_GIF_FRAMES: usize = 2000;
/// Accepted widths, pixels.
const WIDTH_RANGE: (u32, u32) = (160, 2400);
/// Accepted frame rates, frames per second of simulated time.
const FPS_RANGE: (f64, f64) = (0.1, 50.0);

/// Levels per channel of the fixed palette (6 × 7 × 6 = 252 colours).
const LEVELS: [u32; 3] = [6, 7, 6];

/// The fixed palette, RGB triplets, padded to 256 entries.
fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(256 * 3);
    for r in 0..LEVELS[0] {
        for g in 0..LEVELS[1] {
            for b in 0..LEVELS[2] {
                for (v, n) in [(r, LEVELS[0]), (g, LEVELS[1]), (b, LEVELS[2])] {
                    p.push((v * 255 / (n - 1)) as u8);
                }
            }
        }
    }
    p.resize(256 * 3, 0);
    p
}

/// The palette index nearest to an RGB pixel (per channel).
fn index_of(px: &[u8]) -> u8 {
    let level = |v: u8, n: u32| (u32::from(v) * (n - 1) + 127) / 255;
    let (r, g, b) = (level(px[0], LEVELS[0]), level(px[1], LEVELS[1]), level(px[2], LEVELS[2]));
    (r * LEVELS[1] * LEVELS[2] + g * LEVELS[2] + b) as u8
}

struct GifFrame<'a> {
    rec: &'a RunRecording,
    /// Simulated time shown, seconds.
    t_s: f64,
    /// The recorded frame nearest to it.
    frame: usize,
    view: Aabb2,
    size: (u32, u32),
}

impl Figure for GifFrame<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError> {
        let rec = self.rec;
        let title = format!("{}   t = {:.2} s", rec.name, self.t_s);
        let area = root.titled(&title, (FONT, 16)).map_err(RenderError::draw)?;
        let (mut chart, px_per_m) = equal_aspect_chart(&area, self.view, "x (m)", "y (m)")?;
        draw_world(&mut chart, rec.scene.bounds, &rec.obstacles_at(self.t_s))?;
        draw_path_versions(&mut chart, &rec.scene, self.t_s)?;
        draw_polyline(&mut chart, &rec.scene.reference_path, BLACK.stroke_width(1), true)?;
        draw_start_goal(&mut chart, &rec.scene, false)?;
        draw_polyline(&mut chart, &rec.head_trajectory(self.frame), colour::HEAD.stroke_width(2), false)?;
        let follower_px = if rec.follower_count > 500 || px_per_m < 20.0 { 1 } else { 2 };
        let f = &rec.frames[self.frame];
        draw_swarm(&mut chart, f, &ladder_edges(rec.leader_count), &SpringStyle::of(rec), (3, follower_px))
    }
}

/// The run as an animated GIF, `width_px` wide (160 to 2 400), one picture every `1 / fps`
/// seconds of simulated time (`fps` from 0.1 to 50; the GIF's delay is rounded to whole
/// hundredths of a second), looping: the whole world with the obstacles where they are and as
/// sensed then, the path versions, the reference path, the head trail and the swarm of the
/// recorded frame nearest to each time. At most [`MAX_GIF_FRAMES`] pictures.
pub fn render_gif(rec: &RunRecording, fps: f64, width_px: u32) -> Result<Vec<u8>, RenderError> {
    rec.validate()?;
    if !(fps.is_finite() && (FPS_RANGE.0..=FPS_RANGE.1).contains(&fps)) {
        return Err(RenderError::GifOptions { what: "fps", value: fps, range: "0.1 to 50" });
    }
    if !(WIDTH_RANGE.0..=WIDTH_RANGE.1).contains(&width_px) {
        return Err(RenderError::GifOptions { what: "width_px", value: f64::from(width_px), range: "160 to 2400" });
    }
    let t0 = rec.frames[0].t_s;
    let t1 = rec.frames[rec.frames.len() - 1].t_s;
    let count = ((t1 - t0) * fps + 1e-9).floor() as usize + 1;
    if count > MAX_GIF_FRAMES {
        return Err(RenderError::GifOptions { what: "fps", value: fps, range: "at most 2000 pictures per run" });
    }
    let e = rec.scene.bounds.extents();
    let view = rec.scene.bounds.loosened(0.02 * e.x.max(e.y));
    let aspect = view.extents().y / view.extents().x;
    let height = ((f64::from(width_px.saturating_sub(80)) * aspect) as u32 + 90).clamp(120, 2 * width_px);
    let size = (width_px, height);
    let palette = palette();
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, width_px as u16, height as u16, &palette)?;
        enc.set_repeat(gif::Repeat::Infinite)?;
        let delay = (100.0 / fps).round().clamp(1.0, 1000.0) as u16;
        for k in 0..count {
            let t_s = t0 + k as f64 / fps;
            let frame = rec.nearest_frame(t_s).unwrap_or(0);
            let rgb = render_rgb(&GifFrame { rec, t_s, frame, view, size })?;
            let indices: Vec<u8> = rgb.chunks_exact(3).map(index_of).collect();
            let picture = gif::Frame {
                width: width_px as u16,
                height: height as u16,
                delay,
                buffer: Cow::Owned(indices),
                ..gif::Frame::default()
            };
            enc.write_frame(&picture)?;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::{synthetic_online_recording, synthetic_recording};

    fn decoded_frames(bytes: &[u8]) -> (usize, u16, u16, u16) {
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut dec = opts.read_info(std::io::Cursor::new(bytes)).unwrap();
        let (w, h) = (dec.width(), dec.height());
        let (mut n, mut delay) = (0, 0);
        while let Some(f) = dec.read_next_frame().unwrap() {
            n += 1;
            delay = f.delay;
        }
        (n, w, h, delay)
    }

    #[test]
    fn gif_decodes_to_one_picture_per_frame_interval() {
        // 41 frames at 0.25 s: 10 s; at 2 fps that is 21 pictures 0.5 s apart.
        let rec = synthetic_online_recording(41, 0.25, 30);
        let bytes = render_gif(&rec, 2.0, 400).unwrap();
        assert!(bytes.starts_with(b"GIF89a"));
        let (n, w, _, delay) = decoded_frames(&bytes);
        assert_eq!((n, w, delay), (21, 400, 50));
        assert_eq!(bytes, render_gif(&rec, 2.0, 400).unwrap(), "same input, same bytes");
        // One frame gives one picture.
        let (n, ..) = decoded_frames(&render_gif(&synthetic_recording(1, 0.1, 0), 10.0, 200).unwrap());
        assert_eq!(n, 1);
    }

    #[test]
    fn gif_options_out_of_range_are_errors() {
        let rec = synthetic_recording(5, 0.1, 2);
        for (fps, w) in [(0.0, 400), (f64::NAN, 400), (60.0, 400), (10.0, 10), (10.0, 5000)] {
            assert!(matches!(render_gif(&rec, fps, w), Err(RenderError::GifOptions { .. })), "{fps} {w}");
        }
        let long = synthetic_recording(2001, 1.0, 0);
        let err = render_gif(&long, 1.0, 200).unwrap_err();
        assert!(err.to_string().contains("at most 2000 pictures"), "{err}");
    }

    #[test]
    fn palette_indices_reproduce_the_house_colours_closely() {
        let p = palette();
        for c in [[255u8, 255, 255], [0, 0, 0], [214, 69, 65], [30, 100, 210], [20, 140, 70]] {
            let i = usize::from(index_of(&c));
            let d: i32 = (0..3).map(|k| (i32::from(p[3 * i + k]) - i32::from(c[k])).abs()).max().unwrap();
            assert!(d <= 26, "{c:?} → {:?}", &p[3 * i..3 * i + 3]);
        }
    }
}
