//! `sweep.svg`: the metrics of a batch that vary, against the first swept key.
//!
//! One panel per metric that varies across the batch (metrics with one value everywhere are
//! listed under the panels instead): the x axis is the first key's values (a numeric axis
//! when every value is a number, otherwise one slot per category in the batch's order, e.g.
//! the base and each `[[cases]]` variant); each line is one combination of the other swept
//! keys, in the Okabe–Ito colour-blind-safe palette, named in the legend under the panels;
//! each point is the mean over the runs sharing those values (the seeds), with a bar from the
//! smallest to the largest value. Non-finite and missing values are left out. The same input
//! gives byte-identical SVG.

use std::collections::BTreeMap;

use plotters::coord::Shift;
use plotters::prelude::*;

use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::plot::{FONT, Figure, Swatch, draw_legend_strip, to_png, to_svg};
use crate::{RenderError, SweepDataError};

/// One swept key: its values in batch order.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepAxis {
    /// Dotted scenario key, e.g. `leaders.stiffness`.
    pub name: String,
    /// The value labels, one per distinct value, in batch order.
    pub labels: Vec<String>,
    /// The values as numbers, when every value is a number (same length as `labels`).
    pub numeric: Option<Vec<f64>>,
}

/// One run: the level (index into each axis' `labels`) of every key and its metric values.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPoint {
    /// One level per axis.
    pub levels: Vec<usize>,
    /// One value per metric (`None`: the run has no such value).
    pub values: Vec<Option<f64>>,
}

/// One run of a `[[cases]]` entry in a batch that also sweeps keys: it has no place on the
/// swept axes, so each case is drawn as a dashed horizontal line at its mean over seeds.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepCase {
    /// `case 1`, `case 2`, … (runs with the same label are averaged).
    pub label: String,
    /// One value per metric.
    pub values: Vec<Option<f64>>,
}

/// One line of a panel: the other keys' levels, and `(level, mean, min, max)` per point.
type Series = (Vec<usize>, Vec<(usize, f64, f64, f64)>);

/// The data of `sweep.svg`.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPlot {
    /// Figure title (the batch name).
    pub title: String,
    /// The swept keys (panel columns).
    pub axes: Vec<SweepAxis>,
    /// Metric names (panel rows).
    pub metrics: Vec<String>,
    /// The runs.
    pub points: Vec<SweepPoint>,
    /// The `[[cases]]` runs when keys are swept too (empty otherwise: without swept keys the
    /// cases are the categories of a `variant` axis).
    pub cases: Vec<SweepCase>,
}

impl SweepPlot {
    /// Checks that every point and axis has the declared shape.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |e: SweepDataError| Err(RenderError::SweepData(e));
        if self.axes.is_empty() || self.metrics.is_empty() {
            return bad(SweepDataError::Empty { keys: self.axes.len(), metrics: self.metrics.len() });
        }
        for a in &self.axes {
            if a.labels.is_empty() {
                return bad(SweepDataError::NoValues { key: a.name.clone() });
            }
            if a.numeric.as_ref().is_some_and(|n| n.len() != a.labels.len() || n.iter().any(|x| !x.is_finite())) {
                return bad(SweepDataError::BadNumeric { key: a.name.clone() });
            }
        }
        for (i, p) in self.points.iter().enumerate() {
            if p.levels.len() != self.axes.len() || p.values.len() != self.metrics.len() {
                return bad(SweepDataError::PointShape {
                    point: i,
                    levels: p.levels.len(),
                    values: p.values.len(),
                    keys: self.axes.len(),
                    metrics: self.metrics.len(),
                });
            }
            if let Some((k, &l)) = p.levels.iter().enumerate().find(|(k, l)| **l >= self.axes[*k].labels.len()) {
                return bad(SweepDataError::LevelOutOfRange { point: i, level: l, key: self.axes[k].name.clone() });
            }
        }
        Ok(())
    }

    /// Per case label (in first-seen order), the mean of metric `m` over its runs (finite
    /// values only; `None` without any).
    fn case_means(&self, m: usize) -> Vec<(String, Option<f64>)> {
        let mut out: Vec<(String, Vec<f64>)> = Vec::new();
        for c in &self.cases {
            let at = match out.iter().position(|(l, _)| *l == c.label) {
                Some(i) => i,
                None => {
                    out.push((c.label.clone(), Vec::new()));
                    out.len() - 1
                }
            };
            if let Some(v) = c.values.get(m).copied().flatten().filter(|v| v.is_finite()) {
                out[at].1.push(v);
            }
        }
        out.into_iter()
            .map(|(l, vs)| {
                let mean = (!vs.is_empty()).then(|| vs.iter().sum::<f64>() / vs.len() as f64);
                (l, mean)
            })
            .collect()
    }

    /// The series of panel (metric `m`, key `k`): for each combination of the other keys'
    /// levels (sorted), the points `(level of k, mean, min, max)` sorted by level.
    fn series(&self, m: usize, k: usize) -> Vec<Series> {
        let mut groups: BTreeMap<Vec<usize>, BTreeMap<usize, Vec<f64>>> = BTreeMap::new();
        for p in &self.points {
            let Some(v) = p.values[m].filter(|v| v.is_finite()) else { continue };
            let others: Vec<usize> = p.levels.iter().enumerate().filter(|(j, _)| *j != k).map(|(_, l)| *l).collect();
            groups.entry(others).or_default().entry(p.levels[k]).or_default().push(v);
        }
        groups
            .into_iter()
            .map(|(others, by_level)| {
                let pts = by_level
                    .into_iter()
                    .map(|(level, vs)| {
                        let mean = vs.iter().sum::<f64>() / vs.len() as f64;
                        let lo = vs.iter().copied().fold(f64::INFINITY, f64::min);
                        let hi = vs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                        (level, mean, lo, hi)
                    })
                    .collect();
                (others, pts)
            })
            .collect()
    }
}

/// Panel width and height, pixels.
const PANEL_PX: (u32, u32) = (600, 300);
/// Height of one legend row, pixels.
const LEGEND_ROW_PX: u32 = 26;
/// Width of one legend entry, pixels.
const LEGEND_ENTRY_PX: u32 = 300;

/// The Okabe–Ito palette (colour-blind safe), in the order lines use it (yellow last: it is
/// faint on white).
pub const OKABE_ITO: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

impl SweepPlot {
    /// The metrics whose finite values differ somewhere in the batch, and those with one value
    /// everywhere (index, value); metrics without any finite value are in neither.
    pub fn varying_metrics(&self) -> (Vec<usize>, Vec<(usize, f64)>) {
        let (mut varying, mut constant) = (Vec::new(), Vec::new());
        for m in 0..self.metrics.len() {
            let cases = self.cases.iter().filter_map(|c| c.values.get(m).copied().flatten());
            let mut vals = self.points.iter().filter_map(|p| p.values[m]).chain(cases).filter(|v| v.is_finite());
            let Some(first) = vals.next() else { continue };
            let tol = 1e-12 * first.abs().max(1e-300);
            if vals.any(|v| (v - first).abs() > tol) {
                varying.push(m);
            } else {
                constant.push((m, first));
            }
        }
        (varying, constant)
    }
}

struct SweepFigure<'a> {
    plot: &'a SweepPlot,
    varying: Vec<usize>,
    constant: Vec<(usize, f64)>,
    cols: usize,
    legend: Vec<(Swatch, String)>,
}

impl<'a> SweepFigure<'a> {
    fn new(plot: &'a SweepPlot) -> Self {
        let (varying, constant) = plot.varying_metrics();
        let cols = if varying.len() > 1 { 2 } else { 1 };
        // The lines are the same in every panel: the combinations of the other keys.
        let lines = varying.first().map(|&m| plot.series(m, 0)).unwrap_or_default();
        let mut legend: Vec<(Swatch, String)> = if lines.len() > 1 {
            lines
                .iter()
                .enumerate()
                .map(|(s, (others, _))| (Swatch::Line(line_colour(s), 2, false), plot.others_label(others)))
                .collect()
        } else {
            vec![(Swatch::Line(line_colour(0), 2, false), "mean over seeds".to_owned())]
        };
        legend.push((Swatch::Line(BLACK, 1, false), "bars: min to max over seeds".to_owned()));
        let first = lines.len().max(1);
        for (c, (label, _)) in varying.first().map(|&m| plot.case_means(m)).unwrap_or_default().into_iter().enumerate()
        {
            legend.push((Swatch::Line(line_colour(first + c), 2, true), format!("{label} (mean over seeds)")));
        }
        Self { plot, varying, constant, cols, legend }
    }

    fn legend_rows(&self) -> u32 {
        let per_row = ((self.size().0 / LEGEND_ENTRY_PX) as usize).max(1);
        self.legend.len().div_ceil(per_row) as u32 + u32::from(!self.constant.is_empty())
    }

    fn panel<DB: DrawingBackend<ErrorType: 'static>>(
        &self,
        area: &DrawingArea<DB, Shift>,
        m: usize,
    ) -> Result<(), RenderError> {
        let plot = self.plot;
        let k = 0;
        let axis = &plot.axes[k];
        let series = plot.series(m, k);
        let x_of = |level: usize| axis.numeric.as_ref().map_or(level as f64, |n| n[level]);
        let (x0, x1) = match &axis.numeric {
            Some(n) => {
                let lo = n.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = n.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                padded(lo, hi)
            }
            None => (-0.5, axis.labels.len() as f64 - 0.5),
        };
        let (mut y_lo, mut y_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, pts) in &series {
            for &(_, _, lo, hi) in pts {
                y_lo = y_lo.min(lo);
                y_hi = y_hi.max(hi);
            }
        }
        let cases = plot.case_means(m);
        for y in cases.iter().filter_map(|(_, y)| *y) {
            y_lo = y_lo.min(y);
            y_hi = y_hi.max(y);
        }
        let (y0, y1) = padded(y_lo, y_hi);
        let area = area.titled(&plot.metrics[m], (FONT, 17)).map_err(RenderError::draw)?;
        let mut chart = ChartBuilder::on(&area)
            .margin(10)
            .margin_right(18)
            .x_label_area_size(42)
            .y_label_area_size(72)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(RenderError::draw)?;
        let category = |x: &f64| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < axis.labels.len() {
                axis.labels[i as usize].clone()
            } else {
                String::new()
            }
        };
        let y_tick = |y: &f64| tick(*y, y1 - y0);
        let x_tick = |x: &f64| tick(*x, x1 - x0);
        let mut mesh = chart.configure_mesh();
        mesh.bold_line_style(BLACK.mix(0.10))
            .light_line_style(TRANSPARENT)
            .x_desc(axis.name.as_str())
            .y_desc(plot.metrics[m].as_str())
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .y_labels(5)
            .y_label_formatter(&y_tick);
        if axis.numeric.is_some() {
            mesh.x_labels(6).x_label_formatter(&x_tick);
        } else {
            mesh.x_labels(axis.labels.len()).x_label_formatter(&category);
        }
        mesh.draw().map_err(RenderError::draw)?;
        // Spread the series a little along x so their bars do not hide each other.
        let spread = if axis.numeric.is_some() { 0.01 * (x1 - x0) } else { 0.08 };
        let centre = 0.5 * (series.len() as f64 - 1.0);
        for (s, (_, pts)) in series.iter().enumerate() {
            let colour = line_colour(s);
            let dx = (s as f64 - centre) * spread;
            let line: Vec<(f64, f64)> = pts.iter().map(|&(l, mean, _, _)| (x_of(l) + dx, mean)).collect();
            chart.draw_series(LineSeries::new(line.clone(), colour.stroke_width(2))).map_err(RenderError::draw)?;
            // Min–max bars with short caps (drawn as paths: plotters' ErrorBar is a feature
            // the workspace does not enable).
            let cap = 0.006 * (x1 - x0);
            let bars = pts.iter().flat_map(|&(l, _, lo, hi)| {
                let x = x_of(l) + dx;
                [vec![(x, lo), (x, hi)], vec![(x - cap, lo), (x + cap, lo)], vec![(x - cap, hi), (x + cap, hi)]]
            });
            chart.draw_series(bars.map(|b| PathElement::new(b, colour.stroke_width(1)))).map_err(RenderError::draw)?;
            chart
                .draw_series(line.into_iter().map(|p| Circle::new(p, 4, colour.filled())))
                .map_err(RenderError::draw)?;
        }
        // The cases: dashed horizontal lines (colours after the series').
        let first = series.len().max(1);
        for (c, (_, y)) in cases.iter().enumerate() {
            let Some(y) = *y else { continue };
            let colour = line_colour(first + c);
            let dash = (x1 - x0) / 60.0;
            let pieces = (0..30).map(|i| {
                let a = x0 + 2.0 * i as f64 * dash;
                PathElement::new(vec![(a, y), ((a + dash).min(x1), y)], colour.stroke_width(2))
            });
            chart.draw_series(pieces).map_err(RenderError::draw)?;
        }
        Ok(())
    }
}

/// A range that shows `lo..hi` with a margin (a single value gets a band around it).
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let scale = hi.abs().max(lo.abs());
    let pad = if span > 1e-9 * scale && span > 0.0 {
        0.08 * span
    } else if scale > 0.0 {
        0.1 * scale
    } else {
        1.0
    };
    (lo - pad, hi + pad)
}

/// A tick label with as many decimals as a range of `span` needs (no `-0`).
fn tick(x: f64, span: f64) -> String {
    let decimals = if span > 0.0 { (1.0 - span.log10().floor()).clamp(0.0, 8.0) as usize } else { 3 };
    let s = format!("{x:.decimals$}");
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        s.trim_start_matches('-').to_owned()
    } else {
        s
    }
}

/// The colour of line `s` (Okabe–Ito, cycling).
fn line_colour(s: usize) -> RGBColor {
    OKABE_ITO[s % OKABE_ITO.len()]
}

impl SweepPlot {
    /// "key = value, …" for the levels of every key but the first.
    fn others_label(&self, others: &[usize]) -> String {
        let parts: Vec<String> =
            self.axes.iter().skip(1).zip(others).map(|(a, &l)| format!("{} = {}", a.name, a.labels[l])).collect();
        parts.join(", ")
    }
}

impl Figure for SweepFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let rows = self.varying.len().div_ceil(self.cols).max(1) as u32;
        let width = PANEL_PX.0 * self.cols as u32;
        let per_row = ((width / LEGEND_ENTRY_PX) as usize).max(1);
        let legend_rows = self.legend.len().div_ceil(per_row) as u32 + u32::from(!self.constant.is_empty());
        (width, 50 + PANEL_PX.1 * rows + LEGEND_ROW_PX * legend_rows + 10)
    }

    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError> {
        let plot = self.plot;
        let title = format!("Batch `{}`: the metrics that vary, against {}", plot.title, plot.axes[0].name);
        let body = root.titled(&title, (FONT, 22)).map_err(RenderError::draw)?;
        let legend_h = LEGEND_ROW_PX * self.legend_rows() + 10;
        let (grid, legend) = body.split_vertically(body.dim_in_pixel().1.saturating_sub(legend_h));
        if self.varying.is_empty() {
            let style = TextStyle::from((FONT, 18).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
            let (w, h) = grid.dim_in_pixel();
            grid.draw(&Text::new("no metric varies across the batch", (w as i32 / 2, h as i32 / 2), style))
                .map_err(RenderError::draw)?;
        } else {
            let rows = self.varying.len().div_ceil(self.cols);
            for (panel, &m) in grid.split_evenly((rows, self.cols)).iter().zip(&self.varying) {
                self.panel(panel, m)?;
            }
        }
        let per_row = ((legend.dim_in_pixel().0 / LEGEND_ENTRY_PX) as usize).max(1);
        let rows: Vec<_> = self.legend.chunks(per_row).collect();
        let areas = legend.split_evenly((self.legend_rows() as usize, 1));
        for (area, entries) in areas.iter().zip(&rows) {
            draw_legend_strip(area, entries)?;
        }
        if !self.constant.is_empty() {
            let parts: Vec<String> = self.constant.iter().map(|&(m, v)| format!("{} = {v}", plot.metrics[m])).collect();
            let text = format!("the same in every run: {}", parts.join("; "));
            let style = TextStyle::from((FONT, 14).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
            if let Some(area) = areas.last() {
                let (w, h) = area.dim_in_pixel();
                area.draw(&Text::new(text, (w as i32 / 2, h as i32 / 2), style)).map_err(RenderError::draw)?;
            }
        }
        Ok(())
    }
}

/// `sweep.svg` of a batch: one panel per metric that varies, against the first swept key;
/// the legend and the metrics that do not vary under the panels.
pub fn render_sweep_svg(plot: &SweepPlot) -> Result<String, RenderError> {
    plot.validate()?;
    to_svg(&SweepFigure::new(plot))
}

/// The same figure as PNG bytes.
pub fn render_sweep_png(plot: &SweepPlot) -> Result<Vec<u8>, RenderError> {
    plot.validate()?;
    to_png(&SweepFigure::new(plot))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plot() -> SweepPlot {
        let axes = vec![
            SweepAxis {
                name: "leaders.stiffness".into(),
                labels: vec!["100".into(), "200".into()],
                numeric: Some(vec![100.0, 200.0]),
            },
            SweepAxis { name: "followers.law".into(), labels: vec!["lloyd".into(), "tvd-c".into()], numeric: None },
        ];
        let mut points = vec![];
        for a in 0..2 {
            for b in 0..2 {
                for seed in 0..3 {
                    let v = (a * 2 + b) as f64 + 0.1 * seed as f64;
                    points.push(SweepPoint {
                        levels: vec![a, b],
                        values: vec![Some(v), if seed == 0 { None } else { Some(f64::NAN) }],
                    });
                }
            }
        }
        SweepPlot { title: "t".into(), axes, metrics: vec!["m1".into(), "m2".into()], points, cases: vec![] }
    }

    #[test]
    fn series_are_means_and_ranges_over_seeds() {
        let p = plot();
        let s = p.series(0, 0);
        // Two series (one per law), each with two stiffness levels.
        assert_eq!(s.len(), 2);
        let (others, pts) = &s[1];
        assert_eq!(others, &vec![1]);
        let (level, mean, lo, hi) = pts[1];
        assert_eq!(level, 1);
        assert!((mean - 3.1).abs() < 1e-12 && (lo - 3.0).abs() < 1e-12 && (hi - 3.2).abs() < 1e-12);
        // A metric without finite values has no series.
        assert!(p.series(1, 0).is_empty());
    }

    #[test]
    fn sweep_svg_is_deterministic_and_names_the_keys() {
        let p = plot();
        let a = render_sweep_svg(&p).unwrap();
        assert_eq!(a, render_sweep_svg(&p).unwrap());
        let png = render_sweep_png(&p).unwrap();
        assert!(png.starts_with(b"\x89PNG") && png == render_sweep_png(&p).unwrap());
        assert!(a.contains("leaders.stiffness") && a.contains("tvd-c") && a.contains("m1"));
    }

    #[test]
    fn only_varying_metrics_get_a_panel_with_the_legend_outside() {
        let mut p = plot();
        // m2 has no finite value; make a third metric constant.
        p.metrics.push("m3".into());
        for pt in &mut p.points {
            pt.values.push(Some(7.0));
        }
        assert_eq!(p.varying_metrics(), (vec![0], vec![(2, 7.0)]));
        let svg = render_sweep_svg(&p).unwrap();
        let texts: Vec<&str> = svg
            .split("<text")
            .skip(1)
            .map(|t| t.split_once('>').unwrap().1.split("</text>").next().unwrap().trim())
            .collect();
        assert_eq!(texts.iter().filter(|t| **t == "m1").count(), 2, "panel caption and y axis of m1: {texts:?}");
        assert!(!texts.contains(&"m2") && !texts.contains(&"m3"), "{texts:?}");
        assert!(texts.contains(&"the same in every run: m3 = 7"), "{texts:?}");
        assert!(texts.contains(&"followers.law = lloyd") && texts.contains(&"followers.law = tvd-c"), "{texts:?}");
        // Okabe–Ito blue and vermillion draw the two lines.
        assert!(svg.contains("stroke=\"#0072B2\"") && svg.contains("stroke=\"#D55E00\""));
        // Nothing varies: a labelled empty figure, not an error.
        for pt in &mut p.points {
            pt.values[0] = Some(1.0);
        }
        assert!(render_sweep_svg(&p).unwrap().contains("no metric varies across the batch"));
    }

    #[test]
    fn cases_are_categories_of_the_variant_axis() {
        let axes = vec![SweepAxis {
            name: "variant".into(),
            labels: vec!["base".into(), "case 1".into(), "case 2".into()],
            numeric: None,
        }];
        let points = (0..3).map(|c| SweepPoint { levels: vec![c], values: vec![Some(c as f64)] }).collect();
        let p = SweepPlot { title: "cases".into(), axes, metrics: vec!["m".into()], points, cases: vec![] };
        let svg = render_sweep_svg(&p).unwrap();
        for label in ["base", "case 1", "case 2", "variant"] {
            assert!(svg.contains(&format!(">\n{label}\n<")) || svg.contains(&format!(">{label}<")), "{label}");
        }
    }

    #[test]
    fn ticks_and_ranges_fit_the_data() {
        assert_eq!(tick(100.0, 300.0), "100");
        assert_eq!(tick(0.0123, 0.01), "0.012");
        assert_eq!(tick(-0.0001, 2.0), "0.0");
        assert_eq!(padded(0.0, 0.0), (-1.0, 1.0));
        let (a, b) = padded(5.0, 5.0);
        assert!(a < 5.0 && b > 5.0);
    }

    #[test]
    fn malformed_points_are_errors() {
        let mut p = plot();
        p.points[0].levels = vec![5, 0];
        assert!(render_sweep_svg(&p).is_err());
        p.points[0].levels = vec![0];
        assert!(render_sweep_svg(&p).is_err());
        p.axes.clear();
        assert!(render_sweep_svg(&p).is_err());
    }

    #[test]
    fn cases_beside_a_sweep_are_dashed_lines_at_their_mean() {
        let mut p = plot();
        p.cases = vec![
            SweepCase { label: "case 1".into(), values: vec![Some(10.0), Some(1.0)] },
            SweepCase { label: "case 1".into(), values: vec![Some(12.0), Some(1.0)] },
            SweepCase { label: "case 2".into(), values: vec![None, Some(2.0)] },
        ];
        assert_eq!(p.case_means(0), vec![("case 1".to_owned(), Some(11.0)), ("case 2".to_owned(), None)]);
        let svg = render_sweep_svg(&p).unwrap();
        assert!(svg.contains("case 1 (mean over seeds)") && svg.contains("case 2 (mean over seeds)"), "legend");
        // The y range covers the cases' means.
        assert!(svg.contains("11") || svg.contains("12"));
    }
}
