//! `path.csv`, `paths.csv`, `replans.csv` and `scenario.toml`: the reference the run followed,
//! every version planned, the replans, and the resolved scenario.

use super::{Frame, RunEnd, RunStart, Sink, SinkError, names};
use crate::online::{write_followed_csv, write_paths_csv, write_replans_csv};
use crate::output::write_atomic;
use crate::plan::PATH_CSV_SPACING_M;
use std::path::{Path, PathBuf};

/// Writes `path.csv` (`s,x,y`), `paths.csv` (`version,s,x,y`), `replans.csv`
/// (`t,version,head_x,head_y,reason`) and `scenario.toml` when the run ends.
#[derive(Debug)]
pub struct RunFiles {
    dir: PathBuf,
    scenario_toml: String,
}

impl RunFiles {
    /// A sink writing into `dir`.
    pub fn new(dir: &Path) -> Self {
        Self { dir: dir.to_owned(), scenario_toml: String::new() }
    }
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
