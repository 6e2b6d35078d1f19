//! Assembling a batch: `batch.csv`, `batch.json` and `sweep.svg` from the run folders of
//! every run (after an unsharded run, or `--merge` after all shards). The files depend only
//! on the plan and the run folders, so assembling twice gives the same bytes; every file is
//! written atomically.

use super::execute::{RunOutcome, read_outcome, run_dir};
use super::{BatchError, BatchPlan, BatchReport};
use crate::format::shortest;
use crate::output::{FolderLock, ensure_dir, write_atomic};
use crate::summary::{RunSummary, SummaryMetrics};
use herd_render::sweep::{SweepAxis, SweepCase, SweepPlot, SweepPoint, render_sweep_svg};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use toml::Value;

/// A value as a short label: strings bare, everything else as inline TOML.
pub fn value_label(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The metrics of a summary as `(name, JSON value)`, sorted by name.
fn metric_values(m: &SummaryMetrics) -> Vec<(String, serde_json::Value)> {
    match serde_json::to_value(m) {
        Ok(serde_json::Value::Object(map)) => map.into_iter().collect(),
        _ => vec![],
    }
}

/// The metric column names (from a summary's schema, so a new metric becomes a column).
fn metric_names() -> Vec<String> {
    let zero = SummaryMetrics {
        tracking_error_max_m: 0.0,
        tracking_error_final_m: 0.0,
        coverage_error_initial: None,
        coverage_error_final: None,
        max_strain: 0.0,
        min_leader_clearance_m: None,
        max_followers_outside: 0,
        reference_lag_max_m: 0.0,
        min_follower_clearance_m: None,
        max_penetration_m: 0.0,
        strain_bound_exceeded: false,
    };
    metric_values(&zero).into_iter().map(|(k, _)| k).collect()
}

fn json_cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::Number(n) if n.is_f64() => n.as_f64().map(shortest).unwrap_or_default(),
        serde_json::Value::Number(n) => n.to_string(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Quotes a CSV field when it needs it (RFC 4180).
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_owned() }
}

fn batch_csv(plan: &BatchPlan, outcomes: &[RunOutcome]) -> String {
    let metrics = metric_names();
    let mut header: Vec<String> = vec!["id".into(), "seed".into(), "case".into()];
    header.extend(plan.columns.iter().map(ToString::to_string));
    header.extend(["status", "error", "sim_time_s", "steps"].map(String::from));
    header.extend(metrics.iter().cloned());
    header.push("wall_time_s".into());
    let mut out = String::new();
    let mut push_row = |cells: Vec<String>| {
        let row: Vec<String> = cells.iter().map(|c| csv_field(c)).collect();
        out.push_str(&row.join(","));
        out.push('\n');
    };
    push_row(header);
    for (run, outcome) in plan.runs.iter().zip(outcomes) {
        let mut row =
            vec![run.id.clone(), run.seed.to_string(), run.case.map(|c| (c + 1).to_string()).unwrap_or_default()];
        row.extend(run.values.iter().map(|v| v.as_ref().map(value_label).unwrap_or_default()));
        row.push(outcome.status().into());
        match outcome {
            RunOutcome::Done(s) => {
                row.push(String::new());
                row.push(shortest(s.sim_time_s));
                row.push(s.steps.to_string());
                row.extend(metric_values(&s.metrics).iter().map(|(_, v)| json_cell(v)));
                row.push(shortest(s.wall_time_s));
            }
            RunOutcome::Failed(f) => {
                row.push(f.error.clone());
                row.extend(std::iter::repeat_n(String::new(), 3 + metrics.len()));
            }
            RunOutcome::Missing => {
                row.push(String::new());
                row.extend(std::iter::repeat_n(String::new(), 3 + metrics.len()));
            }
        }
        push_row(row);
    }
    out
}

#[derive(Serialize)]
struct BatchJson<'a> {
    name: &'a str,
    batch_file: String,
    base: &'a str,
    keys: Vec<String>,
    runs_total: usize,
    counts: &'a BTreeMap<String, usize>,
    missing: &'a [String],
    runs: Vec<RunJson<'a>>,
}

#[derive(Serialize)]
struct RunJson<'a> {
    index: usize,
    id: &'a str,
    dir: String,
    seed: u64,
    case: Option<usize>,
    /// Sorted by key text.
    values: BTreeMap<String, &'a Value>,
    status: &'static str,
    error: Option<&'a str>,
    summary: Option<&'a RunSummary>,
}

fn sweep_plot(plan: &BatchPlan, outcomes: &[RunOutcome]) -> SweepPlot {
    let mut metrics = vec!["sim_time_s".to_owned()];
    metrics.extend(metric_names());
    let values = |s: &RunSummary| -> Vec<Option<f64>> {
        let mut v = vec![Some(s.sim_time_s)];
        v.extend(metric_values(&s.metrics).iter().map(|(_, x)| x.as_f64()));
        v
    };
    let mut points = vec![];
    let mut cases = vec![];
    let axes = if plan.sweep.is_empty() {
        // No swept key: one category per variant (the base, then each case).
        let mut labels = vec!["base".to_owned()];
        labels.extend(
            (1..=plan.runs.iter().filter_map(|r| r.case).max().map_or(0, |c| c + 1)).map(|c| format!("case {c}")),
        );
        for (run, outcome) in plan.runs.iter().zip(outcomes) {
            if let RunOutcome::Done(s) = outcome {
                points.push(SweepPoint { levels: vec![run.case.map_or(0, |c| c + 1)], values: values(s) });
            }
        }
        vec![SweepAxis { name: "variant".into(), labels, numeric: None }]
    } else {
        for (run, outcome) in plan.runs.iter().zip(outcomes) {
            match (&run.levels, run.case, outcome) {
                (Some(levels), _, RunOutcome::Done(s)) => {
                    points.push(SweepPoint { levels: levels.clone(), values: values(s) })
                }
                (None, Some(c), RunOutcome::Done(s)) => {
                    cases.push(SweepCase { label: format!("case {}", c + 1), values: values(s) })
                }
                _ => {}
            }
        }
        plan.sweep
            .iter()
            .map(|s| {
                let numeric: Option<Vec<f64>> = s
                    .values
                    .iter()
                    .map(|v| match v {
                        Value::Integer(i) => Some(*i as f64),
                        Value::Float(x) if x.is_finite() => Some(*x),
                        _ => None,
                    })
                    .collect();
                SweepAxis { name: s.key.to_string(), labels: s.values.iter().map(value_label).collect(), numeric }
            })
            .collect()
    };
    SweepPlot { title: plan.name.clone(), axes, metrics, points, cases }
}

/// Assembles `batch.csv`, `batch.json` and `sweep.svg` in `out_dir` from the run folders of
/// every run of the batch (e.g. after all shards ran). Runs without results appear with
/// status `missing` and are listed in the report; the caller decides whether that is an error.
pub fn merge_batch(plan: &BatchPlan, out_dir: &Path) -> Result<BatchReport, BatchError> {
    if let Some(loaded) = plan.shard {
        return Err(BatchError::WrongShard { loaded, asked: "the whole batch (--merge)".to_owned() });
    }
    ensure_dir(out_dir)?;
    let _lock = FolderLock::acquire(out_dir)?;
    assemble(plan, out_dir)
}

/// [`merge_batch`] by a caller that holds the batch folder's lock.
pub(crate) fn assemble(plan: &BatchPlan, out_dir: &Path) -> Result<BatchReport, BatchError> {
    let outcomes: Vec<RunOutcome> = plan.runs.iter().map(|r| read_outcome(&run_dir(out_dir, &r.id), &r.id)).collect();
    let mut report = BatchReport { total: plan.runs.len(), ..Default::default() };
    for (run, o) in plan.runs.iter().zip(&outcomes) {
        *report.counts.entry(o.status().into()).or_default() += 1;
        if *o == RunOutcome::Missing {
            report.missing.push(run.id.clone());
        }
    }
    let csv_path = out_dir.join("batch.csv");
    write_atomic(&csv_path, batch_csv(plan, &outcomes).as_bytes())?;
    let json = BatchJson {
        name: &plan.name,
        batch_file: plan.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        base: &plan.base,
        keys: plan.columns.iter().map(ToString::to_string).collect(),
        runs_total: plan.runs.len(),
        counts: &report.counts,
        missing: &report.missing,
        runs: plan
            .runs
            .iter()
            .zip(&outcomes)
            .map(|(run, o)| RunJson {
                index: run.index,
                id: &run.id,
                dir: format!("runs/{}", run.id),
                seed: run.seed,
                case: run.case.map(|c| c + 1),
                values: plan
                    .columns
                    .iter()
                    .zip(&run.values)
                    .filter_map(|(k, v)| Some((k.to_string(), v.as_ref()?)))
                    .collect(),
                status: o.status(),
                error: match o {
                    RunOutcome::Failed(f) => Some(&f.error),
                    _ => None,
                },
                summary: match o {
                    RunOutcome::Done(s) => Some(s),
                    _ => None,
                },
            })
            .collect(),
    };
    let mut text = serde_json::to_string_pretty(&json).expect("batch.json serialises");
    text.push('\n');
    let json_path = out_dir.join("batch.json");
    write_atomic(&json_path, text.as_bytes())?;
    let svg = render_sweep_svg(&sweep_plot(plan, &outcomes)).map_err(BatchError::Render)?;
    let svg_path = out_dir.join("sweep.svg");
    write_atomic(&svg_path, svg.as_bytes())?;
    report.files = vec![csv_path, json_path, svg_path];
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(csv_field("plain"), "plain");
    }

    #[test]
    fn labels_show_strings_bare() {
        assert_eq!(value_label(&Value::String("lloyd".into())), "lloyd");
        assert_eq!(value_label(&Value::Float(150.0)), "150.0");
    }
}
