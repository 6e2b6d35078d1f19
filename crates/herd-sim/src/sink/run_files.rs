//! `path.csv`, `paths.csv`, `replans.csv` and `scenario.toml`: the reference the run followed,
//! every version planned, the replans, and the resolved scenario.

use super::table::{Cell, Column, Kind, SHORTEST, TableFile, TableFormat};
use super::{Frame, RunEnd, RunStart, Sink, SinkError, names};
use crate::online::{PlanVersion, followed, write_followed_csv, write_paths_csv, write_replans_csv};
use crate::output::write_atomic;
use crate::plan::PATH_CSV_SPACING_M;
use std::path::{Path, PathBuf};

/// Writes `path.csv` (`s,x,y`), `paths.csv` (`version,s,x,y`), `replans.csv`
/// (`t,version,head_x,head_y,reason`) and `scenario.toml` when the run ends.
#[derive(Debug)]
pub struct RunFiles {
    dir: PathBuf,
    scenario_toml: String,
    format: TableFormat,
}

impl RunFiles {
    /// A sink writing into `dir` (the tables as CSV).
    pub fn new(dir: &Path) -> Self {
        Self::in_format(dir, TableFormat::Csv)
    }

    /// A sink writing into `dir`, the tables in `format`.
    pub fn in_format(dir: &Path, format: TableFormat) -> Self {
        Self { dir: dir.to_owned(), scenario_toml: String::new(), format }
    }
}

const PATH: &[Column] = &[
    Column { name: "s", kind: Kind::Float(SHORTEST) },
    Column { name: "x", kind: Kind::Float(SHORTEST) },
    Column { name: "y", kind: Kind::Float(SHORTEST) },
];

const PATHS: &[Column] = &[
    Column { name: "version", kind: Kind::UInt },
    Column { name: "s", kind: Kind::Float(SHORTEST) },
    Column { name: "x", kind: Kind::Float(SHORTEST) },
    Column { name: "y", kind: Kind::Float(SHORTEST) },
];

const REPLANS: &[Column] = &[
    Column { name: "t", kind: Kind::Float(crate::format::TIME_DECIMALS) },
    Column { name: "version", kind: Kind::UInt },
    Column { name: "head_x", kind: Kind::Float(SHORTEST) },
    Column { name: "head_y", kind: Kind::Float(SHORTEST) },
    Column { name: "reason", kind: Kind::Text },
];

/// `path`, `paths` and `replans` as Parquet (the CSV forms are written by `crate::online`).
fn write_parquet_tables(dir: &Path, plans: &[PlanVersion], files: &mut Vec<PathBuf>) -> Result<(), SinkError> {
    let spacing = PATH_CSV_SPACING_M;
    let mut path = TableFile::new(dir, "path", TableFormat::Parquet, PATH);
    path.open()?;
    for (s, p) in followed(plans, spacing) {
        path.row(&[Cell::Float(s), Cell::Float(p.x), Cell::Float(p.y)])?;
    }
    files.extend(path.commit()?);
    let mut paths = TableFile::new(dir, "paths", TableFormat::Parquet, PATHS);
    paths.open()?;
    for plan in plans {
        for (s, p) in plan.trajectory.path().sample(spacing) {
            paths.row(&[Cell::UInt(plan.version as u64), Cell::Float(s), Cell::Float(p.x), Cell::Float(p.y)])?;
        }
    }
    files.extend(paths.commit()?);
    let mut replans = TableFile::new(dir, "replans", TableFormat::Parquet, REPLANS);
    replans.open()?;
    for plan in plans.iter().skip(1) {
        let reason = plan.reason.to_string();
        let (h, v) = (plan.head, plan.version as u64);
        replans.row(&[
            Cell::Float(plan.t_s),
            Cell::UInt(v),
            Cell::Float(h.x),
            Cell::Float(h.y),
            Cell::Text(&reason),
        ])?;
    }
    files.extend(replans.commit()?);
    Ok(())
}

impl Sink for RunFiles {
    fn name(&self) -> &str {
        "path.csv, paths.csv, replans.csv and scenario.toml"
    }

    fn begin(&mut self, start: &RunStart<'_>) -> Result<(), SinkError> {
        self.scenario_toml = start.scenario.resolved_toml();
        Ok(())
    }

    fn record(&mut self, _frame: &Frame<'_>) -> Result<(), SinkError> {
        Ok(())
    }

    fn finish(&mut self, end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        let mut files = Vec::with_capacity(4);
        if self.format == TableFormat::Parquet {
            write_parquet_tables(&self.dir, end.plans, &mut files)?;
            files.push(self.write(names::SCENARIO_TOML, self.scenario_toml.as_bytes())?);
            return Ok(files);
        }
        let mut bytes = Vec::new();
        write_followed_csv(end.plans, PATH_CSV_SPACING_M, &mut bytes)?;
        files.push(self.write(names::PATH_CSV, &bytes)?);
        bytes.clear();
        write_paths_csv(end.plans, PATH_CSV_SPACING_M, &mut bytes)?;
        files.push(self.write(names::PATHS_CSV, &bytes)?);
        bytes.clear();
        write_replans_csv(end.plans, &mut bytes)?;
        files.push(self.write(names::REPLANS_CSV, &bytes)?);
        files.push(self.write(names::SCENARIO_TOML, self.scenario_toml.as_bytes())?);
        Ok(files)
    }
}

impl RunFiles {
    fn write(&self, name: &str, bytes: &[u8]) -> Result<PathBuf, SinkError> {
        let path = self.dir.join(name);
        write_atomic(&path, bytes)?;
        Ok(path)
    }
}
