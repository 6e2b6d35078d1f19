//! `sweep.svg`: every metric of a batch against every swept key.
//!
//! One panel per (metric, key): the x axis is the key's values (a numeric axis when every
//! value is a number, otherwise one slot per category in the batch's order); each line is one
//! combination of the other swept keys; each point is the mean over the runs sharing those
//! values (the seeds), with a bar from the smallest to the largest value. Non-finite and
//! missing values are left out. The same input gives byte-identical SVG.

use std::collections::BTreeMap;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::{FONT, Figure, draw_legend, to_png, to_svg};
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
const PANEL_PX: (u32, u32) = (560, 250);
/// Lines with more series than this get no legend (it would cover the panel).
const MAX_LEGEND: usize = 8;

struct SweepFigure<'a> {
    plot: &'a SweepPlot,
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

impl SweepFigure<'_> {
    fn panel<DB: DrawingBackend<ErrorType: 'static>>(
        &self,
        area: &DrawingArea<DB, Shift>,
        m: usize,
        k: usize,
    ) -> Result<(), RenderError> {
        let plot = self.plot;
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
        let (y0, y1) = padded(y_lo, y_hi);
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .margin_right(18)
            .x_label_area_size(40)
            .y_label_area_size(70)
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
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .y_labels(5)
            .y_label_formatter(&y_tick);
        if axis.numeric.is_some() {
            mesh.x_labels(6).x_label_formatter(&x_tick);
        } else {
            mesh.x_labels(axis.labels.len()).x_label_formatter(&category);
        }
        mesh.draw().map_err(RenderError::draw)?;
        if series.is_empty() {
            return Ok(());
        }
        // Spread the series a little along x so their bars do not hide each other.
        let spread = if axis.numeric.is_some() { 0.01 * (x1 - x0) } else { 0.08 };
        let centre = 0.5 * (series.len() as f64 - 1.0);
        // The lines of a column are the same in every row: one legend, in the top row.
        let legend = m == 0 && series.len() > 1 && series.len() <= MAX_LEGEND;
        for (s, (others, pts)) in series.iter().enumerate() {
            let colour = Palette99::pick(s).to_rgba();
            let dx = (s as f64 - centre) * spread;
            let line: Vec<(f64, f64)> = pts.iter().map(|&(l, mean, _, _)| (x_of(l) + dx, mean)).collect();
            let drawn =
                chart.draw_series(LineSeries::new(line.clone(), colour.stroke_width(2))).map_err(RenderError::draw)?;
            if legend {
                let label: Vec<String> = plot
                    .axes
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != k)
                    .zip(others)
                    .map(|((_, a), &l)| format!("{} = {}", a.name, a.labels[l]))
                    .collect();
                drawn
                    .label(label.join(", "))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            }
            // Min–max bars with short caps (drawn as paths: plotters' ErrorBar is a feature
            // the workspace does not enable).
            let cap = 0.006 * (x1 - x0);
            let bars = pts.iter().flat_map(|&(l, _, lo, hi)| {
                let x = x_of(l) + dx;
                [vec![(x, lo), (x, hi)], vec![(x - cap, lo), (x + cap, lo)], vec![(x - cap, hi), (x + cap, hi)]]
            });
            chart.draw_series(bars.map(|b| PathElement::new(b, colour.stroke_width(1)))).map_err(RenderError::draw)?;
            chart
                .draw_series(line.into_iter().map(|p| Circle::new(p, 3, colour.filled())))
                .map_err(RenderError::draw)?;
        }
        if legend {
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}

impl Figure for SweepFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let cols = self.plot.axes.len().max(1) as u32;
        let rows = self.plot.metrics.len().max(1) as u32;
        (PANEL_PX.0 * cols, 50 + PANEL_PX.1 * rows)
    }

    fn draw<DB: DrawingBackend<ErrorType: 'static>>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError> {
        let title = format!("Batch `{}`: mean over seeds, bars from min to max", self.plot.title);
        let body = root.titled(&title, (FONT, 22)).map_err(RenderError::draw)?;
        let panels = body.split_evenly((self.plot.metrics.len(), self.plot.axes.len()));
        for (i, panel) in panels.iter().enumerate() {
            self.panel(panel, i / self.plot.axes.len(), i % self.plot.axes.len())?;
        }
        Ok(())
    }
}

/// `sweep.svg` of a batch: each metric (rows) against each swept key (columns).
pub fn render_sweep_svg(plot: &SweepPlot) -> Result<String, RenderError> {
    plot.validate()?;
    to_svg(&SweepFigure { plot })
}

/// The same figure as PNG bytes.
pub fn render_sweep_png(plot: &SweepPlot) -> Result<Vec<u8>, RenderError> {
    plot.validate()?;
    to_png(&SweepFigure { plot })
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
        SweepPlot { title: "t".into(), axes, metrics: vec!["m1".into(), "m2".into()], points }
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
        assert!(a.contains("leaders.stiffness") && a.contains("tvd-c") && a.contains("m2"));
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
}
