//! The streaming table sinks: `leaders`, `followers`, `metrics`, `reference`, `obstacles`, as
//! `.csv` or `.parquet` (`output.format`; [`super::table`]), columns as in README.md and
//! `docs/scenarios.md`.
//!
//! Each writes under a temporary name from [`Sink::begin`] on and renames the file into place
//! in [`Sink::finish`], so a failed run never leaves half a file under the real name.

use super::table::{Cell, Column, Kind, TableFile, TableFormat};
use super::{Frame, RunEnd, RunStart, Sink, SinkError};
use crate::format::{STATE_DECIMALS as S, TIME_DECIMALS as T};
use std::path::{Path, PathBuf};

const fn col(name: &'static str, kind: Kind) -> Column {
    Column { name, kind }
}

const LEADERS: &[Column] = &[
    col("t", Kind::Time),
    col("id", Kind::UInt),
    col("x", Kind::Float(S)),
    col("y", Kind::Float(S)),
    col("vx", Kind::Float(S)),
    col("vy", Kind::Float(S)),
];

const FOLLOWERS: &[Column] = &[
    col("t", Kind::Time),
    col("id", Kind::UInt),
    col("x", Kind::Float(S)),
    col("y", Kind::Float(S)),
    col("vx", Kind::Float(S)),
    col("vy", Kind::Float(S)),
    col("mesh", Kind::UInt),
    col("u", Kind::Float(S)),
    col("v", Kind::Float(S)),
];

const METRICS: &[Column] = &[
    col("t", Kind::Time),
    col("tracking_error", Kind::Float(T)),
    col("coverage_error", Kind::OptFloat(T)),
    col("max_strain", Kind::Float(T)),
    col("min_clearance", Kind::Float(T)),
    col("followers_outside", Kind::UInt),
    col("reference_lag", Kind::Float(T)),
    col("min_follower_clearance", Kind::Float(T)),
    col("max_penetration", Kind::Float(T)),
];

const REFERENCE: &[Column] = &[
    col("t", Kind::Time),
    col("sigma", Kind::Float(S)),
    col("x", Kind::Float(S)),
    col("y", Kind::Float(S)),
    col("vx", Kind::Float(S)),
    col("vy", Kind::Float(S)),
];

const OBSTACLES: &[Column] = &[
    col("t", Kind::Time),
    col("id", Kind::UInt),
    col("x", Kind::Float(S)),
    col("y", Kind::Float(S)),
    col("rotation_deg", Kind::Float(S)),
];

/// Writes `leaders.csv`: `t,id,x,y,vx,vy`, one row per leader (id 1..M) per recorded time.
#[derive(Debug)]
pub struct LeadersCsv(TableFile);

impl LeadersCsv {
    /// A sink writing `dir/leaders.csv`.
    pub fn new(dir: &Path) -> Self {
        Self::in_format(dir, TableFormat::Csv)
    }

    /// A sink writing `dir/leaders.csv` or `dir/leaders.parquet`.
    pub fn in_format(dir: &Path, format: TableFormat) -> Self {
        Self(TableFile::new(dir, "leaders", format, LEADERS))
    }
}

impl Sink for LeadersCsv {
    fn name(&self) -> &str {
        self.0.file_name()
    }

    fn begin(&mut self, _start: &RunStart<'_>) -> Result<(), SinkError> {
        self.0.open()
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let t = Cell::Time(frame.t_text, frame.t_s);
        for (k, (p, v)) in frame.leader_positions.iter().zip(frame.leader_velocities).enumerate() {
            let id = Cell::UInt(k as u64 + 1);
            self.0.row(&[t, id, Cell::Float(p.x), Cell::Float(p.y), Cell::Float(v.x), Cell::Float(v.y)])?;
        }
        Ok(())
    }

    fn finish(&mut self, _end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        self.0.commit()
    }
}

/// Writes `followers.csv`: `t,id,x,y,vx,vy,mesh,u,v`, one row per follower per recorded
/// time; `mesh` 1..M/2−1 (0 outside the domain) and `u,v` its virtual coordinates, both from
/// the state at `t`.
#[derive(Debug)]
pub struct FollowersCsv(TableFile);

impl FollowersCsv {
    /// A sink writing `dir/followers.csv`.
    pub fn new(dir: &Path) -> Self {
        Self::in_format(dir, TableFormat::Csv)
    }

    /// A sink writing `dir/followers.csv` or `dir/followers.parquet`.
    pub fn in_format(dir: &Path, format: TableFormat) -> Self {
        Self(TableFile::new(dir, "followers", format, FOLLOWERS))
    }
}

impl Sink for FollowersCsv {
    fn name(&self) -> &str {
        self.0.file_name()
    }

    fn begin(&mut self, _start: &RunStart<'_>) -> Result<(), SinkError> {
        self.0.open()
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let Some(f) = frame.followers else { return Ok(()) };
        let t = Cell::Time(frame.t_text, frame.t_s);
        for (i, ((p, v), l)) in f.positions.iter().zip(f.velocities).zip(f.locations).enumerate() {
            let (id, mesh) = (Cell::UInt(i as u64 + 1), Cell::UInt(l.mesh as u64));
            let (u, w) = (Cell::Float(l.p_virtual.x), Cell::Float(l.p_virtual.y));
            self.0.row(&[t, id, Cell::Float(p.x), Cell::Float(p.y), Cell::Float(v.x), Cell::Float(v.y), mesh, u, w])?;
        }
        Ok(())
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
pub struct MetricsCsv(TableFile);

impl MetricsCsv {
    /// A sink writing `dir/metrics.csv`.
    pub fn new(dir: &Path) -> Self {
        Self::in_format(dir, TableFormat::Csv)
    }

    /// A sink writing `dir/metrics.csv` or `dir/metrics.parquet`.
    pub fn in_format(dir: &Path, format: TableFormat) -> Self {
        Self(TableFile::new(dir, "metrics", format, METRICS))
    }
}

impl Sink for MetricsCsv {
    fn name(&self) -> &str {
        self.0.file_name()
    }

    fn begin(&mut self, _start: &RunStart<'_>) -> Result<(), SinkError> {
        self.0.open()
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let m = frame.metrics;
        self.0.row(&[
            Cell::Time(frame.t_text, frame.t_s),
            Cell::Float(m.tracking_error_m),
            Cell::OptFloat(m.coverage_error),
            Cell::Float(m.max_strain),
            Cell::Float(m.min_clearance_m),
            Cell::UInt(m.followers_outside as u64),
            Cell::Float(m.reference_lag_m),
            Cell::Float(m.min_follower_clearance_m),
            Cell::Float(m.max_penetration_m),
        ])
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
pub struct ReferenceCsv(TableFile);

impl ReferenceCsv {
    /// A sink writing `dir/reference.csv`.
    pub fn new(dir: &Path) -> Self {
        Self::in_format(dir, TableFormat::Csv)
    }

    /// A sink writing `dir/reference.csv` or `dir/reference.parquet`.
    pub fn in_format(dir: &Path, format: TableFormat) -> Self {
        Self(TableFile::new(dir, "reference", format, REFERENCE))
    }
}

impl Sink for ReferenceCsv {
    fn name(&self) -> &str {
        self.0.file_name()
    }

    fn begin(&mut self, _start: &RunStart<'_>) -> Result<(), SinkError> {
        self.0.open()
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let r = frame.reference;
        let (p, v) = (r.position, r.velocity);
        let t = Cell::Time(frame.t_text, frame.t_s);
        self.0.row(&[t, Cell::Float(r.s_m), Cell::Float(p.x), Cell::Float(p.y), Cell::Float(v.x), Cell::Float(v.y)])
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
    file: TableFile,
    moving: Vec<usize>,
}

impl ObstaclesCsv {
    /// A sink writing `dir/obstacles.csv` for the obstacles `moving` (indices in
    /// `world.obstacles`).
    pub fn new(dir: &Path, moving: Vec<usize>) -> Self {
        Self::in_format(dir, moving, TableFormat::Csv)
    }

    /// A sink writing `dir/obstacles.csv` or `dir/obstacles.parquet`.
    pub fn in_format(dir: &Path, moving: Vec<usize>, format: TableFormat) -> Self {
        Self { file: TableFile::new(dir, "obstacles", format, OBSTACLES), moving }
    }
}

impl Sink for ObstaclesCsv {
    fn name(&self) -> &str {
        self.file.file_name()
    }

    fn begin(&mut self, _start: &RunStart<'_>) -> Result<(), SinkError> {
        self.file.open()
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let obstacles = frame.world.obstacles();
        let t = Cell::Time(frame.t_text, frame.t_s);
        for &i in &self.moving {
            let shape = obstacles[i].shape();
            let p = shape.reference_point();
            let rotation_deg = match shape {
                herd_core::ObstacleShape::Rectangle { rotation_rad, .. } => rotation_rad.to_degrees(),
                _ => 0.0,
            };
            self.file.row(&[t, Cell::UInt(i as u64), Cell::Float(p.x), Cell::Float(p.y), Cell::Float(rotation_deg)])?;
        }
        Ok(())
    }

    fn finish(&mut self, _end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        self.file.commit()
    }
}
