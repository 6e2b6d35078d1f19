//! Shared plotting machinery: the embedded font, the SVG and PNG backends, equal-aspect
//! spatial charts and the drawing of scene elements.
//!
//! Every figure is drawn once, by code generic over the plotters backend, so the SVG and the
//! PNG of a figure are the same picture. Backend coordinates are integer pixels, which also
//! makes the SVG text independent of float formatting.

use std::sync::OnceLock;

use herd_core::{Aabb2, Vec2};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::register_font;

use crate::RenderError;
use crate::model::{Frame, Scene};

/// The font family every figure uses (the embedded Noto Sans Regular).
pub(crate) const FONT: &str = "sans-serif";

/// Colours shared by the static figures and (as CSS strings) the replay.
pub(crate) mod colour {
    use plotters::style::RGBColor;
    /// Obstacles (the paper's "red obstacles").
    pub const OBSTACLE: RGBColor = RGBColor(214, 69, 65);
    /// Leaders (the paper's "blue circles").
    pub const LEADER: RGBColor = RGBColor(30, 100, 210);
    /// Ladder springs.
    pub const MESH: RGBColor = RGBColor(70, 90, 130);
    /// Followers.
    pub const FOLLOWER: RGBColor = RGBColor(20, 140, 70);
    /// Head trajectory c_x(t).
    pub const HEAD: RGBColor = RGBColor(31, 119, 220);
    /// Goal disc.
    pub const GOAL: RGBColor = RGBColor(200, 140, 0);
    /// Start marker.
    pub const START: RGBColor = RGBColor(40, 160, 60);
    /// Raw grid path.
    pub const GRID_PATH: RGBColor = RGBColor(150, 150, 150);
    /// Coverage error curve.
    pub const COVERAGE: RGBColor = RGBColor(200, 90, 20);
}

/// Registers the embedded font with plotters, once per process.
pub(crate) fn ensure_font() -> Result<(), RenderError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, ttf_noto_sans::REGULAR).is_ok());
    if ok { Ok(()) } else { Err(RenderError::Font) }
}

/// A figure that can be drawn on any plotters backend.
pub(crate) trait Figure {
    /// Canvas size, pixels.
    fn size(&self) -> (u32, u32);
    /// Draws the whole figure on `root`.
    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError>;
}

/// Renders a figure to SVG text.
pub(crate) fn to_svg(fig: &impl Figure) -> Result<String, RenderError> {
    ensure_font()?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, fig.size()).into_drawing_area();
        root.fill(&WHITE).map_err(RenderError::draw)?;
        fig.draw(&root)?;
        root.present().map_err(RenderError::draw)?;
    }
    Ok(out)
}

/// Renders a figure to PNG bytes (8-bit RGB, via the `png` crate).
pub(crate) fn to_png(fig: &impl Figure) -> Result<Vec<u8>, RenderError> {
    ensure_font()?;
    let (w, h) = fig.size();
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(RenderError::draw)?;
        fig.draw(&root)?;
        root.present().map_err(RenderError::draw)?;
    }
    encode_png(&rgb, w, h)
}

/// Encodes an RGB buffer as PNG with fixed settings (deterministic bytes).
pub(crate) fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, RenderError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(rgb)?;
        writer.finish()?;
    }
    Ok(out)
}

/// The chart type of every figure.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Margin around a chart, pixels.
const MARGIN_PX: u32 = 12;
/// Height of the x tick-label area, pixels.
const X_LABEL_PX: u32 = 42;
/// Width of the y tick-label area, pixels.
const Y_LABEL_PX: u32 = 58;

fn chart_builder<'a, 'b, DB: DrawingBackend<ErrorType: 'static>>(
    area: &'a DrawingArea<DB, Shift>,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.margin(MARGIN_PX).margin_right(MARGIN_PX + 8).x_label_area_size(X_LABEL_PX).y_label_area_size(Y_LABEL_PX);
    b
}

/// A chart over `x` × `y` with labelled axes and a faint grid.
pub(crate) fn plain_chart<'a, DB: DrawingBackend<ErrorType: 'static>>(
    area: &'a DrawingArea<DB, Shift>,
    x: (f64, f64),
    y: (f64, f64),
    x_desc: &str,
    y_desc: &str,
) -> Result<Chart<'a, DB>, RenderError> {
    let mut chart = chart_builder(area).build_cartesian_2d(x.0..x.1, y.0..y.1).map_err(RenderError::draw)?;
    chart
        .configure_mesh()
        .bold_line_style(BLACK.mix(0.10))
        .light_line_style(TRANSPARENT)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .x_labels(8)
        .y_labels(6)
        .draw()
        .map_err(RenderError::draw)?;
    Ok(chart)
}

/// A chart showing at least `view` with equal scales on both axes (one metre is as long
/// horizontally as vertically): the shorter side of the view is widened about its centre.
/// Also returns the scale, pixels per metre.
pub(crate) fn equal_aspect_chart<'a, DB: DrawingBackend<ErrorType: 'static>>(
    area: &'a DrawingArea<DB, Shift>,
    view: Aabb2,
    x_desc: &str,
    y_desc: &str,
) -> Result<(Chart<'a, DB>, f64), RenderError> {
    let (pw, ph) = {
        let probe = chart_builder(area).build_cartesian_2d(0.0..1.0, 0.0..1.0).map_err(RenderError::draw)?;
        probe.plotting_area().dim_in_pixel()
    };
    let (x, y) = equal_aspect_ranges(view, pw.max(1), ph.max(1));
    let px_per_m = f64::from(pw.max(1)) / (x.1 - x.0);
    Ok((plain_chart(area, x, y, x_desc, y_desc)?, px_per_m))
}

/// The ranges that show `view` at equal scale in a `pw` × `ph` pixel plotting area.
pub(crate) fn equal_aspect_ranges(view: Aabb2, pw: u32, ph: u32) -> ((f64, f64), (f64, f64)) {
    let c = 0.5 * (view.min + view.max);
    let mut dx = (view.max.x - view.min.x).max(1e-9);
    let mut dy = (view.max.y - view.min.y).max(1e-9);
    let pixel_aspect = f64::from(pw) / f64::from(ph);
    if dx / dy < pixel_aspect {
        dx = dy * pixel_aspect;
    } else {
        dy = dx / pixel_aspect;
    }
    ((c.x - 0.5 * dx, c.x + 0.5 * dx), (c.y - 0.5 * dy, c.y + 0.5 * dy))
}

/// A finite point as a chart coordinate.
#[inline]
pub(crate) fn pt(p: &Vec2) -> Option<(f64, f64)> {
    (p.x.is_finite() && p.y.is_finite()).then_some((p.x, p.y))
}

/// Splits a polyline into runs of finite points (a NaN breaks the line).
pub(crate) fn finite_runs<'p>(points: impl IntoIterator<Item = &'p Vec2>) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for p in points {
        match pt(p) {
            Some(q) => cur.push(q),
            None => {
                if cur.len() > 1 {
                    runs.push(std::mem::take(&mut cur));
                } else {
                    cur.clear();
                }
            }
        }
    }
    if cur.len() > 1 {
        runs.push(cur);
    }
    runs
}

/// A closed polygon's finite vertices, or `None` when fewer than three are finite.
pub(crate) fn finite_polygon(points: &[Vec2]) -> Option<Vec<(f64, f64)>> {
    let v: Vec<_> = points.iter().filter_map(pt).collect();
    (v.len() >= 3).then_some(v)
}

/// A circle as a closed polygon in data coordinates.
pub(crate) fn circle_points(c: Vec2, r: f64, segments: usize) -> Vec<(f64, f64)> {
    (0..=segments)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / segments as f64;
            (c.x + r * a.cos(), c.y + r * a.sin())
        })
        .collect()
}

/// Draws a polyline split at non-finite points.
pub(crate) fn draw_polyline<DB: DrawingBackend<ErrorType: 'static>>(
    chart: &mut Chart<'_, DB>,
    points: &[Vec2],
    style: ShapeStyle,
    dashed: bool,
) -> Result<(), RenderError> {
    for run in finite_runs(points) {
        if dashed {
            chart.draw_series(DashedLineSeries::new(run, 9, 6, style)).map_err(RenderError::draw)?;
        } else {
            chart.draw_series(std::iter::once(PathElement::new(run, style))).map_err(RenderError::draw)?;
        }
    }
    Ok(())
}

/// Draws the bounds frame, the obstacles (filled) and their inflated outlines (faint).
pub(crate) fn draw_world<DB: DrawingBackend<ErrorType: 'static>>(
    chart: &mut Chart<'_, DB>,
    scene: &Scene,
) -> Result<(), RenderError> {
    let b = scene.bounds;
    let frame =
        vec![(b.min.x, b.min.y), (b.max.x, b.min.y), (b.max.x, b.max.y), (b.min.x, b.max.y), (b.min.x, b.min.y)];
    chart.draw_series(std::iter::once(PathElement::new(frame, BLACK.stroke_width(2)))).map_err(RenderError::draw)?;
    for outline in &scene.inflated_obstacles {
        if let Some(mut poly) = finite_polygon(outline) {
            poly.push(poly[0]);
            chart
                .draw_series(std::iter::once(PathElement::new(poly, colour::OBSTACLE.mix(0.45).stroke_width(1))))
                .map_err(RenderError::draw)?;
        }
    }
    for outline in &scene.obstacles {
        if let Some(poly) = finite_polygon(outline) {
            chart
                .draw_series(std::iter::once(Polygon::new(poly.clone(), colour::OBSTACLE.mix(0.85).filled())))
                .map_err(RenderError::draw)?;
            let mut closed = poly;
            closed.push(closed[0]);
            chart
                .draw_series(std::iter::once(PathElement::new(closed, colour::OBSTACLE.stroke_width(1))))
                .map_err(RenderError::draw)?;
        }
    }
    Ok(())
}

/// Draws the start marker and the goal disc of its radius.
pub(crate) fn draw_start_goal<DB: DrawingBackend<ErrorType: 'static>>(
    chart: &mut Chart<'_, DB>,
    scene: &Scene,
    legend: bool,
) -> Result<(), RenderError> {
    if let Some(g) = pt(&scene.goal) {
        let r = if scene.goal_radius_m.is_finite() && scene.goal_radius_m > 0.0 { scene.goal_radius_m } else { 0.0 };
        if r > 0.0 {
            let disc = circle_points(scene.goal, r, 48);
            chart
                .draw_series(std::iter::once(Polygon::new(disc.clone(), colour::GOAL.mix(0.25).filled())))
                .map_err(RenderError::draw)?;
            chart
                .draw_series(std::iter::once(PathElement::new(disc, colour::GOAL.stroke_width(2))))
                .map_err(RenderError::draw)?;
        }
        let s = chart
            .draw_series(std::iter::once(Cross::new(g, 6, colour::GOAL.stroke_width(2))))
            .map_err(RenderError::draw)?;
        if legend {
            s.label("goal").legend(|(x, y)| Circle::new((x + 10, y), 5, colour::GOAL.stroke_width(2)));
        }
    }
    if let Some(s) = pt(&scene.start) {
        let series = chart
            .draw_series(std::iter::once(TriangleMarker::new(s, 8, colour::START.filled())))
            .map_err(RenderError::draw)?;
        if legend {
            series.label("start").legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, colour::START.filled()));
        }
    }
    Ok(())
}

/// The spring edges of an M-leader ladder (0-based leader indices): rungs, both rails and
/// both diagonals of every mesh (MATH.md §1), in a fixed order.
pub(crate) fn ladder_edges(leader_count: usize) -> Vec<(usize, usize)> {
    let rows = leader_count / 2;
    let mut edges = Vec::with_capacity(rows + 4 * rows.saturating_sub(1));
    for r in 0..rows {
        edges.push((2 * r, 2 * r + 1));
    }
    for m in herd_core::ladder_meshes(leader_count) {
        let [a, b, c, d] = m.corners; // (x_{2h−1}, x_{2h}, x_{2h+2}, x_{2h+1})
        edges.push((a, d)); // right rail
        edges.push((b, c)); // left rail
        edges.push((a, c)); // diagonal A
        edges.push((b, d)); // diagonal B
    }
    edges
}

/// Draws the leader mesh (springs as thin lines, leaders as blue circles), the followers
/// (dots) and the reference point of one frame.
pub(crate) fn draw_swarm<DB: DrawingBackend<ErrorType: 'static>>(
    chart: &mut Chart<'_, DB>,
    frame: &Frame,
    edges: &[(usize, usize)],
    leader_px: i32,
    follower_px: i32,
    legend: bool,
) -> Result<(), RenderError> {
    let s = chart
        .draw_series(
            frame.followers.iter().filter_map(pt).map(|p| Circle::new(p, follower_px, colour::FOLLOWER.filled())),
        )
        .map_err(RenderError::draw)?;
    if legend {
        s.label("followers").legend(|(x, y)| Circle::new((x + 10, y), 3, colour::FOLLOWER.filled()));
    }
    let lines: Vec<_> =
        edges.iter().filter_map(|&(a, b)| Some(vec![pt(frame.leaders.get(a)?)?, pt(frame.leaders.get(b)?)?])).collect();
    let s = chart
        .draw_series(lines.into_iter().map(|l| PathElement::new(l, colour::MESH.mix(0.8).stroke_width(1))))
        .map_err(RenderError::draw)?;
    if legend {
        s.label("springs").legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour::MESH.stroke_width(1)));
    }
    let s = chart
        .draw_series(frame.leaders.iter().filter_map(pt).map(|p| Circle::new(p, leader_px, colour::LEADER.filled())))
        .map_err(RenderError::draw)?;
    if legend {
        s.label("leaders").legend(|(x, y)| Circle::new((x + 10, y), 5, colour::LEADER.filled()));
    }
    chart
        .draw_series(frame.leaders.iter().filter_map(pt).map(|p| Circle::new(p, leader_px, BLACK.stroke_width(1))))
        .map_err(RenderError::draw)?;
    if let Some(r) = frame.reference_point.as_ref().and_then(pt) {
        let s =
            chart.draw_series(std::iter::once(Cross::new(r, 5, BLACK.stroke_width(2)))).map_err(RenderError::draw)?;
        if legend {
            s.label("Γ(t)").legend(|(x, y)| Cross::new((x + 10, y), 4, BLACK.stroke_width(2)));
        }
    }
    Ok(())
}

/// Draws the legend box of a chart (upper right, white background).
pub(crate) fn draw_legend<'a, DB: DrawingBackend<ErrorType: 'static> + 'a>(
    chart: &mut Chart<'a, DB>,
    pos: SeriesLabelPosition,
) -> Result<(), RenderError> {
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font((FONT, 14))
        .draw()
        .map_err(RenderError::draw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_ranges_match_the_pixel_aspect() {
        let view = Aabb2::new(Vec2::new(0.0, 0.0), Vec2::new(10.0, 2.0));
        let ((x0, x1), (y0, y1)) = equal_aspect_ranges(view, 400, 200);
        assert!(((x1 - x0) / (y1 - y0) - 2.0).abs() < 1e-12);
        assert!(x0 <= 0.0 && x1 >= 10.0 && y0 <= 0.0 && y1 >= 2.0);
        let ((x0, x1), (y0, y1)) = equal_aspect_ranges(view, 100, 400);
        assert!(((x1 - x0) / (y1 - y0) - 0.25).abs() < 1e-12);
        assert!(x0 <= 0.0 && x1 >= 10.0);
    }

    #[test]
    fn ten_leader_ladder_has_21_springs_with_both_diagonals() {
        let e = ladder_edges(10);
        assert_eq!(e.len(), 21);
        // Mesh 1 = leaders (1, 2, 4, 3): rails 1-3 and 2-4, diagonals 1-4 and 2-3 (1-based).
        for pair in [(0, 2), (1, 3), (0, 3), (1, 2), (0, 1), (8, 9)] {
            assert!(e.contains(&pair), "{pair:?}");
        }
    }

    #[test]
    fn nan_breaks_a_polyline() {
        let p = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(f64::NAN, 0.0), Vec2::new(2.0, 0.0)];
        let runs = finite_runs(&p);
        assert_eq!(runs, vec![vec![(0.0, 0.0), (1.0, 0.0)]]);
    }
}
