//! The streaming CSV sinks: `leaders.csv`, `followers.csv`, `metrics.csv`, `reference.csv`
//! (columns in `docs/outputs`-style tables of README.md and `docs/scenarios.md`).
//!
//! Each writes under a temporary name from [`Sink::begin`] on and renames the file into place
//! in [`Sink::finish`], so a failed run never leaves half a file under the real name.

use super::{Frame, RunEnd, RunStart, Sink, SinkError, names};
use crate::format::{STATE_DECIMALS, TIME_DECIMALS, push_fixed, push_row};
use crate::output::AtomicFile;
use std::path::{Path, PathBuf};

/// One CSV file being streamed: the path, the open file and a reused line buffer.
#[derive(Debug)]
struct CsvFile {
    path: PathBuf,
    file: Option<AtomicFile>,
    line: String,
}

impl CsvFile {
    fn new(dir: &Path, name: &str) -> Self {
        Self { path: dir.join(name), file: None, line: String::with_capacity(256) }
    }

    fn open(&mut self, header: &str) -> Result<(), SinkError> {
        let mut file = AtomicFile::create(&self.path)?;
        writeln!(file.writer(), "{header}").map_err(|e| file.error(e))?;
        self.file = Some(file);
        Ok(())
    }

    /// Writes one line per item, each built by `row` into the reused buffer.
    fn rows<T>(
        &mut self,
        items: impl Iterator<Item = T>,
        mut row: impl FnMut(&mut String, T),
    ) -> Result<(), SinkError> {
        let Self { path, file, line } = self;
        let file = file.as_mut().ok_or_else(|| format!("{} written before the run began", path.display()))?;
        for item in items {
            line.clear();
            row(line, item);
            line.push('\n');
            file.writer().write_all(line.as_bytes()).map_err(|e| file.error(e))?;
        }
        Ok(())
    }

    fn commit(&mut self) -> Result<Vec<PathBuf>, SinkError> {
        match self.file.take() {
            Some(f) => Ok(vec![f.commit()?]),
            None => Ok(Vec::new()),
        }
    }
}

/// Writes `leaders.csv`: `t,id,x,y,vx,vy`, one row per leader (id 1..M) per recorded time.
#[derive(Debug)]
pub struct LeadersCsv(CsvFile);

impl LeadersCsv {
    /// A sink writing `dir/leaders.csv`.
    pub fn new(dir: &Path) -> Self {
        Self(CsvFile::new(dir, names::LEADERS_CSV))
    }
}

impl Sink for LeadersCsv {
    fn name(&self) -> &str {
        names::LEADERS_CSV
    }

    fn begin(&mut self, _start: &RunStart<'_>) -> Result<(), SinkError> {
        self.0.open("t,id,x,y,vx,vy")
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let rows = frame.leader_positions.iter().zip(frame.leader_velocities).enumerate();
        self.0.rows(rows, |line, (k, (p, v))| {
            line.push_str(frame.t_text);
            push_row(line, k + 1, &[p.x, p.y, v.x, v.y]);
        })
    }

    fn finish(&mut self, _end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        self.0.commit()
    }
}

/// Writes `followers.csv`: `t,id,x,y,vx,vy,mesh,u,v`, one row per follower per recorded
/// time; `mesh` 1..M/2−1 (0 outside the domain) and `u,v` its virtual coordinates, both from
/// the state at `t`.
#[derive(Debug)]
pub struct FollowersCsv(CsvFile);

impl FollowersCsv {
    /// A sink writing `dir/followers.csv`.
    pub fn new(dir: &Path) -> Self {
        Self(CsvFile::new(dir, names::FOLLOWERS_CSV))
    }
}

impl Sink for FollowersCsv {
    fn name(&self) -> &str {
        names::FOLLOWERS_CSV
    }

    fn begin(&mut self, _start: &RunStart<'_>) -> Result<(), SinkError> {
        self.0.open("t,id,x,y,vx,vy,mesh,u,v")
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let Some(f) = frame.followers else { return Ok(()) };
        let rows = f.positions.iter().zip(f.velocities).zip(f.locations).enumerate();
        self.0.rows(rows, |line, (i, ((p, v), l))| {
            line.push_str(frame.t_text);
            push_row(line, i + 1, &[p.x, p.y, v.x, v.y]);
            line.push(',');
            line.push_str(itoa::Buffer::new().format(l.mesh));
            for x in [l.p_virtual.x, l.p_virtual.y] {
                line.push(',');
                push_fixed(line, x, STATE_DECIMALS);
            }
        })
    }

    fn finish(&mut self, _end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        self.0.commit()
    }
}

/// Writes `metrics.csv`: `t,tracking_error,coverage_error,max_strain,min_clearance,followers_outside,
/// reference_lag,min_follower_clearance,max_penetration`, one row per recorded time, all from the
/// state at `t` (`coverage_error` empty without followers or when the cells could not be
/// computed; `min_follower_clearance` `inf` without followers or obstacles).
#[derive(Debug)]
pub struct MetricsCsv(CsvFile);

impl MetricsCsv {
    /// A sink writing `dir/metrics.csv`.
    pub fn new(dir: &Path) -> Self {
        Self(CsvFile::new(dir, names::METRICS_CSV))
    }
}

impl Sink for MetricsCsv {
    fn name(&self) -> &str {
        names::METRICS_CSV
    }

    fn begin(&mut self, _start: &RunStart<'_>) -> Result<(), SinkError> {
        self.0.open(
            "t,tracking_error,coverage_error,max_strain,min_clearance,followers_outside,reference_lag,\
             min_follower_clearance,max_penetration",
        )
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let m = frame.metrics;
        self.0.rows(std::iter::once(m), |line, m| {
            line.push_str(frame.t_text);
            line.push(',');
            push_fixed(line, m.tracking_error_m, TIME_DECIMALS);
            line.push(',');
            if let Some(e) = m.coverage_error {
                push_fixed(line, e, TIME_DECIMALS);
            }
            for x in [m.max_strain, m.min_clearance_m] {
                line.push(',');
                push_fixed(line, x, TIME_DECIMALS);
            }
            line.push(',');
            line.push_str(itoa::Buffer::new().format(m.followers_outside));
            for x in [m.reference_lag_m, m.min_follower_clearance_m, m.max_penetration_m] {
                line.push(',');
                push_fixed(line, x, TIME_DECIMALS);
            }
        })
    }

    fn finish(&mut self, _end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        self.0.commit()
    }
}

/// Writes `reference.csv`: `t,sigma,x,y,vx,vy`, the reference Γ the leaders track at every
/// recorded time (σ its arc length along the path, metres; Γ̇ in m/s), so the reference lag
/// ‖Γ(t) − c_x(t)‖ can be recomputed from it and `leaders.csv`. With the governed reference
/// (`leaders.reference = "governed"`) σ lags the planned time law while the body lags.
#[derive(Debug)]
pub struct ReferenceCsv(CsvFile);

impl ReferenceCsv {
    /// A sink writing `dir/reference.csv`.
    pub fn new(dir: &Path) -> Self {
        Self(CsvFile::new(dir, names::REFERENCE_CSV))
    }
}

impl Sink for ReferenceCsv {
    fn name(&self) -> &str {
        names::REFERENCE_CSV
    }

    fn begin(&mut self, _start: &RunStart<'_>) -> Result<(), SinkError> {
        self.0.open("t,sigma,x,y,vx,vy")
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let r = frame.reference;
        self.0.rows(std::iter::once(r), |line, r| {
            line.push_str(frame.t_text);
            for x in [r.s_m, r.position.x, r.position.y, r.velocity.x, r.velocity.y] {
                line.push(',');
                push_fixed(line, x, STATE_DECIMALS);
            }
        })
    }

    fn finish(&mut self, _end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        self.0.commit()
    }
}

/// `obstacles.csv` (`t,id,x,y,rotation_deg`): where every moving obstacle is at each recorded
/// time (its reference point: a circle's or rectangle's centre, a polygon's vertex mean; `id`
/// the index i of `world.obstacles[i]`). Only for worlds with moving obstacles.
#[derive(Debug)]
pub struct ObstaclesCsv {
    file: CsvFile,
    moving: Vec<usize>,
}

impl ObstaclesCsv {
    /// A sink writing `dir/obstacles.csv` for the obstacles `moving` (indices in
    /// `world.obstacles`).
    pub fn new(dir: &Path, moving: Vec<usize>) -> Self {
        Self { file: CsvFile::new(dir, names::OBSTACLES_CSV), moving }
    }
}

impl Sink for ObstaclesCsv {
    fn name(&self) -> &str {
        names::OBSTACLES_CSV
    }

    fn begin(&mut self, _start: &RunStart<'_>) -> Result<(), SinkError> {
        self.file.open("t,id,x,y,rotation_deg")
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let obstacles = frame.world.obstacles();
        self.file.rows(self.moving.iter(), |line, &i| {
            let shape = obstacles[i].shape();
            let p = shape.reference_point();
            let rotation_deg = match shape {
                herd_core::ObstacleShape::Rectangle { rotation_rad, .. } => rotation_rad.to_degrees(),
                _ => 0.0,
            };
            line.push_str(frame.t_text);
            line.push(',');
            line.push_str(&i.to_string());
            for x in [p.x, p.y, rotation_deg] {
                line.push(',');
                push_fixed(line, x, STATE_DECIMALS);
            }
        })
    }

    fn finish(&mut self, _end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        self.file.commit()
    }
}
