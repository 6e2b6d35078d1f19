//! The static figures: the planned path, the paper's Fig. 3 (four snapshots), Fig. 4
//! (tracking and coverage errors) and Fig. 2(iii) (the virtual rectangle).

use herd_core::{Aabb2, Vec2};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::RenderError;
use crate::model::{MetricsSample, RunRecording, Scene};
use crate::plot::{
    FONT, Figure, colour, draw_legend, draw_polyline, draw_start_goal, draw_swarm, draw_world, equal_aspect_chart,
    finite_polygon, ladder_edges, plain_chart, pt, to_png, to_svg,
};

/// Width of the wide figures, pixels.
const WIDE_PX: u32 = 1600;

/// Height for a figure of width `w` showing `view` at equal scale, with room for labels.
fn height_for(view: Aabb2, w: u32, extra_px: u32, min: u32, max: u32) -> u32 {
    let e = view.extents();
    let aspect = if e.x > 0.0 && e.y > 0.0 { e.y / e.x } else { 1.0 };
    let plot_w = f64::from(w.saturating_sub(90));
    ((plot_w * aspect) as u32 + extra_px).clamp(min, max)
}

/// The view of a scene: its bounds, slightly grown.
fn scene_view(scene: &Scene) -> Aabb2 {
    let e = scene.bounds.extents();
    scene.bounds.loosened(0.02 * e.x.max(e.y))
}

// ---------------------------------------------------------------------------------------
// path.svg

struct PathFigure<'a> {
    scene: &'a Scene,
    grid_path: &'a [Vec2],
    size: (u32, u32),
}

impl Figure for PathFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError> {
        let area = root.titled("Planned reference path", (FONT, 24)).map_err(RenderError::draw)?;
        let (mut chart, _) = equal_aspect_chart(&area, scene_view(self.scene), "x (m)", "y (m)")?;
        draw_world(&mut chart, self.scene)?;
        if !self.scene.inflated_obstacles.is_empty() {
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(RenderError::draw)?
                .label("clearance")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour::OBSTACLE.mix(0.45)));
        }
        chart
            .draw_series(std::iter::empty::<Polygon<(f64, f64)>>())
            .map_err(RenderError::draw)?
            .label("obstacles")
            .legend(|(x, y)| Rectangle::new([(x + 2, y - 5), (x + 18, y + 5)], colour::OBSTACLE.filled()));
        draw_polyline(&mut chart, self.grid_path, colour::GRID_PATH.stroke_width(1), false)?;
        if self.grid_path.len() > 1 {
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(RenderError::draw)?
                .label("grid path")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour::GRID_PATH.stroke_width(1)));
        }
        draw_polyline(&mut chart, &self.scene.reference_path, colour::HEAD.stroke_width(3), false)?;
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
            .map_err(RenderError::draw)?
            .label("smoothed path")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour::HEAD.stroke_width(3)));
        draw_start_goal(&mut chart, self.scene, true)?;
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

/// `path.svg` for `herd plan`: bounds, obstacles (filled), their clearance outlines (faint),
/// the raw grid path (thin grey), the smoothed path (blue), start and goal (a disc of the goal
/// radius), metre axes at equal scale.
pub fn render_path_svg(scene: &Scene, grid_path: &[Vec2]) -> Result<String, RenderError> {
    scene.validate()?;
    let view = scene_view(scene);
    let size = (1200, height_for(view, 1200, 110, 400, 1400));
    to_svg(&PathFigure { scene, grid_path, size })
}

// ---------------------------------------------------------------------------------------
// snapshots.svg / .png

/// Follower dot radius: about a third of the spacing the followers would have if they
/// covered the body evenly, between 1 and 3 pixels.
fn follower_radius_px(rec: &RunRecording, px_per_m: f64) -> i32 {
    let (l, w) = rec.virtual_size;
    let area_px = (l * w).abs() * px_per_m * px_per_m;
    let spacing_px = (area_px / rec.follower_count.max(1) as f64).sqrt();
    if spacing_px.is_finite() { (0.3 * spacing_px).round().clamp(1.0, 3.0) as i32 } else { 2 }
}

struct SnapshotsFigure<'a> {
    rec: &'a RunRecording,
    frames: [usize; 4],
    grid: (usize, usize),
    size: (u32, u32),
}

impl<'a> SnapshotsFigure<'a> {
    fn new(rec: &'a RunRecording) -> Result<Self, RenderError> {
        let frames = rec.snapshot_frames()?;
        let view = scene_view(&rec.scene);
        let e = view.extents();
        // Wide worlds: 2 × 2 panels; tall ones: one row of four, as in the paper.
        let (grid, panel_w) = if e.x >= 0.8 * e.y { ((2, 2), WIDE_PX / 2) } else { ((1, 4), WIDE_PX / 4) };
        let panel_h = height_for(view, panel_w, 100, 220, 1200);
        let size = (WIDE_PX, 40 + panel_h * grid.0 as u32);
        Ok(Self { rec, frames, grid, size })
    }
}

impl Figure for SnapshotsFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError> {
        let rec = self.rec;
        let title = format!(
            "{}: {} leaders, {} followers (snapshots at 1/4, 1/2, 3/4 and the end)",
            rec.name, rec.leader_count, rec.follower_count
        );
        let body = root.titled(&title, (FONT, 22)).map_err(RenderError::draw)?;
        let panels = body.split_evenly(self.grid);
        let edges = ladder_edges(rec.leader_count);
        let view = scene_view(&rec.scene);
        for (k, (panel, &fi)) in panels.iter().zip(self.frames.iter()).enumerate() {
            let frame = &rec.frames[fi];
            let label = format!("({}) t = {:.2} s", ["i", "ii", "iii", "iv"][k], frame.t_s);
            let panel = panel.titled(&label, (FONT, 18)).map_err(RenderError::draw)?;
            let (mut chart, px_per_m) = equal_aspect_chart(&panel, view, "x (m)", "y (m)")?;
            let follower_px = follower_radius_px(rec, px_per_m);
            draw_world(&mut chart, &rec.scene)?;
            draw_polyline(&mut chart, &rec.scene.reference_path, BLACK.stroke_width(1), true)?;
            draw_start_goal(&mut chart, &rec.scene, false)?;
            let head = rec.head_trajectory(fi);
            draw_polyline(&mut chart, &head, colour::HEAD.stroke_width(2), false)?;
            let legend = k == 0;
            if legend {
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(RenderError::draw)?
                    .label("reference path")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1)));
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(RenderError::draw)?
                    .label("head c_x")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour::HEAD.stroke_width(2)));
            }
            draw_swarm(&mut chart, frame, &edges, 4, follower_px, legend)?;
            if legend {
                draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
            }
        }
        Ok(())
    }
}

/// The paper's Fig. 3 as SVG: four panels at the frames nearest to ¼, ½ and ¾ of the run and
/// at its end, each with the obstacles, the dashed reference path, the head trajectory up to
/// that time, the leader mesh (rungs, rails, both diagonals), leaders and followers.
pub fn render_snapshots_svg(rec: &RunRecording) -> Result<String, RenderError> {
    to_svg(&SnapshotsFigure::new(rec)?)
}

/// [`render_snapshots_svg`] as PNG bytes.
pub fn render_snapshots_png(rec: &RunRecording) -> Result<Vec<u8>, RenderError> {
    to_png(&SnapshotsFigure::new(rec)?)
}

// ---------------------------------------------------------------------------------------
// errors.svg / .png

struct ErrorsFigure<'a> {
    rec: &'a RunRecording,
}

/// `(t, value)` for the finite samples, split at non-finite values.
fn metric_runs(metrics: &[MetricsSample], value: impl Fn(&MetricsSample) -> f64) -> Vec<Vec<(f64, f64)>> {
    let pts: Vec<Vec2> = metrics.iter().map(|m| Vec2::new(m.t_s, value(m))).collect();
    crate::plot::finite_runs(&pts)
}

impl Figure for ErrorsFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 800)
    }

    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError> {
        let m = &self.rec.metrics;
        let title = format!("{}: tracking error and coverage error", self.rec.name);
        let body = root.titled(&title, (FONT, 22)).map_err(RenderError::draw)?;
        let panels = body.split_evenly((2, 1));
        let t0 = m.first().map_or(0.0, |s| s.t_s);
        let t1 = m.last().map_or(1.0, |s| s.t_s);
        let t_range = if t1 > t0 { (t0, t1) } else { (t0 - 0.5, t0 + 0.5) };
        type Pick = fn(&MetricsSample) -> f64;
        let series: [(&str, &str, Pick, RGBColor); 2] = [
            ("E_Γ: head distance to the path", "E_Γ (m)", |s| s.tracking_error_m, colour::HEAD),
            ("E_c = Σ‖C_i − p_i‖ in the virtual rectangle", "E_c (m)", |s| s.coverage_error, colour::COVERAGE),
        ];
        for (panel, (label, y_desc, pick, col)) in panels.iter().zip(series) {
            let runs = metric_runs(m, pick);
            let y_max = runs.iter().flatten().map(|p| p.1).fold(0.0_f64, f64::max);
            let y_min = runs.iter().flatten().map(|p| p.1).fold(0.0_f64, f64::min);
            let y_hi = if y_max > y_min { y_max + 0.08 * (y_max - y_min) } else { y_min + 1.0 };
            let mut chart = plain_chart(panel, t_range, (y_min, y_hi), "t (s)", y_desc)?;
            if runs.is_empty() {
                let c = ((t_range.0 + t_range.1) / 2.0, (y_min + y_hi) / 2.0);
                chart
                    .draw_series(std::iter::once(Text::new("no finite samples", c, (FONT, 18).into_font())))
                    .map_err(RenderError::draw)?;
            }
            let mut first = true;
            for run in runs {
                let s = chart.draw_series(LineSeries::new(run, col.stroke_width(2))).map_err(RenderError::draw)?;
                if first {
                    s.label(label)
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
                    first = false;
                }
            }
            if !first {
                draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
            }
        }
        Ok(())
    }
}

/// The paper's Fig. 4 as SVG: E_Γ (m) over time (top) and E_c over time (bottom).
/// Non-finite samples break the curves; an all-NaN series gives an empty, labelled panel.
pub fn render_errors_svg(rec: &RunRecording) -> Result<String, RenderError> {
    validate_metrics(rec)?;
    to_svg(&ErrorsFigure { rec })
}

/// [`render_errors_svg`] as PNG bytes.
pub fn render_errors_png(rec: &RunRecording) -> Result<Vec<u8>, RenderError> {
    validate_metrics(rec)?;
    to_png(&ErrorsFigure { rec })
}

fn validate_metrics(rec: &RunRecording) -> Result<(), RenderError> {
    if rec.metrics.is_empty() {
        return Err(RenderError::NoMetrics { name: rec.name.clone() });
    }
    let mut prev = f64::NEG_INFINITY;
    for (i, m) in rec.metrics.iter().enumerate() {
        if !m.t_s.is_finite() || m.t_s < prev {
            return Err(RenderError::BadTime { what: "metrics sample", index: i, t_s: m.t_s });
        }
        prev = m.t_s;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// virtual.svg

struct VirtualFigure<'a> {
    rec: &'a RunRecording,
    size: (u32, u32),
}

/// Pale fill colours for neighbouring cells (fixed palette, chosen by index).
const CELL_FILLS: [RGBColor; 6] = [
    RGBColor(222, 235, 247),
    RGBColor(229, 245, 224),
    RGBColor(254, 237, 222),
    RGBColor(239, 237, 245),
    RGBColor(255, 250, 210),
    RGBColor(224, 243, 248),
];

impl Figure for VirtualFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError> {
        let rec = self.rec;
        let snap =
            rec.final_virtual.as_ref().ok_or_else(|| RenderError::NoVirtualSnapshot { name: rec.name.clone() })?;
        let (length, width) = rec.virtual_size;
        let meshes = herd_core::mesh_count(rec.leader_count).max(1);
        let ell = length / meshes as f64;
        let title = format!(
            "{}: virtual rectangle [0, {:.2}] × [0, {:.2}] m, {} followers at t = {:.2} s",
            rec.name,
            length,
            width,
            snap.followers_uv.len(),
            snap.t_s
        );
        let area = root.titled(&title, (FONT, 22)).map_err(RenderError::draw)?;
        let rect = Aabb2::new(Vec2::zeros(), Vec2::new(length, width));
        let view = rect.loosened(0.12 * width.max(length / 8.0));
        let (mut chart, _) = equal_aspect_chart(&area, view, "u (m), head → tail", "v (m)")?;
        for (i, cell) in snap.cells.iter().enumerate() {
            if let Some(poly) = finite_polygon(cell) {
                chart
                    .draw_series(std::iter::once(Polygon::new(poly.clone(), CELL_FILLS[i % CELL_FILLS.len()].filled())))
                    .map_err(RenderError::draw)?;
                let mut closed = poly;
                closed.push(closed[0]);
                chart
                    .draw_series(std::iter::once(PathElement::new(closed, RGBColor(90, 90, 90).stroke_width(1))))
                    .map_err(RenderError::draw)?;
            }
        }
        // The rectangle and the mesh boundaries u = (h − 1) ℓ.
        let r = vec![(0.0, 0.0), (length, 0.0), (length, width), (0.0, width), (0.0, 0.0)];
        chart.draw_series(std::iter::once(PathElement::new(r, BLACK.stroke_width(2)))).map_err(RenderError::draw)?;
        for h in 1..meshes {
            let u = h as f64 * ell;
            chart
                .draw_series(DashedLineSeries::new(vec![(u, 0.0), (u, width)], 8, 5, colour::LEADER.stroke_width(2)))
                .map_err(RenderError::draw)?;
        }
        for h in 1..=meshes {
            let u = (h as f64 - 0.5) * ell;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("mesh {h}"),
                    (u, width + 0.02 * width.max(length / 8.0)),
                    TextStyle::from((FONT, 15).into_font())
                        .color(&colour::LEADER)
                        .pos(Pos::new(HPos::Center, VPos::Bottom)),
                )))
                .map_err(RenderError::draw)?;
        }
        // Virtual leader positions: x̃_{2r−1} = ((r−1)ℓ, W) (right rail), x̃_{2r} = ((r−1)ℓ, 0).
        for r in 1..=rec.leader_count / 2 {
            let u = (r - 1) as f64 * ell;
            for (k, v, vpos) in [(2 * r - 1, width, VPos::Bottom), (2 * r, 0.0, VPos::Top)] {
                chart
                    .draw_series(std::iter::once(Circle::new((u, v), 6, colour::LEADER.filled())))
                    .map_err(RenderError::draw)?;
                let dy = if v > 0.0 { 0.05 } else { -0.05 } * width.max(length / 8.0);
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("x{k}"),
                        (u, v + dy),
                        TextStyle::from((FONT, 14).into_font()).pos(Pos::new(HPos::Center, vpos)),
                    )))
                    .map_err(RenderError::draw)?;
            }
        }
        let dot = if snap.followers_uv.len() > 2000 { 1 } else { 3 };
        chart
            .draw_series(snap.followers_uv.iter().filter_map(pt).map(|p| Circle::new(p, dot, BLACK.filled())))
            .map_err(RenderError::draw)?;
        Ok(())
    }
}

/// Fig. 2(iii) as SVG: the virtual rectangle `[0, (M/2−1)ℓ] × [0, W]` with the followers'
/// Voronoi cells and generators at the end of the run, the mesh boundaries `u = (h−1)ℓ`
/// (dashed) and the virtual leader positions.
pub fn render_virtual_svg(rec: &RunRecording) -> Result<String, RenderError> {
    if rec.final_virtual.is_none() {
        return Err(RenderError::NoVirtualSnapshot { name: rec.name.clone() });
    }
    if rec.leader_count < 4 || !rec.leader_count.is_multiple_of(2) {
        return Err(RenderError::LeaderCount { count: rec.leader_count });
    }
    rec.validate_virtual_size()?;
    let (length, width) = rec.virtual_size;
    let rect = Aabb2::new(Vec2::zeros(), Vec2::new(length, width));
    let view = rect.loosened(0.12 * width.max(length / 8.0));
    let size = (WIDE_PX, height_for(view, WIDE_PX, 110, 300, 1600));
    to_svg(&VirtualFigure { rec, size })
}
