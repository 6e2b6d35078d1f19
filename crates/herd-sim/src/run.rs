//! The run loop: the whole scheme, step by step, with its stop conditions and recorder.
//!
//! Each step, data flows one way (STYLE pattern 6):
//! reference Γ(t) → leader step → domain → follower step (every `update_period_s`) →
//! metrics → recorder (every `every_s`). The leaders use semi-implicit Euler (or RK4); the
//! followers integrate their held world velocity with explicit Euler and recompute it from
//! the newest leader state every coverage period (zero-order hold, MATH §7).

use crate::output::{AtomicFile, ensure_dir, write_atomic};
use crate::plan::{plan, scene, write_path_csv};
use crate::summary::{RunStatus, RunSummary, SummaryMetrics};
use crate::{LoadedScenario, SimError};
use herd_core::rng::{Stream, seeded_stream};
use herd_core::{InvalidKey, LeaderDomain, ReferenceTrajectory, Vec2, World};
use herd_followers::{Coverage, FollowerError};
use herd_leaders::{LeaderError, LeaderNetwork};
use herd_render::{FigureSelection, MetricsSample, ReplayOptions, RunRecording, VirtualSnapshot};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which layers a run includes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunMode {
    /// Layers 1 and 2 (`herd leaders`): no followers.
    LeadersOnly,
    /// All three layers (`herd run`).
    Full,
}

/// Receives progress from a running simulation (the CLI draws a progress bar with it).
pub trait RunObserver {
    /// Called every few hundred steps with the simulated time reached.
    fn progress(&mut self, _t_s: f64, _t_max_s: f64, _steps: u64) {}
}

impl RunObserver for () {}

/// What a finished run produced.
#[derive(Debug)]
pub struct RunReport {
    /// `summary.json` as written.
    pub summary: RunSummary,
    /// The files written, in the order they were written.
    pub files: Vec<PathBuf>,
}

/// Number of steps between progress callbacks.
const PROGRESS_EVERY_STEPS: u64 = 250;

/// Formats `x` with at most `decimals` decimals, trailing zeros trimmed (deterministic).
fn fixed(x: f64, decimals: usize) -> String {
    let mut s = String::new();
    push_fixed(&mut s, x, decimals);
    s
}

/// Appends `x` formatted as by [`fixed`] to `line` (no allocation once `line` has grown).
fn push_fixed(line: &mut String, x: f64, decimals: usize) {
    use std::fmt::Write as _;
    if !x.is_finite() {
        line.push_str(if x.is_nan() {
            "nan"
        } else if x > 0.0 {
            "inf"
        } else {
            "-inf"
        });
        return;
    }
    let start = line.len();
    let _ = write!(line, "{x:.decimals$}");
    if line[start..].contains('.') {
        let trimmed = line[start..].trim_end_matches('0').trim_end_matches('.').len();
        line.truncate(start + trimmed);
    }
    if &line[start..] == "-0" {
        line.truncate(start);
        line.push('0');
    }
}

/// Appends `,id,a,b,…` (each value with [`DECIMALS`]).
fn push_row(line: &mut String, id: usize, values: &[f64]) {
    line.push(',');
    line.push_str(itoa::Buffer::new().format(id));
    for &x in values {
        line.push(',');
        push_fixed(line, x, DECIMALS);
    }
}

/// Decimals written for positions, velocities and virtual coordinates (1 µm, 1 µm/s).
const DECIMALS: usize = 6;

fn to_steps(period_s: f64, dt_s: f64) -> u64 {
    ((period_s / dt_s).round() as u64).max(1)
}

fn leader_error(e: LeaderError) -> SimError {
    match e {
        LeaderError::TimeStepTooLarge { .. } => SimError::Invalid(InvalidKey::new("sim.dt_s", e.to_string())),
        LeaderError::Config(k) => SimError::Invalid(k.within("leaders")),
        LeaderError::NonConvexMesh { .. } => {
            SimError::Invalid(InvalidKey::new("leaders.init_perturbation_m", format!("initial state rejected: {e}")))
        }
        other => SimError::Leaders(other),
    }
}

fn follower_error(e: FollowerError) -> SimError {
    match e {
        FollowerError::Config(k) => SimError::Invalid(k.within("followers")),
        other => SimError::Followers(other),
    }
}

/// Streaming CSV writers of one run.
struct Recorder {
    leaders: AtomicFile,
    followers: Option<AtomicFile>,
    metrics: AtomicFile,
    recording: Option<RunRecording>,
    rows: Vec<MetricsSample>,
    /// Reused buffer for one CSV line.
    line: String,
}

impl Recorder {
    fn write(file: &mut AtomicFile, f: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<(), SimError> {
        let result = f(file.writer());
        result.map_err(|e| SimError::Output(file.error(e)))
    }
}

/// Everything the loop tracks besides the layers' own state.
struct Tally {
    max_strain: f64,
    min_clearance: f64,
    max_outside: u64,
}

/// Runs `scenario` and writes every output into `out_dir`.
///
/// A diverged run is not an error: it ends with `status = "diverged"` and writes its outputs
/// up to the last recorded time. Errors are reserved for invalid input (`SimError::Invalid`),
/// planning failures and output that cannot be written; then no output file is left behind
/// half-written (each is written under a temporary name and renamed when complete).
pub fn run_scenario(
    scenario: &LoadedScenario,
    out_dir: &Path,
    mode: RunMode,
    observer: &mut dyn RunObserver,
) -> Result<RunReport, SimError> {
    let cfg = &scenario.config;
    let planned = plan(scenario)?;
    let trajectory = &planned.trajectory;
    let seed = cfg.sim.seed;
    let dt = cfg.sim.dt_s;

    let mut network = LeaderNetwork::new(&cfg.leaders, scenario.start, &mut seeded_stream(seed, Stream::LeaderInit))
        .map_err(leader_error)?;
    network.check_time_step(dt).map_err(leader_error)?;
    let mut coverage = match mode {
        RunMode::Full => Some(
            Coverage::new(&cfg.followers, &network, &mut seeded_stream(seed, Stream::FollowerInit))
                .map_err(follower_error)?,
        ),
        RunMode::LeadersOnly => None,
    };

    let total_steps = (cfg.sim.t_max_s / dt - 1e-9).ceil().max(1.0) as u64;
    let record_every = to_steps(cfg.output.every_s, dt);
    let update_every = to_steps(cfg.followers.update_period_s, dt);

    ensure_dir(out_dir)?;
    let want_recording = cfg.output.figures || cfg.output.replay;
    let mut rec = Recorder {
        leaders: AtomicFile::create(&out_dir.join("leaders.csv"))?,
        followers: match mode {
            RunMode::Full => Some(AtomicFile::create(&out_dir.join("followers.csv"))?),
            RunMode::LeadersOnly => None,
        },
        metrics: AtomicFile::create(&out_dir.join("metrics.csv"))?,
        recording: want_recording.then(|| {
            let spacing = network.spacing_m();
            let meshes = network.meshes().len() as f64;
            RunRecording::new(
                cfg.name.clone(),
                scene(scenario, trajectory.path()),
                network.leader_count(),
                coverage.as_ref().map_or(0, Coverage::len),
                (meshes * spacing, spacing),
                (total_steps / record_every + 1) as usize,
            )
        }),
        rows: Vec::new(),
        line: String::with_capacity(256),
    };
    Recorder::write(&mut rec.leaders, |w| writeln!(w, "t,id,x,y,vx,vy"))?;
    if let Some(f) = rec.followers.as_mut() {
        Recorder::write(f, |w| writeln!(w, "t,id,x,y,vx,vy,mesh,u,v"))?;
    }
    Recorder::write(&mut rec.metrics, |w| {
        writeln!(w, "t,tracking_error,coverage_error,max_strain,min_clearance,followers_outside")
    })?;

    let mut tally =
        Tally { max_strain: network.monitor().max_abs_strain(), min_clearance: f64::INFINITY, max_outside: 0 };
    tally.min_clearance = network.monitor().min_obstacle_distance_m();

    let wall = Instant::now();
    let mut status = RunStatus::TimeLimit;
    let mut reason = format!("t_max_s = {} s reached", cfg.sim.t_max_s);
    if let Some(c) = coverage.as_mut()
        && let Err(e) = c.update(&network)
    {
        status = RunStatus::Diverged;
        reason = format!("coverage update at t = 0 failed: {e}");
    }
    record(&mut rec, &scenario.world, 0, cfg.output.every_s, trajectory, &network, coverage.as_mut(), &mut tally)?;

    let mut steps = 0u64;
    if status != RunStatus::Diverged {
        for k in 1..=total_steps {
            let reference = trajectory.sample((k - 1) as f64 * dt);
            let stepped = network.step(&reference, &scenario.world, dt);
            steps = k;
            let monitor = network.monitor();
            tally.max_strain = tally.max_strain.max(monitor.max_abs_strain());
            tally.min_clearance = tally.min_clearance.min(monitor.min_obstacle_distance_m());
            let t = k as f64 * dt;
            let mut diverged: Option<String> = None;
            if let Err(e) = stepped {
                diverged = Some(format!("leader step {k} (t = {t:.3} s): {e}"));
            } else if monitor.max_abs_strain() > cfg.sim.abort_strain {
                diverged = Some(format!(
                    "strain {:.4} above sim.abort_strain = {} at step {k} (t = {t:.3} s)",
                    monitor.max_abs_strain(),
                    cfg.sim.abort_strain
                ));
            } else if let Some((h, area)) = monitor
                .mesh_signed_areas()
                .iter()
                .enumerate()
                .find(|(_, a)| a.is_nan() || **a <= 0.0)
                .map(|(h, a)| (h + 1, *a))
            {
                diverged =
                    Some(format!("mesh {h} turned inside out (signed area {area:.3e}) at step {k} (t = {t:.3} s)"));
            }
            if diverged.is_none()
                && let Some(c) = coverage.as_mut()
            {
                let moved = c
                    .advance(dt)
                    .and_then(|()| if k % update_every == 0 { c.update(&network).map(|_| ()) } else { Ok(()) });
                if let Err(e) = moved {
                    diverged = Some(format!("follower step {k} (t = {t:.3} s): {e}"));
                }
            }
            if let Some(why) = diverged {
                status = RunStatus::Diverged;
                reason = why;
                break;
            }
            if k % record_every == 0 {
                record(
                    &mut rec,
                    &scenario.world,
                    k / record_every,
                    cfg.output.every_s,
                    trajectory,
                    &network,
                    coverage.as_mut(),
                    &mut tally,
                )?;
            }
            let head = network.head_center();
            let slow = network.velocities().iter().all(|v| v.norm() < cfg.sim.goal_speed_mps);
            if slow && (head - scenario.goal).norm() <= cfg.goal.radius {
                status = RunStatus::GoalReached;
                reason = format!(
                    "head centre {:.3} m from the goal, every leader slower than {} m/s, at t = {t:.3} s",
                    (head - scenario.goal).norm(),
                    cfg.sim.goal_speed_mps
                );
                break;
            }
            if k % PROGRESS_EVERY_STEPS == 0 {
                observer.progress(t, cfg.sim.t_max_s, k);
            }
        }
    }
    let wall_time_s = wall.elapsed().as_secs_f64();
    observer.progress(steps as f64 * dt, cfg.sim.t_max_s, steps);

    // Final virtual-domain snapshot (Voronoi cells at the end) for virtual.svg.
    if let (Some(recording), Some(c)) = (rec.recording.as_mut(), coverage.as_mut())
        && c.evaluate(&network).is_ok()
    {
        let uv: Vec<Vec2> = c.locations().iter().map(|l| l.p_virtual).collect();
        let cells = (0..c.len()).map(|i| c.cell_virtual(i).to_vec()).collect();
        recording.final_virtual = Some(VirtualSnapshot { t_s: steps as f64 * dt, followers_uv: uv, cells });
    }

    let metrics = summarise(&rec.rows, &tally, coverage.is_some());
    let summary = RunSummary {
        name: cfg.name.clone(),
        status,
        reason,
        sim_time_s: steps as f64 * dt,
        steps,
        wall_time_s,
        seed,
        metrics,
    };

    // Commit: data first, figures next, summary.json last (its presence marks a complete run).
    let mut files = vec![rec.leaders.commit()?];
    if let Some(f) = rec.followers {
        files.push(f.commit()?);
    }
    files.push(rec.metrics.commit()?);
    let path_csv = out_dir.join("path.csv");
    write_path_csv(trajectory.path(), &path_csv)?;
    files.push(path_csv);
    let scenario_toml = out_dir.join("scenario.toml");
    write_atomic(&scenario_toml, scenario.resolved_toml().as_bytes())?;
    files.push(scenario_toml);
    if let Some(recording) = rec.recording.as_ref() {
        let selection = FigureSelection {
            figures: cfg.output.figures,
            virtual_view: coverage.is_some(),
            replay: cfg.output.replay.then(ReplayOptions::default),
        };
        files.extend(write_figures(recording, out_dir, &selection)?);
    }
    let summary_json = out_dir.join("summary.json");
    let mut text = serde_json::to_string_pretty(&summary).expect("summary serialises");
    text.push('\n');
    write_atomic(&summary_json, text.as_bytes())?;
    files.push(summary_json);
    Ok(RunReport { summary, files })
}

/// Writes one recorded row into every file (record index `j`, time `j·every_s`).
fn record(
    rec: &mut Recorder,
    world: &World,
    j: u64,
    every_s: f64,
    trajectory: &ReferenceTrajectory,
    network: &LeaderNetwork,
    coverage: Option<&mut Coverage>,
    tally: &mut Tally,
) -> Result<(), SimError> {
    let t = j as f64 * every_s;
    let t_str = fixed(t, 9);
    let positions = network.positions();
    let velocities = network.velocities();
    let line = &mut rec.line;
    Recorder::write(&mut rec.leaders, |w| {
        for (k, (p, v)) in positions.iter().zip(velocities).enumerate() {
            line.clear();
            line.push_str(&t_str);
            push_row(line, k + 1, &[p.x, p.y, v.x, v.y]);
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    })?;
    let tracking = trajectory.path().nearest(network.head_center()).1;
    let monitor = network.monitor();
    // The leaders' monitor sees obstacles only within their sensing range; the metric is the
    // true distance from every leader to every obstacle surface (+∞ without obstacles).
    let clearance = positions.iter().map(|p| world.distance(*p)).fold(f64::INFINITY, f64::min);
    tally.min_clearance = tally.min_clearance.min(clearance);
    let mut coverage_error = None;
    let mut outside = 0usize;
    let mut follower_positions: &[Vec2] = &[];
    if let Some(c) = coverage {
        // Metrics and locations from the state at t itself (not the last coverage update).
        match c.evaluate(network) {
            Ok(m) => {
                coverage_error = Some(m.e_c);
                outside = m.outside;
            }
            Err(_) => {
                c.locate_all(network).map_err(SimError::Followers)?;
            }
        }
        let file = rec.followers.as_mut().expect("full runs have followers.csv");
        let (pos, vel, loc) = (c.positions_world(), c.velocities_world(), c.locations());
        let line = &mut rec.line;
        Recorder::write(file, |w| {
            for (i, ((p, v), l)) in pos.iter().zip(vel).zip(loc).enumerate() {
                line.clear();
                line.push_str(&t_str);
                push_row(line, i + 1, &[p.x, p.y, v.x, v.y]);
                line.push(',');
                line.push_str(itoa::Buffer::new().format(l.mesh));
                for x in [l.p_virtual.x, l.p_virtual.y] {
                    line.push(',');
                    push_fixed(line, x, DECIMALS);
                }
                line.push('\n');
                w.write_all(line.as_bytes())?;
            }
            Ok(())
        })?;
        follower_positions = c.positions_world();
    }
    tally.max_outside = tally.max_outside.max(outside as u64);
    let sample = MetricsSample {
        t_s: t,
        tracking_error_m: tracking,
        coverage_error: coverage_error.unwrap_or(f64::NAN),
        max_strain: monitor.max_abs_strain(),
        min_clearance_m: clearance,
        followers_outside: outside,
    };
    let ce = coverage_error.map(|e| fixed(e, 9)).unwrap_or_default();
    Recorder::write(&mut rec.metrics, |w| {
        writeln!(
            w,
            "{t_str},{},{ce},{},{},{outside}",
            fixed(sample.tracking_error_m, 9),
            fixed(sample.max_strain, 9),
            fixed(sample.min_clearance_m, 9)
        )
    })?;
    if let Some(recording) = rec.recording.as_mut() {
        let reference = trajectory.sample(t).position;
        recording.push_frame(t, positions, follower_positions, Some(reference));
        recording.push_metrics(sample);
    }
    rec.rows.push(sample);
    Ok(())
}

fn summarise(rows: &[MetricsSample], tally: &Tally, with_followers: bool) -> SummaryMetrics {
    let tracking_max = rows.iter().map(|r| r.tracking_error_m).fold(0.0, f64::max);
    let first = rows.first();
    let last = rows.last();
    SummaryMetrics {
        tracking_error_max_m: tracking_max,
        tracking_error_final_m: last.map_or(0.0, |r| r.tracking_error_m),
        coverage_error_initial: first.filter(|_| with_followers).map(|r| r.coverage_error).filter(|e| e.is_finite()),
        coverage_error_final: last.filter(|_| with_followers).map(|r| r.coverage_error).filter(|e| e.is_finite()),
        max_strain: tally.max_strain,
        min_leader_clearance_m: tally.min_clearance.is_finite().then_some(tally.min_clearance),
        max_followers_outside: tally.max_outside,
    }
}

fn write_figures(
    recording: &RunRecording,
    out_dir: &Path,
    selection: &FigureSelection,
) -> Result<Vec<PathBuf>, SimError> {
    let rendered = herd_render::render_run_files(recording, selection).map_err(|e| SimError::Render(e.to_string()))?;
    let mut files = vec![];
    for file in rendered {
        let p = out_dir.join(file.name);
        write_atomic(&p, &file.bytes)?;
        files.push(p);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::fixed;

    #[test]
    fn fixed_formatting_is_exact_and_trimmed() {
        assert_eq!(fixed(0.15000000000000002, 9), "0.15");
        assert_eq!(fixed(3.0, 9), "3");
        assert_eq!(fixed(-0.0000001, 6), "0");
        assert_eq!(fixed(f64::INFINITY, 6), "inf");
        assert_eq!(fixed(12.3456789, 6), "12.345679");
        let mut line = String::from("0.05");
        super::push_row(&mut line, 12, &[1.5, -0.25]);
        assert_eq!(line, "0.05,12,1.5,-0.25");
    }
}
