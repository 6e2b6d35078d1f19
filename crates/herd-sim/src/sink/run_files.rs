//! `path.csv` and `scenario.toml`: the run's reference path and its resolved scenario.

use super::{Frame, RunEnd, RunStart, Sink, SinkError, names};
use crate::output::write_atomic;
use crate::plan::write_path_csv;
use std::path::{Path, PathBuf};

/// Writes `path.csv` (`s,x,y`) and `scenario.toml` when the run ends.
#[derive(Debug)]
pub struct RunFiles {
    dir: PathBuf,
    path_csv: Vec<u8>,
    scenario_toml: String,
}

impl RunFiles {
    /// A sink writing into `dir`.
    pub fn new(dir: &Path) -> Self {
        Self { dir: dir.to_owned(), path_csv: Vec::new(), scenario_toml: String::new() }
    }
}

impl Sink for RunFiles {
    fn name(&self) -> &str {
        "path.csv and scenario.toml"
    }

    fn begin(&mut self, start: &RunStart<'_>) -> Result<(), SinkError> {
        self.path_csv.clear();
        write_path_csv(start.trajectory.path(), &mut self.path_csv)?;
        self.scenario_toml = start.scenario.resolved_toml();
        Ok(())
    }

    fn record(&mut self, _frame: &Frame<'_>) -> Result<(), SinkError> {
        Ok(())
    }

    fn finish(&mut self, _end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        let path_csv = self.dir.join(names::PATH_CSV);
        write_atomic(&path_csv, &self.path_csv)?;
        let scenario_toml = self.dir.join(names::SCENARIO_TOML);
        write_atomic(&scenario_toml, self.scenario_toml.as_bytes())?;
        Ok(vec![path_csv, scenario_toml])
    }
}
