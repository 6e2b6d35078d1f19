//! The static figures: the planned path, the paper's Fig. 3 (four snapshots), Fig. 4
//! (tracking and coverage errors) and Fig. 2(iii) (the virtual rectangle).

use herd_core::{Aabb2, Vec2};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::RenderError;
use crate::model::{MetricsSample, RunRecording, Scene};
use crate::plot::{
    FONT, Figure, SpringStyle, Swatch, colour, draw_legend, draw_legend_strip, draw_path_versions, draw_polyline,
    draw_start_goal, draw_swarm, draw_world, equal_aspect_chart, finite_polygon, ladder_edges, log_chart, plain_chart,
    pt, strain_colour, to_png, to_svg,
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
        draw_world(&mut chart, self.scene.bounds, &self.scene.static_obstacles())?;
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
/// covered the body evenly, between 1 and 4 pixels (10 followers get big dots, 2 000 small).
fn follower_radius_px(rec: &RunRecording, px_per_m: f64) -> i32 {
    let (l, w) = rec.virtual_size;
    let area_px = (l * w).abs() * px_per_m * px_per_m;
    let spacing_px = (area_px / rec.follower_count.max(1) as f64).sqrt();
    if spacing_px.is_finite() { (0.3 * spacing_px).round().clamp(1.0, 4.0) as i32 } else { 2 }
}

/// Leader disc radius: a tenth of the rest spacing on screen, between 3 and 7 pixels.
fn leader_radius_px(rec: &RunRecording, px_per_m: f64) -> i32 {
    let ell = rec.rest_lengths().map_or(1.0, |r| r.1);
    let r = 0.1 * ell * px_per_m;
    if r.is_finite() { r.round().clamp(3.0, 7.0) as i32 } else { 4 }
}

/// The smallest box holding the finite points (`None` without any).
fn bbox<'p>(points: impl IntoIterator<Item = &'p Vec2>) -> Option<Aabb2> {
    let mut it = points.into_iter().filter(|p| p.x.is_finite() && p.y.is_finite());
    let first = *it.next()?;
    let (lo, hi) = it.fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    Some(Aabb2::new(lo, hi))
}

fn union(a: Aabb2, b: Aabb2) -> Aabb2 {
    Aabb2::new(a.min.inf(&b.min), a.max.sup(&b.max))
}

fn intersection(a: Aabb2, b: Aabb2) -> Option<Aabb2> {
    let (lo, hi) = (a.min.sup(&b.min), a.max.inf(&b.max));
    (lo.x <= hi.x && lo.y <= hi.y).then(|| Aabb2::new(lo, hi))
}

/// The view of a snapshot panel: the swarm of frame `fi` with a margin, grown to show the
/// parts of the obstacles near it, kept inside the scene's view.
fn swarm_view(rec: &RunRecording, fi: usize) -> Aabb2 {
    let whole = scene_view(&rec.scene);
    let f = &rec.frames[fi];
    let Some(swarm) = bbox(f.leaders.iter().chain(&f.followers)) else { return whole };
    let e = swarm.extents();
    let ell = rec.rest_lengths().map_or(1.0, |r| r.1);
    let margin = 0.2 * e.x.max(e.y) + ell;
    let mut view = swarm.loosened(margin);
    let near = swarm.loosened(2.0 * margin);
    for o in rec.obstacles_at(f.t_s) {
        if let Some(part) = bbox(&o.outline).and_then(|ob| intersection(ob, near)) {
            view = union(view, part);
        }
    }
    intersection(view, whole).filter(|v| v.extents().x > 0.0 && v.extents().y > 0.0).unwrap_or(whole)
}

/// Height of the legend strip under a figure, pixels.
const LEGEND_PX: u32 = 44;
/// Snapshot panel size, pixels.
const PANEL_PX: (u32, u32) = (800, 460);

struct SnapshotsFigure<'a> {
    rec: &'a RunRecording,
    frames: Vec<usize>,
    views: Vec<Aabb2>,
    cols: usize,
    overview_h: u32,
    size: (u32, u32),
}

impl<'a> SnapshotsFigure<'a> {
    fn new(rec: &'a RunRecording) -> Result<Self, RenderError> {
        let frames = rec.snapshot_frames()?;
        let views = frames.iter().map(|&fi| swarm_view(rec, fi)).collect();
        let cols = if frames.len() == 1 { 1 } else { 2 };
        let rows = frames.len().div_ceil(cols) as u32;
        let overview_h = height_for(scene_view(&rec.scene), WIDE_PX, 80, 260, 640);
        let size = (WIDE_PX, 40 + overview_h + PANEL_PX.1 * rows + LEGEND_PX);
        Ok(Self { rec, frames, views, cols, overview_h, size })
    }

    /// The legend entries of the figure (drawn once, under the panels).
    fn legend(&self) -> Vec<(Swatch, String)> {
        let rec = self.rec;
        let mut v = vec![
            (Swatch::Patch(colour::OBSTACLE), "obstacle".to_owned()),
            (Swatch::Line(BLACK, 1, true), "reference path".to_owned()),
            (Swatch::Line(colour::HEAD, 2, false), "head c_x".to_owned()),
            match rec.strain_bound {
                Some(_) => (Swatch::Line(strain_colour(1.0), 1, false), "springs, by |ε|/e* (red: e*)".to_owned()),
                None => (Swatch::Line(colour::MESH, 1, false), "springs".to_owned()),
            },
            (Swatch::Dot(colour::LEADER, 5), "leaders".to_owned()),
        ];
        if rec.follower_count > 0 {
            v.push((Swatch::Dot(colour::FOLLOWER, 3), "followers".to_owned()));
        }
        v.push((Swatch::Cross(BLACK), "Γ(t)".to_owned()));
        if !rec.scene.obstacle_discovered_s.is_empty() {
            v.push((Swatch::DashedPatch(colour::OBSTACLE), "not yet sensed".to_owned()));
        }
        if !rec.scene.path_versions.is_empty() {
            v.push((Swatch::Line(colour::VERSION, 1, false), "planned versions".to_owned()));
        }
        if !rec.obstacle_tracks.is_empty() {
            v.push((Swatch::Line(colour::OBSTACLE, 1, true), "obstacle track".to_owned()));
        }
        v
    }

    /// The overview: the whole world at the end, the head trajectory, the leader domain at
    /// each snapshot (numbered) and the moving obstacles' tracks.
    fn overview<DB: DrawingBackend<ErrorType: 'static>>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), RenderError> {
        let rec = self.rec;
        let last = rec.frames.len() - 1;
        let t_end = rec.frames[last].t_s;
        let area = area.titled("overview: the whole run", (FONT, 18)).map_err(RenderError::draw)?;
        let (mut chart, _) = equal_aspect_chart(&area, scene_view(&rec.scene), "x (m)", "y (m)")?;
        draw_world(&mut chart, rec.scene.bounds, &rec.obstacles_at(t_end))?;
        for track in &rec.obstacle_tracks {
            let Some(outline) = rec.scene.obstacles.get(track.obstacle) else { continue };
            let Some(c) = bbox(outline).map(|b| 0.5 * (b.min + b.max)) else { continue };
            let pts: Vec<Vec2> = track.offsets.iter().map(|(_, d)| c + d).collect();
            draw_polyline(&mut chart, &pts, colour::OBSTACLE.stroke_width(1), true)?;
        }
        draw_path_versions(&mut chart, &rec.scene, t_end)?;
        draw_polyline(&mut chart, &rec.scene.reference_path, BLACK.stroke_width(1), true)?;
        draw_start_goal(&mut chart, &rec.scene, false)?;
        draw_polyline(&mut chart, &rec.head_trajectory(last), colour::HEAD.stroke_width(2), false)?;
        for (k, &fi) in self.frames.iter().enumerate() {
            let f = &rec.frames[fi];
            let outline = domain_outline(&f.leaders);
            if let Some(mut poly) = finite_polygon(&outline) {
                poly.push(poly[0]);
                chart
                    .draw_series(std::iter::once(PathElement::new(poly, colour::LEADER.stroke_width(2))))
                    .map_err(RenderError::draw)?;
            }
            if let Some(h) = f.head().as_ref().and_then(pt) {
                chart
                    .draw_series(std::iter::once(Text::new(
                        PANEL_NAMES[k].to_owned(),
                        h,
                        TextStyle::from((FONT, 16).into_font()).pos(Pos::new(HPos::Left, VPos::Bottom)),
                    )))
                    .map_err(RenderError::draw)?;
            }
        }
        Ok(())
    }
}

/// Panel numbers.
const PANEL_NAMES: [&str; crate::model::MAX_SNAPSHOTS] =
    ["(i)", "(ii)", "(iii)", "(iv)", "(v)", "(vi)", "(vii)", "(viii)"];

/// The outline of the leader domain: the right rail head to tail, then the left rail back.
fn domain_outline(leaders: &[Vec2]) -> Vec<Vec2> {
    let right = leaders.iter().step_by(2);
    let left: Vec<Vec2> = leaders.iter().skip(1).step_by(2).copied().collect();
    right.copied().chain(left.into_iter().rev()).collect()
}

impl Figure for SnapshotsFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError> {
        let rec = self.rec;
        let times: Vec<String> = self.frames.iter().map(|&fi| format!("{:.2}", rec.frames[fi].t_s)).collect();
        let title = format!(
            "{}: {} leaders, {} followers (snapshots at t = {} s)",
            rec.name,
            rec.leader_count,
            rec.follower_count,
            times.join(", ")
        );
        let body = root.titled(&title, (FONT, 22)).map_err(RenderError::draw)?;
        let (overview, rest) = body.split_vertically(self.overview_h);
        let (grid, legend) = rest.split_vertically(rest.dim_in_pixel().1.saturating_sub(LEGEND_PX));
        self.overview(&overview)?;
        let rows = self.frames.len().div_ceil(self.cols);
        let panels = grid.split_evenly((rows, self.cols));
        let edges = ladder_edges(rec.leader_count);
        let springs = SpringStyle::of(rec);
        for (k, (panel, &fi)) in panels.iter().zip(self.frames.iter()).enumerate() {
            let frame = &rec.frames[fi];
            let label = format!("{} t = {:.2} s", PANEL_NAMES[k], frame.t_s);
            let panel = panel.titled(&label, (FONT, 18)).map_err(RenderError::draw)?;
            let (mut chart, px_per_m) = equal_aspect_chart(&panel, self.views[k], "x (m)", "y (m)")?;
            draw_world(&mut chart, rec.scene.bounds, &rec.obstacles_at(frame.t_s))?;
            draw_path_versions(&mut chart, &rec.scene, frame.t_s)?;
            draw_polyline(&mut chart, &rec.scene.reference_path, BLACK.stroke_width(1), true)?;
            draw_start_goal(&mut chart, &rec.scene, false)?;
            draw_polyline(&mut chart, &rec.head_trajectory(fi), colour::HEAD.stroke_width(2), false)?;
            let sizes = (leader_radius_px(rec, px_per_m), follower_radius_px(rec, px_per_m));
            draw_swarm(&mut chart, frame, &edges, &springs, sizes)?;
        }
        draw_legend_strip(&legend, &self.legend())
    }
}

/// The paper's Fig. 3 as SVG: one overview panel of the whole run (the world, the head
/// trajectory, the leader domain at each snapshot, moving obstacles' tracks), then one panel
/// per snapshot time framing the swarm and the obstacles near it: obstacles where they are then
/// (not yet sensed ones dashed and faded), the path versions planned by then (faint), the
/// dashed reference path, the head trajectory up to then, the leader mesh (rungs, rails, both
/// diagonals), leaders and followers. The legend is under the panels.
pub fn render_snapshots_svg(rec: &RunRecording) -> Result<String, RenderError> {
    to_svg(&SnapshotsFigure::new(rec)?)
}

/// [`render_snapshots_svg`] as PNG bytes.
pub fn render_snapshots_png(rec: &RunRecording) -> Result<Vec<u8>, RenderError> {
    to_png(&SnapshotsFigure::new(rec)?)
}

// ---------------------------------------------------------------------------------------
// errors.svg / .png and strain.svg / .png

/// `(t, value)` for the finite samples, split at non-finite values.
fn metric_runs(metrics: &[MetricsSample], value: impl Fn(&MetricsSample) -> f64) -> Vec<Vec<(f64, f64)>> {
    let pts: Vec<Vec2> = metrics.iter().map(|m| Vec2::new(m.t_s, value(m))).collect();
    crate::plot::finite_runs(&pts)
}

/// The time range of the metrics (a unit band around a single time).
fn metric_time_range(m: &[MetricsSample]) -> (f64, f64) {
    let t0 = m.first().map_or(0.0, |s| s.t_s);
    let t1 = m.last().map_or(1.0, |s| s.t_s);
    if t1 > t0 { (t0, t1) } else { (t0 - 0.5, t0 + 0.5) }
}

/// A linear value range from 0 (or below) to a little above the largest value.
fn linear_range(runs: &[Vec<(f64, f64)>], at_least: f64) -> (f64, f64) {
    let y_max = runs.iter().flatten().map(|p| p.1).fold(at_least, f64::max);
    let y_min = runs.iter().flatten().map(|p| p.1).fold(0.0_f64, f64::min);
    if y_max > y_min { (y_min, y_max + 0.08 * (y_max - y_min)) } else { (y_min, y_min + 1.0) }
}

/// A decade range for a log axis holding the positive values (one decade without any).
fn log_range(runs: &[Vec<(f64, f64)>]) -> (f64, f64) {
    let pos = runs.iter().flatten().map(|p| p.1).filter(|v| *v > 0.0);
    let (lo, hi) = pos.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.1, 1.0);
    }
    let lo = 10f64.powf(lo.log10().floor());
    let hi = 10f64.powf(hi.log10().ceil()).max(lo * 10.0);
    (lo, hi)
}

/// Draws "no finite samples" in the middle of a chart.
fn no_samples<DB: DrawingBackend<ErrorType: 'static>, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    at: (X::ValueType, Y::ValueType),
) -> Result<(), RenderError>
where
    X: Ranged,
    Y: Ranged,
    X::ValueType: Clone + 'static,
    Y::ValueType: Clone + 'static,
{
    chart
        .draw_series(std::iter::once(Text::new("no finite samples", at, (FONT, 18).into_font())))
        .map_err(RenderError::draw)?;
    Ok(())
}

struct ErrorsFigure<'a> {
    rec: &'a RunRecording,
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
        let t_range = metric_time_range(m);
        // E_Γ, linear, metres.
        let panel = panels[0].titled("E_Γ: distance of the head c_x to the reference path", (FONT, 17));
        let panel = panel.map_err(RenderError::draw)?;
        let runs = metric_runs(m, |s| s.tracking_error_m);
        let y = linear_range(&runs, 0.0);
        let mut chart = plain_chart(&panel, t_range, y, "t (s)", "E_Γ (m)")?;
        if runs.is_empty() {
            no_samples(&mut chart, ((t_range.0 + t_range.1) / 2.0, (y.0 + y.1) / 2.0))?;
        }
        for run in runs {
            chart.draw_series(LineSeries::new(run, colour::HEAD.stroke_width(2))).map_err(RenderError::draw)?;
        }
        // E_c, log axis: zero and negative samples break the curve.
        let caption = "E_c = Σ‖C̃_i − p̃_i‖ in the virtual rectangle (log axis)";
        let panel = panels[1].titled(caption, (FONT, 17)).map_err(RenderError::draw)?;
        let runs = metric_runs(m, |s| if s.coverage_error > 0.0 { s.coverage_error } else { f64::NAN });
        let y = log_range(&runs);
        let mut chart = log_chart(&panel, t_range, y, "t (s)", "E_c (virtual m)")?;
        if runs.is_empty() {
            no_samples(&mut chart, ((t_range.0 + t_range.1) / 2.0, (y.0 * y.1).sqrt()))?;
        }
        for run in runs {
            chart.draw_series(LineSeries::new(run, colour::COVERAGE.stroke_width(2))).map_err(RenderError::draw)?;
        }
        Ok(())
    }
}

/// The paper's Fig. 4 as SVG: E_Γ (m) over time (top, linear) and E_c over time (bottom, on
/// a log axis). Non-finite (and for E_c non-positive) samples break the curves; an empty
/// series gives a labelled empty panel. Each panel's caption says what it shows.
pub fn render_errors_svg(rec: &RunRecording) -> Result<String, RenderError> {
    validate_metrics(rec)?;
    to_svg(&ErrorsFigure { rec })
}

/// [`render_errors_svg`] as PNG bytes.
pub fn render_errors_png(rec: &RunRecording) -> Result<Vec<u8>, RenderError> {
    validate_metrics(rec)?;
    to_png(&ErrorsFigure { rec })
}

struct StrainFigure<'a> {
    rec: &'a RunRecording,
}

impl Figure for StrainFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 500)
    }

    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError> {
        let rec = self.rec;
        let m = &rec.metrics;
        let caption = match rec.strain_bound {
            Some(e) => format!("{}: largest spring strain max |ε| and the Lemma's bound e* = {e:.4}", rec.name),
            None => format!("{}: largest spring strain max |ε|", rec.name),
        };
        let body = root.titled(&caption, (FONT, 22)).map_err(RenderError::draw)?;
        let t_range = metric_time_range(m);
        let runs = metric_runs(m, |s| s.max_strain);
        let y = linear_range(&runs, 1.1 * rec.strain_bound.unwrap_or(0.0));
        let mut chart = plain_chart(&body, t_range, y, "t (s)", "max |ε| (strain, –)")?;
        if runs.is_empty() {
            no_samples(&mut chart, ((t_range.0 + t_range.1) / 2.0, (y.0 + y.1) / 2.0))?;
        }
        for run in runs {
            chart.draw_series(LineSeries::new(run, colour::STRAIN.stroke_width(2))).map_err(RenderError::draw)?;
        }
        if let Some(e) = rec.strain_bound {
            chart
                .draw_series(DashedLineSeries::new(vec![(t_range.0, e), (t_range.1, e)], 10, 6, RED.stroke_width(2)))
                .map_err(RenderError::draw)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    "e* (MATH §3)",
                    (t_range.0, e),
                    TextStyle::from((FONT, 15).into_font()).color(&RED).pos(Pos::new(HPos::Left, VPos::Bottom)),
                )))
                .map_err(RenderError::draw)?;
        }
        Ok(())
    }
}

/// `strain.svg`: the largest relative spring strain max |ε| over time, with the Lemma's
/// bound e* as a dashed red line when [`RunRecording::strain_bound`] is given.
pub fn render_strain_svg(rec: &RunRecording) -> Result<String, RenderError> {
    validate_metrics(rec)?;
    rec.validate()?;
    to_svg(&StrainFigure { rec })
}

/// [`render_strain_svg`] as PNG bytes.
pub fn render_strain_png(rec: &RunRecording) -> Result<Vec<u8>, RenderError> {
    validate_metrics(rec)?;
    rec.validate()?;
    to_png(&StrainFigure { rec })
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
