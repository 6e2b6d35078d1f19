//! Shared plotting machinery: the embedded font, the SVG and PNG backends, equal-aspect
//! spatial charts and the drawing of scene elements.
//!
//! Every figure is drawn once, by code generic over the plotters backend, so the SVG and the
//! PNG of a figure are the same picture. Backend coordinates are integer pixels, which also
//! makes the SVG text independent of float formatting.

use std::sync::OnceLock;

use herd_core::{Aabb2, Vec2};
use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::register_font;
use plotters::style::text_anchor;

use crate::RenderError;
use crate::model::{Frame, ObstacleAt, Scene};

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
    /// Planned path versions (faint).
    pub const VERSION: RGBColor = RGBColor(120, 70, 170);
    /// Strain curve.
    pub const STRAIN: RGBColor = RGBColor(110, 60, 150);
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

/// Renders a figure to an 8-bit RGB buffer (rows top to bottom).
pub(crate) fn render_rgb(fig: &impl Figure) -> Result<Vec<u8>, RenderError> {
    ensure_font()?;
    let (w, h) = fig.size();
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(RenderError::draw)?;
        fig.draw(&root)?;
        root.present().map_err(RenderError::draw)?;
    }
    Ok(rgb)
}

/// Renders a figure to PNG bytes (8-bit RGB, via the `png` crate).
pub(crate) fn to_png(fig: &impl Figure) -> Result<Vec<u8>, RenderError> {
    let (w, h) = fig.size();
    encode_png(&render_rgb(fig)?, w, h)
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
    let mut mesh = chart.configure_mesh();
    house_mesh(&mut mesh, x_desc, y_desc).y_labels(6).draw().map_err(RenderError::draw)?;
    Ok(chart)
}

/// The axis style of every chart: a faint grid, labelled axes, the embedded font.
fn house_mesh<'m, 'a, 'b, X: Ranged, Y: Ranged, DB: DrawingBackend>(
    mesh: &'m mut MeshStyle<'a, 'b, X, Y, DB>,
    x_desc: &str,
    y_desc: &str,
) -> &'m mut MeshStyle<'a, 'b, X, Y, DB> {
    mesh.bold_line_style(BLACK.mix(0.10))
        .light_line_style(TRANSPARENT)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .x_labels(8)
}

/// A log-axis tick label: values 1, 2 and 5 × 10^k only, plain between 0.001 and 10 000,
/// else `2e-5`; other values get no label.
pub(crate) fn log_tick(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let e = v.log10().floor();
    let mantissa = v / 10f64.powf(e);
    let Some(m) = [1.0, 2.0, 5.0, 10.0].into_iter().find(|m| (mantissa - m).abs() < 1e-6 * m) else {
        return String::new();
    };
    let (m, e) = if m == 10.0 { (1.0, e + 1.0) } else { (m, e) };
    if (-3.0..4.0).contains(&e) {
        let decimals = (-e).max(0.0) as usize;
        format!("{:.decimals$}", m * 10f64.powf(e))
    } else {
        format!("{m}e{e}")
    }
}

/// A chart over `x` × `y` with `y` on a log axis (`y.0 > 0`), labelled axes and a faint grid.
pub(crate) fn log_chart<'a, DB: DrawingBackend<ErrorType: 'static>>(
    area: &'a DrawingArea<DB, Shift>,
    x: (f64, f64),
    y: (f64, f64),
    x_desc: &str,
    y_desc: &str,
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, LogCoord<f64>>>, RenderError> {
    let mut chart =
        chart_builder(area).build_cartesian_2d(x.0..x.1, (y.0..y.1).log_scale()).map_err(RenderError::draw)?;
    let y_tick = |v: &f64| log_tick(*v);
    let mut mesh = chart.configure_mesh();
    house_mesh(&mut mesh, x_desc, y_desc).y_labels(12).y_label_formatter(&y_tick).draw().map_err(RenderError::draw)?;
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

/// The data rectangle `(x0, x1, y0, y1)` a chart shows.
pub(crate) fn chart_view<DB: DrawingBackend>(chart: &Chart<'_, DB>) -> (f64, f64, f64, f64) {
    let (x, y) = (chart.x_range(), chart.y_range());
    (x.start, x.end, y.start, y.end)
}

fn inside(p: (f64, f64), r: (f64, f64, f64, f64)) -> bool {
    p.0 >= r.0 && p.0 <= r.1 && p.1 >= r.2 && p.1 <= r.3
}

/// Clips a polyline to the rectangle `r` (Liang–Barsky per segment): the runs inside.
/// Plotters clamps points outside the chart onto its border, which would bend lines.
pub(crate) fn clip_polyline(line: &[(f64, f64)], r: (f64, f64, f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in line.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        let mut keep = true;
        for (p, q) in [(-dx, a.0 - r.0), (dx, r.1 - a.0), (-dy, a.1 - r.2), (dy, r.3 - a.1)] {
            if p == 0.0 {
                if q < 0.0 {
                    keep = false;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if !keep || t0 > t1 {
            if cur.len() > 1 {
                runs.push(std::mem::take(&mut cur));
            }
            cur.clear();
            continue;
        }
        let p0 = (a.0 + t0 * dx, a.1 + t0 * dy);
        let p1 = (a.0 + t1 * dx, a.1 + t1 * dy);
        if cur.last() != Some(&p0) {
            if cur.len() > 1 {
                runs.push(std::mem::take(&mut cur));
            }
            cur.clear();
            cur.push(p0);
        }
        cur.push(p1);
        if t1 < 1.0 {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if cur.len() > 1 {
        runs.push(cur);
    }
    runs
}

/// Clips a polygon (convex or not) to the rectangle `r` (Sutherland–Hodgman against the four
/// sides, which is exact for a convex window); fewer than three points when nothing is left.
pub(crate) fn clip_polygon(poly: &[(f64, f64)], r: (f64, f64, f64, f64)) -> Vec<(f64, f64)> {
    if poly.iter().all(|&p| inside(p, r)) {
        return poly.to_vec();
    }
    let mut out = poly.to_vec();
    // (axis, bound, keep values above the bound)
    for (axis, bound, above) in [(0, r.0, true), (0, r.1, false), (1, r.2, true), (1, r.3, false)] {
        let input = std::mem::take(&mut out);
        let n = input.len();
        let val = |p: (f64, f64)| if axis == 0 { p.0 } else { p.1 };
        let keep = |p: (f64, f64)| if above { val(p) >= bound } else { val(p) <= bound };
        for i in 0..n {
            let (a, b) = (input[i], input[(i + 1) % n]);
            if keep(a) {
                out.push(a);
            }
            if keep(a) != keep(b) {
                let t = (bound - val(a)) / (val(b) - val(a));
                out.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
            }
        }
    }
    out
}

/// Draws a filled polygon clipped to the chart.
pub(crate) fn fill_polygon<DB: DrawingBackend<ErrorType: 'static>>(
    chart: &mut Chart<'_, DB>,
    poly: &[(f64, f64)],
    style: ShapeStyle,
) -> Result<(), RenderError> {
    let clipped = clip_polygon(poly, chart_view(chart));
    if clipped.len() >= 3 {
        chart.draw_series(std::iter::once(Polygon::new(clipped, style))).map_err(RenderError::draw)?;
    }
    Ok(())
}

/// Draws a line (finite points) clipped to the chart, solid or dashed.
pub(crate) fn stroke_line<DB: DrawingBackend<ErrorType: 'static>>(
    chart: &mut Chart<'_, DB>,
    line: &[(f64, f64)],
    style: ShapeStyle,
    dashed: bool,
) -> Result<(), RenderError> {
    for run in clip_polyline(line, chart_view(chart)) {
        if dashed {
            chart.draw_series(DashedLineSeries::new(run, 9, 6, style)).map_err(RenderError::draw)?;
        } else {
            chart.draw_series(std::iter::once(PathElement::new(run, style))).map_err(RenderError::draw)?;
        }
    }
    Ok(())
}

/// The finite points of `points` that the chart shows.
pub(crate) fn visible<'p, DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    points: impl IntoIterator<Item = &'p Vec2>,
) -> Vec<(f64, f64)> {
    let r = chart_view(chart);
    points.into_iter().filter_map(pt).filter(|&p| inside(p, r)).collect()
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
        stroke_line(chart, &run, style, dashed)?;
    }
    Ok(())
}

/// Draws the bounds frame, the obstacles where they are and their inflated outlines (faint):
/// known obstacles filled with a solid outline, obstacles not yet sensed faded with a dashed
/// outline. Outlines are exact polygons (possibly non-convex), filled as they are.
pub(crate) fn draw_world<DB: DrawingBackend<ErrorType: 'static>>(
    chart: &mut Chart<'_, DB>,
    bounds: Aabb2,
    obstacles: &[ObstacleAt],
) -> Result<(), RenderError> {
    let b = bounds;
    let frame =
        vec![(b.min.x, b.min.y), (b.max.x, b.min.y), (b.max.x, b.max.y), (b.min.x, b.max.y), (b.min.x, b.min.y)];
    stroke_line(chart, &frame, BLACK.stroke_width(2), false)?;
    for o in obstacles {
        if let Some(mut poly) = finite_polygon(&o.inflated) {
            poly.push(poly[0]);
            let alpha = if o.known { 0.45 } else { 0.2 };
            stroke_line(chart, &poly, colour::OBSTACLE.mix(alpha).stroke_width(1), false)?;
        }
    }
    for o in obstacles {
        if let Some(poly) = finite_polygon(&o.outline) {
            let fill = if o.known { 0.85 } else { 0.12 };
            fill_polygon(chart, &poly, colour::OBSTACLE.mix(fill).filled())?;
            let mut closed = poly;
            closed.push(closed[0]);
            if o.known {
                stroke_line(chart, &closed, colour::OBSTACLE.stroke_width(1), false)?;
            } else {
                stroke_line(chart, &closed, colour::OBSTACLE.mix(0.7).stroke_width(1), true)?;
            }
        }
    }
    Ok(())
}

/// Draws the path versions planned by `t_s`, thin and faint (the followed reference is drawn
/// on top by the caller).
pub(crate) fn draw_path_versions<DB: DrawingBackend<ErrorType: 'static>>(
    chart: &mut Chart<'_, DB>,
    scene: &Scene,
    t_s: f64,
) -> Result<usize, RenderError> {
    let mut n = 0;
    for v in scene.versions_by(t_s) {
        draw_polyline(chart, &v.path, colour::VERSION.mix(0.45).stroke_width(1), false)?;
        n += 1;
    }
    Ok(n)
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
            fill_polygon(chart, &disc, colour::GOAL.mix(0.25).filled())?;
            stroke_line(chart, &disc, colour::GOAL.stroke_width(2), false)?;
        }
        let g = visible(chart, std::iter::once(&Vec2::new(g.0, g.1)));
        let s = chart
            .draw_series(g.into_iter().map(|g| Cross::new(g, 6, colour::GOAL.stroke_width(2))))
            .map_err(RenderError::draw)?;
        if legend {
            s.label("goal").legend(|(x, y)| Circle::new((x + 10, y), 5, colour::GOAL.stroke_width(2)));
        }
    }
    if pt(&scene.start).is_some() {
        let s = visible(chart, std::iter::once(&scene.start));
        let series = chart
            .draw_series(s.into_iter().map(|s| TriangleMarker::new(s, 8, colour::START.filled())))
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

/// The rest length of each spring of [`ladder_edges`] (same order), from the rest lengths
/// `(rung W, rail ℓ, diagonal)`.
pub(crate) fn ladder_rest_lengths(leader_count: usize, rest: (f64, f64, f64)) -> Vec<f64> {
    let rows = leader_count / 2;
    let mut out = vec![rest.0; rows];
    for _ in herd_core::ladder_meshes(leader_count) {
        out.extend([rest.1, rest.1, rest.2, rest.2]);
    }
    out
}

/// The colour of a spring at relative strain `|ε| / e*`: the mesh colour at 0, orange at ½,
/// red at 1 (the Lemma's bound), dark magenta beyond. The replay uses the same ramp.
pub(crate) fn strain_colour(ratio: f64) -> RGBColor {
    let lerp = |a: RGBColor, b: RGBColor, t: f64| {
        let m = |x: u8, y: u8| (f64::from(x) + (f64::from(y) - f64::from(x)) * t).round() as u8;
        RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
    };
    let orange = RGBColor(235, 150, 0);
    let red = RGBColor(215, 25, 28);
    match ratio {
        r if !r.is_finite() || r >= 1.0 => RGBColor(140, 0, 110),
        r if r >= 0.5 => lerp(orange, red, 2.0 * (r - 0.5)),
        r => lerp(colour::MESH, orange, 2.0 * r.max(0.0)),
    }
}

/// How springs are coloured: one colour, or by strain (e* and each edge's rest length).
#[derive(Clone, Debug)]
pub(crate) enum SpringStyle {
    /// The mesh colour.
    Plain,
    /// By `|ε| / e*`, with the rest length of each edge.
    Strain { bound: f64, rest: Vec<f64> },
}

impl SpringStyle {
    /// By strain when the recording has e* and a valid virtual size, else plain.
    pub(crate) fn of(rec: &crate::RunRecording) -> Self {
        match (rec.strain_bound, rec.rest_lengths()) {
            (Some(bound), Some(rest)) => Self::Strain { bound, rest: ladder_rest_lengths(rec.leader_count, rest) },
            _ => Self::Plain,
        }
    }
}

/// Draws the leader mesh (springs as thin lines, coloured by `springs`), leaders as blue
/// circles, the followers (dots) and the reference point of one frame, clipped to the chart.
pub(crate) fn draw_swarm<DB: DrawingBackend<ErrorType: 'static>>(
    chart: &mut Chart<'_, DB>,
    frame: &Frame,
    edges: &[(usize, usize)],
    springs: &SpringStyle,
    (leader_px, follower_px): (i32, i32),
) -> Result<(), RenderError> {
    let followers = visible(chart, &frame.followers);
    chart
        .draw_series(followers.into_iter().map(|p| Circle::new(p, follower_px, colour::FOLLOWER.filled())))
        .map_err(RenderError::draw)?;
    for (e, &(a, b)) in edges.iter().enumerate() {
        let (Some(pa), Some(pb)) = (frame.leaders.get(a), frame.leaders.get(b)) else { continue };
        let (Some(qa), Some(qb)) = (pt(pa), pt(pb)) else { continue };
        let c = match springs {
            SpringStyle::Plain => colour::MESH.mix(0.8),
            SpringStyle::Strain { bound, rest } => {
                let l0 = rest.get(e).copied().unwrap_or(f64::NAN);
                strain_colour(((pa - pb).norm() - l0).abs() / l0 / bound).mix(0.9)
            }
        };
        stroke_line(chart, &[qa, qb], c.stroke_width(1), false)?;
    }
    let leaders = visible(chart, &frame.leaders);
    chart
        .draw_series(leaders.iter().map(|&p| Circle::new(p, leader_px, colour::LEADER.filled())))
        .map_err(RenderError::draw)?;
    chart
        .draw_series(leaders.iter().map(|&p| Circle::new(p, leader_px, BLACK.stroke_width(1))))
        .map_err(RenderError::draw)?;
    if let Some(r) = frame.reference_point.as_ref() {
        let r = visible(chart, std::iter::once(r));
        chart.draw_series(r.into_iter().map(|r| Cross::new(r, 5, BLACK.stroke_width(2)))).map_err(RenderError::draw)?;
    }
    Ok(())
}

/// The mark of one legend entry.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Swatch {
    /// A line of this colour and width, dashed or not.
    Line(RGBColor, u32, bool),
    /// A filled dot of this radius.
    Dot(RGBColor, i32),
    /// A filled square.
    Patch(RGBColor),
    /// A faded square with a dashed outline (an obstacle not yet sensed).
    DashedPatch(RGBColor),
    /// A cross.
    Cross(RGBColor),
}

/// Draws a legend as one row of entries centred in `area` (outside every chart's data).
pub(crate) fn draw_legend_strip<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Swatch, String)],
) -> Result<(), RenderError> {
    let font = TextStyle::from((FONT, 15).into_font());
    let widths: Vec<i32> = entries
        .iter()
        .map(|(_, label)| area.estimate_text_size(label, &font).map_or(8 * label.len() as i32, |(w, _)| w as i32))
        .collect();
    let total: i32 = widths.iter().map(|w| w + 28 + 22).sum();
    let (w, h) = area.dim_in_pixel();
    let mut x = ((w as i32 - total) / 2).max(4);
    let y = h as i32 / 2;
    for ((swatch, label), tw) in entries.iter().zip(widths) {
        let d = match *swatch {
            Swatch::Line(c, width, false) => {
                area.draw(&PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(width)))
            }
            Swatch::Line(c, width, true) => {
                let s = c.stroke_width(width);
                area.draw(&PathElement::new(vec![(x, y), (x + 8, y)], s))
                    .and_then(|_| area.draw(&PathElement::new(vec![(x + 14, y), (x + 22, y)], s)))
            }
            Swatch::Dot(c, r) => area.draw(&Circle::new((x + 11, y), r, c.filled())),
            Swatch::Patch(c) => area.draw(&Rectangle::new([(x + 3, y - 7), (x + 19, y + 7)], c.mix(0.85).filled())),
            Swatch::DashedPatch(c) => {
                area.draw(&Rectangle::new([(x + 3, y - 7), (x + 19, y + 7)], c.mix(0.12).filled())).and_then(|_| {
                    area.draw(&Rectangle::new([(x + 3, y - 7), (x + 19, y + 7)], c.mix(0.7).stroke_width(1)))
                })
            }
            Swatch::Cross(c) => area.draw(&Cross::new((x + 11, y), 5, c.stroke_width(2))),
        };
        d.map_err(RenderError::draw)?;
        let style = font.clone().pos(text_anchor::Pos::new(text_anchor::HPos::Left, text_anchor::VPos::Center));
        area.draw(&Text::new(label.clone(), (x + 28, y), style)).map_err(RenderError::draw)?;
        x += tw + 28 + 22;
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
    fn log_ticks_label_one_two_five_per_decade() {
        assert_eq!(log_tick(0.01), "0.01");
        assert_eq!(log_tick(0.2), "0.2");
        assert_eq!(log_tick(5.0), "5");
        assert_eq!(log_tick(1000.0), "1000");
        assert_eq!(log_tick(2e-5), "2e-5");
        assert_eq!(log_tick(0.3), "");
        assert_eq!(log_tick(0.0), "");
    }

    #[test]
    fn clipping_keeps_what_the_view_shows() {
        let r = (0.0, 10.0, 0.0, 10.0);
        // A line leaving and re-entering the view gives two runs ending on the border.
        let runs = clip_polyline(&[(5.0, 5.0), (15.0, 5.0), (15.0, 8.0), (5.0, 8.0)], r);
        assert_eq!(runs, vec![vec![(5.0, 5.0), (10.0, 5.0)], vec![(10.0, 8.0), (5.0, 8.0)]]);
        assert!(clip_polyline(&[(11.0, 0.0), (12.0, 5.0)], r).is_empty());
        // A non-convex U crossing the right border keeps its notch.
        let u = [(6.0, 2.0), (7.0, 2.0), (7.0, 6.0), (9.0, 6.0), (9.0, 2.0), (12.0, 2.0), (12.0, 8.0), (6.0, 8.0)];
        let c = clip_polygon(&u, r);
        assert!(c.contains(&(10.0, 2.0)) && c.contains(&(10.0, 8.0)) && c.contains(&(7.0, 6.0)));
        assert!((shoelace(&c) - (24.0 - 8.0)).abs() < 1e-12, "area {}", shoelace(&c));
        assert!(clip_polygon(&[(20.0, 20.0), (21.0, 20.0), (21.0, 21.0)], r).len() < 3);
    }

    fn shoelace(p: &[(f64, f64)]) -> f64 {
        (0..p.len()).map(|i| p[i].0 * p[(i + 1) % p.len()].1 - p[(i + 1) % p.len()].0 * p[i].1).sum::<f64>() / 2.0
    }

    #[test]
    fn non_convex_obstacles_are_filled_as_they_are_in_png() {
        ensure_font().unwrap();
        let (w, h) = (300u32, 300u32);
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        let u: Vec<Vec2> =
            [(1.0, 1.0), (3.0, 1.0), (3.0, 7.0), (7.0, 7.0), (7.0, 1.0), (9.0, 1.0), (9.0, 9.0), (1.0, 9.0)]
                .iter()
                .map(|&(x, y)| Vec2::new(x, y))
                .collect();
        let obstacle = ObstacleAt { outline: u, inflated: vec![], known: true };
        let probe = {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            let mut chart = plain_chart(&root, (0.0, 10.0), (0.0, 10.0), "x", "y").unwrap();
            let bounds = Aabb2::new(Vec2::new(0.0, 0.0), Vec2::new(10.0, 10.0));
            draw_world(&mut chart, bounds, &[obstacle]).unwrap();
            let px = |x: f64, y: f64| chart.backend_coord(&(x, y));
            let probe = [px(5.0, 4.0), px(2.0, 4.0), px(5.0, 8.0)];
            root.present().unwrap();
            probe
        };
        let red = |(x, y): (i32, i32)| {
            let i = 3 * (y as usize * w as usize + x as usize);
            rgb[i] > 180 && rgb[i + 1] < 120 && rgb[i + 2] < 120
        };
        assert!(!red(probe[0]), "the notch of the U is not filled");
        assert!(red(probe[1]) && red(probe[2]), "the arms and the bar are filled");
    }

    #[test]
    fn strain_colours_run_from_the_mesh_colour_to_red_at_the_bound() {
        assert_eq!(strain_colour(0.0), colour::MESH);
        assert_eq!(strain_colour(1.0 - 1e-12), RGBColor(215, 25, 28));
        assert_eq!(strain_colour(1.5), strain_colour(f64::NAN));
        let e = ladder_edges(10);
        assert_eq!(ladder_rest_lengths(10, (1.0, 2.0, 3.0)).len(), e.len());
        // Rungs first, then per mesh two rails and two diagonals.
        assert_eq!(ladder_rest_lengths(6, (1.0, 2.0, 3.0)), [1.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 2.0, 2.0, 3.0, 3.0]);
    }

    #[test]
    fn nan_breaks_a_polyline() {
        let p = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(f64::NAN, 0.0), Vec2::new(2.0, 0.0)];
        let runs = finite_runs(&p);
        assert_eq!(runs, vec![vec![(0.0, 0.0), (1.0, 0.0)]]);
    }
}
