//! Scenario files: one TOML file describes a whole run (`docs/scenarios.md` lists every key).
//!
//! A file is parsed once into typed, `deny_unknown_fields` structs, defaults are filled in one
//! place ([`Scenario::resolve`]) and the whole scenario is validated once
//! ([`Scenario::validate`]). Every error names the file, the dotted key and, where the key is
//! in the file, its line and column.

use crate::docindex::DocIndex;
use crate::keypath::KeyPath;
use crate::registry::Registries;
use herd_core::error::{Short, require_positive};
use herd_core::{GoalConfig, InvalidKey, Pose2, StartConfig, Vec2, World, WorldConfig};
use herd_followers::FollowersConfig;
use herd_leaders::LeadersConfig;
use herd_planner::PlannerConfig;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// `[sim]`: the run loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Fixed step of the leader integrator, seconds. Default 0.001.
    pub dt_s: f64,
    /// Simulated-time limit: seconds, or `"auto"` (default): 1.5 × the planned reference's
    /// duration + 10 s, known once the path is planned ([`TimeLimit::seconds_for`]).
    pub t_max_s: TimeLimit,
    /// Seed of every random stream of the run. Default 1.
    pub seed: u64,
    /// A run whose largest spring strain exceeds this is stopped as diverged. Default 0.3.
    pub abort_strain: f64,
    /// The goal counts as reached once the head centre is within `goal.radius` and every
    /// leader is slower than this, m/s. Default 0.05.
    pub goal_speed_mps: f64,
    /// A run whose head centre has made no progress along the path for this long ends
    /// `stalled`, seconds. Default 5.
    pub stall_s: f64,
    /// What a robot or spring inside an obstacle does to the run: `"stop"` (default: it ends
    /// `collided` at once) or `"record"` (it goes on, counting; it still ends `collided`).
    pub on_collision: OnCollision,
}

/// `sim.t_max_s`: seconds, or `"auto"`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum TimeLimit {
    /// 1.5 × the planned reference's duration + 10 s.
    #[default]
    Auto,
    /// A fixed limit, seconds.
    Seconds(f64),
}

impl TimeLimit {
    /// The limit in seconds for a reference that lasts `reference_s`.
    pub fn seconds_for(self, reference_s: f64) -> f64 {
        match self {
            TimeLimit::Auto => 1.5 * reference_s + 10.0,
            TimeLimit::Seconds(t) => t,
        }
    }

    /// The fixed limit, if one is set.
    pub fn fixed(self) -> Option<f64> {
        match self {
            TimeLimit::Auto => None,
            TimeLimit::Seconds(t) => Some(t),
        }
    }
}

impl Serialize for TimeLimit {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            TimeLimit::Auto => s.serialize_str("auto"),
            TimeLimit::Seconds(t) => s.serialize_f64(*t),
        }
    }
}

impl<'de> Deserialize<'de> for TimeLimit {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = TimeLimit;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number of seconds or \"auto\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<TimeLimit, E> {
                Ok(TimeLimit::Seconds(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<TimeLimit, E> {
                Ok(TimeLimit::Seconds(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<TimeLimit, E> {
                Ok(TimeLimit::Seconds(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<TimeLimit, E> {
                if v == "auto" {
                    Ok(TimeLimit::Auto)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// `sim.on_collision`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnCollision {
    /// End the run `collided` at the first collision.
    #[default]
    Stop,
    /// Keep running and count; the run still ends `collided`.
    Record,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt_s: 0.001,
            t_max_s: TimeLimit::Auto,
            seed: 1,
            abort_strain: 0.3,
            goal_speed_mps: 0.05,
            stall_s: 5.0,
            on_collision: OnCollision::Stop,
        }
    }
}

impl SimConfig {
    /// Key paths relative to `[sim]`.
    pub fn validate(&self) -> Result<(), InvalidKey> {
        require_positive("dt_s", self.dt_s)?;
        require_positive("stall_s", self.stall_s)?;
        require_positive("abort_strain", self.abort_strain)?;
        require_positive("goal_speed_mps", self.goal_speed_mps)?;
        if i64::try_from(self.seed).is_err() {
            // TOML integers are i64: a larger seed could not be written to scenario.toml.
            return Err(InvalidKey::new("seed", format!("must be <= {}, got {}", i64::MAX, self.seed)));
        }
        if let Some(t_max_s) = self.t_max_s.fixed() {
            require_positive("t_max_s", t_max_s)?;
            self.check_steps(t_max_s)?;
        }
        Ok(())
    }

    /// The checks of a time limit `t_max_s` against `dt_s` (also run on an `"auto"` limit
    /// once it is known).
    pub fn check_steps(&self, t_max_s: f64) -> Result<(), InvalidKey> {
        if self.dt_s > t_max_s {
            return Err(InvalidKey::new(
                "dt_s",
                format!("{} s is longer than t_max_s = {} s", Short(self.dt_s), Short(t_max_s)),
            ));
        }
        if t_max_s / self.dt_s > 1e9 {
            return Err(InvalidKey::new(
                "dt_s",
                format!("t_max_s / dt_s = {:.3e} steps is too many", t_max_s / self.dt_s),
            ));
        }
        Ok(())
    }
}

/// `[output]`: what a run writes and where.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// The run goes to `<dir>/<name>/`. Default `"out"` (relative to the working directory).
    pub dir: PathBuf,
    /// Recording interval, seconds; record times are exact multiples of it. Default 0.05.
    pub every_s: f64,
    /// Write `snapshots.svg/png`, `errors.svg/png`, `virtual.svg`. Default true.
    pub figures: bool,
    /// Write `replay.html`. Default true.
    pub replay: bool,
    /// Write `followers.csv` (false: no per-follower rows, e.g. for large sweeps; metrics,
    /// figures and the replay still see the followers). Default true. The resolved scenario
    /// writes this key only when it is false, so that resolved files, and the batch run ids
    /// hashed from them, stay those of the runs made before the key existed.
    #[serde(skip_serializing_if = "is_true")]
    pub followers: bool,
    /// `csv` (default) or `parquet`: the format of the tables (leaders, followers, metrics,
    /// reference, path, paths, replans, obstacles; same columns either way). Written to the
    /// resolved scenario only when not the default, for the same reason as `followers`.
    #[serde(skip_serializing_if = "is_csv")]
    pub format: crate::sink::table::TableFormat,
    /// Times of the snapshot panels, seconds: 1 to 8, increasing, ≥ 0 (default: ¼, ½, ¾ of
    /// the run and its end; a time after the run's end is drawn at the end).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub snapshot_times_s: Option<Vec<f64>>,
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            dir: PathBuf::from("out"),
            every_s: 0.05,
            figures: true,
            replay: true,
            followers: true,
            format: crate::sink::table::TableFormat::Csv,
            snapshot_times_s: None,
        }
    }
}

fn is_csv(f: &crate::sink::table::TableFormat) -> bool {
    *f == crate::sink::table::TableFormat::Csv
}

fn is_true(b: &bool) -> bool {
    *b
}

impl OutputConfig {
    /// Key paths relative to `[output]`.
    pub fn validate(&self) -> Result<(), InvalidKey> {
        require_positive("every_s", self.every_s)?;
        if let Some(times) = &self.snapshot_times_s {
            let most = herd_render::MAX_SNAPSHOTS;
            if times.is_empty() || times.len() > most {
                return Err(InvalidKey::new(
                    "snapshot_times_s",
                    format!("needs 1 to {most} times, got {}", times.len()),
                ));
            }
            for (i, &t) in times.iter().enumerate() {
                let key = format!("snapshot_times_s[{i}]");
                if !(t.is_finite() && t >= 0.0) {
                    return Err(InvalidKey::new(key, format!("must be a finite time ≥ 0 s, got {}", Short(t))));
                }
                if i > 0 && t <= times[i - 1] {
                    return Err(InvalidKey::new(
                        key,
                        format!("times must increase: {} s after {} s", Short(t), Short(times[i - 1])),
                    ));
                }
            }
        }
        if self.dir.as_os_str().is_empty() {
            return Err(InvalidKey::new("dir", "must not be empty"));
        }
        Ok(())
    }
}

/// A whole scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Run name; default: the file stem.
    #[serde(default)]
    pub name: String,
    /// `[world]` (required).
    pub world: WorldConfig,
    /// `[start]` (required).
    pub start: StartConfig,
    /// `[goal]` (required).
    pub goal: GoalConfig,
    /// `[planner]` (layer 1).
    #[serde(default)]
    pub planner: PlannerConfig,
    /// `[leaders]` (layer 2).
    #[serde(default)]
    pub leaders: LeadersConfig,
    /// `[followers]` (layer 3).
    #[serde(default)]
    pub followers: FollowersConfig,
    /// `[sim]`.
    #[serde(default)]
    pub sim: SimConfig,
    /// `[output]`.
    #[serde(default)]
    pub output: OutputConfig,
}

/// A scenario after validation, with its geometry built.
#[derive(Clone, Debug)]
pub struct LoadedScenario {
    /// Where it came from (used in messages).
    pub origin: PathBuf,
    /// The resolved configuration (every default filled in).
    pub config: Scenario,
    /// The world built from `[world]`.
    pub world: World,
    /// Start pose (head centre and heading).
    pub start: Pose2,
    /// Goal point.
    pub goal: Vec2,
}

/// Why a scenario could not be loaded. The message names the file, the key and the place.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{}: cannot read scenario: {source}", path.display())]
    Read {
        /// file
        path: PathBuf,
        /// cause
        source: std::io::Error,
    },
    /// TOML syntax or schema (unknown key, wrong type, missing key) error.
    #[error("{location}: {}{message}", key.as_ref().map(|k| format!("key `{k}`: ")).unwrap_or_default())]
    Parse {
        /// `file:line:column`
        location: Location,
        /// dotted key, when known
        key: Option<String>,
        /// the parser's message
        message: String,
    },
    /// A value that parsed but is not valid.
    #[error("{location}: key `{key}`: {message}")]
    Invalid {
        /// `file:line:column`
        location: Location,
        /// dotted key
        key: String,
        /// what is wrong, with the value
        message: String,
    },
}

impl ScenarioError {
    /// The dotted key the error is about, if any.
    pub fn key(&self) -> Option<&str> {
        match self {
            ScenarioError::Read { .. } => None,
            ScenarioError::Parse { key, .. } => key.as_deref(),
            ScenarioError::Invalid { key, .. } => Some(key),
        }
    }
}

/// A place in a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file.
    pub path: PathBuf,
    /// 1-based line and column, when known.
    pub line_col: Option<(usize, usize)>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line_col {
            Some((l, c)) => write!(f, "{}:{l}:{c}", self.path.display()),
            None => write!(f, "{}", self.path.display()),
        }
    }
}

/// Whether `name` can name a folder of its own inside another (a run's, a batch's): not
/// empty, no `/` or `\`, not `.` or `..`.
pub(crate) fn is_folder_name(name: &str) -> bool {
    !(name.is_empty()
        || name.len() > MAX_NAME_BYTES
        || name.contains(['/', '\\'])
        || name.chars().any(char::is_control)
        || name == "."
        || name == "..")
}

/// The longest run or batch name, bytes (file systems allow 255 for a folder name).
pub const MAX_NAME_BYTES: usize = 200;

impl Scenario {
    /// Fills every default in one place: the name from the file stem, obstacle rotations.
    pub fn resolve(&mut self, origin: &Path) {
        if self.name.is_empty() {
            self.name =
                origin.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scenario".into());
        }
        self.world.resolve();
    }

    /// Validates every section and the relations between them against the built-in
    /// planners and laws; builds the geometry. Key paths in errors are absolute
    /// (`leaders.count`).
    pub fn validate(&self) -> Result<(World, Pose2, Vec2), InvalidKey> {
        self.validate_with(&Registries::default())
    }

    /// [`Scenario::validate`] with the names `registries` knows (`planner.kind`,
    /// `followers.law`).
    pub fn validate_with(&self, registries: &Registries) -> Result<(World, Pose2, Vec2), InvalidKey> {
        if !is_folder_name(&self.name) {
            return Err(InvalidKey::new(
                "name",
                format!(
                    "{:?} cannot name a run folder (1 to {MAX_NAME_BYTES} bytes, no '/', '\\' or control \
                     characters, not '.' or '..')",
                    self.name
                ),
            ));
        }
        let world = self.world.build().map_err(|e| e.within("world"))?;
        let start = self.start.pose().map_err(|e| e.within("start"))?;
        let goal = self.goal.point().map_err(|e| e.within("goal"))?;
        self.planner.validate_with(&registries.planners).map_err(|e| e.within("planner"))?;
        self.leaders.validate().map_err(|e| e.within("leaders"))?;
        self.followers.validate_with(&registries.laws).map_err(|e| e.within("followers"))?;
        self.sim.validate().map_err(|e| e.within("sim"))?;
        herd_followers::check_time_step(&self.followers, self.sim.dt_s).map_err(|e| e.within("followers"))?;
        if self.followers.model != herd_followers::ModelKind::Point {
            // The follower layer has the unicycle (herd_followers::Unicycle); the run's outputs
            // (centres, theta and omega columns) do not yet: refuse rather than ignore it.
            return Err(InvalidKey::new(
                "followers.model",
                "\"unicycle\" is not available in scenario runs yet (the follower layer has it: \
                 herd_followers::Unicycle); use \"point\"",
            ));
        }
        self.output.validate().map_err(|e| e.within("output"))?;
        let dt = self.sim.dt_s;
        for (key, period) in
            [("output.every_s", self.output.every_s), ("followers.update_period_s", self.followers.update_period_s)]
        {
            let ratio = period / dt;
            if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 * ratio {
                return Err(InvalidKey::new(
                    key,
                    format!("{} s must be a whole multiple of sim.dt_s = {} s", Short(period), Short(dt)),
                ));
            }
        }
        let clearance = self.planner.clearance_m;
        for (key, p) in [("start.position", start.position), ("goal.position", goal)] {
            if !world.bounds().contains(p) {
                let b = world.bounds();
                return Err(InvalidKey::new(
                    key,
                    format!(
                        "[{}, {}] is outside the world bounds [[{}, {}], [{}, {}]]",
                        Short(p.x),
                        Short(p.y),
                        Short(b.min.x),
                        Short(b.min.y),
                        Short(b.max.x),
                        Short(b.max.y)
                    ),
                ));
            }
            if let Some(c) = world.nearest(p)
                && (c.inside || c.distance < clearance)
            {
                let what = if c.inside { "is inside".to_owned() } else { format!("is {:.3} m from", c.distance) };
                return Err(InvalidKey::new(
                    key,
                    format!(
                        "[{}, {}] {what} {}, within planner.clearance_m = {} m",
                        Short(p.x),
                        Short(p.y),
                        world.obstacle_ref(c.obstacle),
                        Short(clearance)
                    ),
                ));
            }
        }
        body_is_clear_at_start(&world, start, &self.leaders)?;
        Ok((world, start, goal))
    }
}

/// The ladder at rest behind the head (before `leaders.init_perturbation_m`) must not reach
/// into an obstacle, nor hold one between its rails (the followers' domain): else the run
/// would end `collided` at its first step. Exact: a rail or rung touching an obstacle, or an
/// obstacle with a vertex inside the body.
fn body_is_clear_at_start(world: &World, start: Pose2, leaders: &LeadersConfig) -> Result<(), InvalidKey> {
    if world.obstacles().is_empty() {
        return Ok(());
    }
    let x = herd_core::ladder_rest_positions(leaders.count, start.position, start.heading_rad, leaders.spacing_m);
    let rows = x.len() / 2;
    // Rails (k → k + 2) and rungs (k → k + 1 in a row), 0-based leader indices.
    let rails = (0..x.len().saturating_sub(2)).map(|k| (k, k + 2));
    let rungs = (0..rows).map(|r| (2 * r, 2 * r + 1));
    let body = [x[0], x[1], x[x.len() - 1], x[x.len() - 2]];
    for (a, b) in rails.chain(rungs) {
        if let Some(o) = world.obstacles().iter().position(|o| o.segment_distance(x[a], x[b]) <= 0.0) {
            let what = world.obstacle_ref(o);
            return Err(body_error(
                leaders,
                &format!("the spring between leaders {} and {} touches {what}", a + 1, b + 1),
            ));
        }
    }
    if !herd_core::geom::is_strictly_convex_ccw(&body) {
        return Ok(());
    }
    for (o, obstacle) in world.obstacles().iter().enumerate() {
        if inside_convex(&body, obstacle.outline(8)[0]) {
            return Err(body_error(leaders, &format!("{} lies between its rails", world.obstacle_ref(o))));
        }
    }
    Ok(())
}

fn inside_convex(ccw: &[Vec2], p: Vec2) -> bool {
    (0..ccw.len()).all(|k| herd_core::geom::cross(ccw[(k + 1) % ccw.len()] - ccw[k], p - ccw[k]) > 0.0)
}

fn body_error(leaders: &LeadersConfig, what: &str) -> InvalidKey {
    InvalidKey::new(
        "start.position",
        format!(
            "the ladder at the start ({} leaders, {} m long behind the head, along start.heading_deg) is not clear: \
             {what}; move the start, turn it, or shorten the ladder (leaders.count)",
            leaders.count,
            Short((leaders.count / 2 - 1) as f64 * leaders.spacing_m)
        ),
    )
}

/// The largest scenario or batch file read, bytes (real ones are a few kB; this keeps
/// `/dev/zero` or a wrong path to a large file from filling the memory).
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// Reads a text input file of at most [`MAX_INPUT_BYTES`].
pub(crate) fn read_input(path: &Path) -> std::io::Result<String> {
    use std::io::Read as _;
    let mut text = String::new();
    std::fs::File::open(path)?.take(MAX_INPUT_BYTES + 1).read_to_string(&mut text)?;
    if text.len() as u64 > MAX_INPUT_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {} MiB, which no scenario or batch file is", MAX_INPUT_BYTES >> 20),
        ));
    }
    Ok(text)
}

/// Reads, parses, resolves and validates a scenario file (built-in planners and laws).
pub fn load_scenario(path: &Path) -> Result<LoadedScenario, ScenarioError> {
    load_scenario_with(path, &Registries::default())
}

/// [`load_scenario`] accepting the planner kinds and coverage laws of `registries`.
pub fn load_scenario_with(path: &Path, registries: &Registries) -> Result<LoadedScenario, ScenarioError> {
    let text = read_input(path).map_err(|source| ScenarioError::Read { path: path.to_owned(), source })?;
    parse_scenario_with(&text, path, registries)
}

/// Parses, resolves and validates scenario text; `origin` names it in messages and gives the
/// default run name.
pub fn parse_scenario(text: &str, origin: &Path) -> Result<LoadedScenario, ScenarioError> {
    parse_scenario_with(text, origin, &Registries::default())
}

/// [`parse_scenario`] accepting the planner kinds and coverage laws of `registries`.
pub fn parse_scenario_with(
    text: &str,
    origin: &Path,
    registries: &Registries,
) -> Result<LoadedScenario, ScenarioError> {
    // Where keys are is only needed for an error message.
    let index = || DocIndex::new(text);
    let mut config: Scenario = toml::from_str(text).map_err(|e| index().parse_error(origin, &e))?;
    config.resolve(origin);
    let (world, start, goal) = config.validate_with(registries).map_err(|InvalidKey { key, mut message }| {
        let (location, other) = index().locate_error(origin, &KeyPath::from_document_key(&key), &message);
        if let Some(other) = other {
            message.push_str(&format!(" (`{key}` is not set in this file; the place shown is `{other}`)"));
        }
        ScenarioError::Invalid { location, key, message }
    })?;
    Ok(LoadedScenario { origin: origin.to_owned(), config, world, start, goal })
}

/// [`parse_scenario_with`] on a TOML table (a batch run: the base scenario with overrides),
/// without writing and re-reading it as text. The errors are those of the text (the table is
/// serialised and parsed again only to word an error).
pub(crate) fn scenario_from_table(
    table: &toml::Table,
    origin: &Path,
    registries: &Registries,
) -> Result<LoadedScenario, ScenarioError> {
    let from_text = || {
        let text = toml::to_string(table).expect("a TOML table serialises");
        parse_scenario_with(&text, origin, registries)
    };
    let Ok(mut config) = toml::Value::Table(table.clone()).try_into::<Scenario>() else { return from_text() };
    config.resolve(origin);
    match config.validate_with(registries) {
        Ok((world, start, goal)) => Ok(LoadedScenario { origin: origin.to_owned(), config, world, start, goal }),
        Err(_) => from_text(),
    }
}

impl LoadedScenario {
    /// A validation error found after loading (e.g. by a layer at the start of a run) as a
    /// [`ScenarioError`] located in the scenario file: file, line and column of `key` (or of
    /// its nearest ancestor in the file), when the file can be read again.
    ///
    /// A key the file does not set (a default) is located at the first key named in the
    /// message that the file does set, and the message says so.
    pub fn invalid(&self, key: InvalidKey) -> ScenarioError {
        let InvalidKey { key, mut message } = key;
        let location = match read_input(&self.origin) {
            Ok(text) => {
                let (location, other) =
                    DocIndex::new(&text).locate_error(&self.origin, &KeyPath::from_document_key(&key), &message);
                if let Some(other) = other {
                    message.push_str(&format!(" (`{key}` is not set in this file; the place shown is `{other}`)"));
                }
                location
            }
            Err(_) => Location { path: self.origin.clone(), line_col: None },
        };
        ScenarioError::Invalid { location, key, message }
    }

    /// The resolved scenario as TOML, every default filled in.
    pub fn resolved_toml(&self) -> String {
        toml::to_string(&self.config).expect("a validated scenario always serialises")
    }

    /// The run folder `<output.dir>/<name>/`.
    pub fn default_run_dir(&self) -> PathBuf {
        self.config.output.dir.join(&self.config.name)
    }
}
