//! `herd`: the swarm-herding command line.
//!
//! Exit codes: 0 success; 2 invalid input (a scenario or batch file that does not parse or
//! validate, bad command-line usage); 1 any other failure (no path found, a file that cannot
//! be written).

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use herd_sim::{RunMode, RunObserver, RunReport, ScenarioError, SimError, load_scenario, run_scenario};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `println!` that never panics: a closed stdout (e.g. `herd run … | head`) ends the output
/// quietly instead of aborting the program.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

/// `print!` that never panics (see [`outln`]).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout().lock(), $($arg)*);
    }};
}

#[derive(Debug, Parser)]
#[command(name = "herd", version, about = "Swarm herding: leader-follower multi-robot navigation (Xu & Diaz-Mercado)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Validate a scenario as `herd run` starts it (memory, plan, stability limit, initial
    /// state, t = 0) and print it with every default filled in; or validate a batch file (one
    /// with `base = ...`): expand it and check every run (or those of --shard) as `herd batch`
    /// does before it runs anything.
    Check {
        /// Scenario or batch file (TOML).
        scenario: PathBuf,
        /// For a batch file: check only slice K of N.
        #[arg(long, value_name = "K/N")]
        shard: Option<herd_sim::Shard>,
    },
    /// Layer 1 alone: plan the reference path, write path.csv and path.svg.
    Plan {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output folder (default: <output.dir>/<name>/).
        #[arg(short = 'o', long = "out")]
        out: Option<PathBuf>,
    },
    /// Layers 1 and 2 alone: the leaders follow the reference; writes leaders.csv, path.csv.
    Leaders {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output folder (default: <output.dir>/<name>/).
        #[arg(short = 'o', long = "out")]
        out: Option<PathBuf>,
    },
    /// The whole scheme: planner, leaders, followers; writes data, figures and the replay.
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output folder (default: <output.dir>/<name>/).
        #[arg(short = 'o', long = "out")]
        out: Option<PathBuf>,
        /// Do not write figures (overrides output.figures).
        #[arg(long)]
        no_figures: bool,
        /// Do not write replay.html (overrides output.replay).
        #[arg(long)]
        no_replay: bool,
    },
    /// Benchmark a scenario end to end (figures and replay off): real-time factor and peak
    /// memory. Prints one line per repeat and a median line.
    Bench {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// How many times to run it.
        #[arg(long, default_value_t = 3)]
        repeat: u32,
        /// Override sim.t_max_s (seconds), e.g. for a shorter benchmark of a large scenario.
        #[arg(long)]
        t_max_s: Option<f64>,
    },
    /// Redraw a finished run's figures and replay.html from its folder's files (no simulation;
    /// byte for byte what the run wrote, virtual.svg excepted), and optionally write an
    /// animated GIF of the run.
    Render {
        /// A run folder written by `herd run` (scenario.toml, summary.json and the tables).
        run_dir: PathBuf,
        /// Also write an animated GIF of the run here.
        #[arg(long, value_name = "FILE")]
        gif: Option<PathBuf>,
        /// GIF pictures per second of simulated time (0.1 to 50).
        #[arg(long, default_value_t = 10.0)]
        fps: f64,
        /// GIF width in pixels (160 to 2400).
        #[arg(long, value_name = "PX", default_value_t = 800)]
        width: u32,
    },
    /// Run a batch file: a parameter sweep times a list of seeds, plus explicit cases, in
    /// parallel, each run into OUT/runs/<id>/; then batch.csv, batch.json and sweep.svg.
    /// Re-running skips finished runs (resume); see docs/cluster.md.
    Batch(BatchArgs),
}

/// The most parallel runs `herd batch -j` accepts.
const MAX_JOBS: u32 = 1024;

#[derive(Debug, clap::Args)]
struct BatchArgs {
    /// Batch file (TOML).
    batch: PathBuf,
    /// Parallel runs (default: all cores).
    #[arg(short = 'j', long = "jobs", value_parser = clap::value_parser!(u32).range(1..=MAX_JOBS as i64))]
    jobs: Option<u32>,
    /// Output folder (default: out/<batch name>/).
    #[arg(short = 'o', long = "out")]
    out: Option<PathBuf>,
    /// Run only slice K of N (0 <= K < N, e.g. $SLURM_ARRAY_TASK_ID/N); batch.csv is then
    /// written by --merge.
    #[arg(long, value_name = "K/N")]
    shard: Option<herd_sim::Shard>,
    /// Run nothing: assemble batch.csv, batch.json and sweep.svg from the run folders of all
    /// shards; fails if any run is missing.
    #[arg(long, conflicts_with = "shard")]
    merge: bool,
}

/// Peak resident memory of this process so far (VmHWM), MiB; None where /proc is absent.
fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn bench(scenario: PathBuf, repeat: u32, t_max_s: Option<f64>) -> Result<()> {
    let mut loaded = load_scenario(&scenario)?;
    loaded.config.output.figures = false;
    loaded.config.output.replay = false;
    if let Some(t) = t_max_s {
        // The override goes through the scenario's own validation (sim.t_max_s, its step count).
        loaded.config.sim.t_max_s = herd_sim::scenario::TimeLimit::Seconds(t);
        loaded.config.validate().map_err(|e| {
            anyhow::Error::new(SimError::Invalid(e)).context(format!(
                "{}: --t-max-s {}",
                scenario.display(),
                herd_core::error::Short(t)
            ))
        })?;
    }
    let name = loaded.config.name.clone();
    let dir = std::env::temp_dir().join(format!("herd-bench-{}-{name}", std::process::id()));
    let mut rtfs = vec![];
    let mut walls = vec![];
    for i in 0..repeat.max(1) {
        let report =
            in_pool(|| run_scenario(&loaded, &dir, RunMode::Full, &mut ())).map_err(|e| located(&loaded, e))?;
        let s = &report.summary;
        let rtf = s.sim_time_s / s.wall_time_s.max(1e-9);
        outln!(
            "bench {name} run {i}: status={} sim_time_s={:.3} steps={} wall_time_s={:.4} real_time_factor={rtf:.1}",
            s.status.as_str(),
            s.sim_time_s,
            s.steps,
            s.wall_time_s
        );
        rtfs.push(rtf);
        walls.push(s.wall_time_s);
    }
    let _ = std::fs::remove_dir_all(&dir);
    rtfs.sort_by(f64::total_cmp);
    walls.sort_by(f64::total_cmp);
    let m = rtfs.len() / 2;
    outln!(
        "bench {name}: median wall_time_s={:.4} real_time_factor={:.1} peak_rss_mib={}",
        walls[m],
        rtfs[m],
        peak_rss_mib().map_or_else(|| "n/a".to_owned(), |v| format!("{v:.1}"))
    );
    Ok(())
}

/// A progress bar on a terminal; nothing when stderr is not one.
struct Progress {
    bar: Option<ProgressBar>,
    started: std::time::Instant,
}

impl Progress {
    fn new() -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            // Sized at the first report (an "auto" time limit is known once the path is planned).
            let bar = ProgressBar::new(1);
            bar.set_style(
                ProgressStyle::with_template("{spinner} [{bar:40}] t = {msg} {elapsed_precise} eta {eta}")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            bar
        });
        Self { bar, started: std::time::Instant::now() }
    }
}

/// Runs `op` on a thread of rayon's pool (the calling thread waits). The follower step's
/// parallel loops then go through the worker's own queue: called from outside the pool, rayon
/// would hand each of them over through its injector, which allocates (docs/ARCHITECTURE.md).
fn in_pool<R: Send>(op: impl FnOnce() -> R + Send) -> R {
    rayon::scope(|_| op())
}

impl RunObserver for Progress {
    fn progress(&mut self, t_s: f64, t_max_s: f64, steps: u64) {
        if let Some(bar) = &self.bar {
            let rate = steps as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
            bar.set_length((t_max_s * 1000.0).round().max(1.0) as u64);
            bar.set_position((t_s * 1000.0).round() as u64);
            bar.set_message(format!("{t_s:.2}/{t_max_s:.1} s, {rate:.0} steps/s"));
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

fn print_summary(report: &RunReport, dir: &Path) {
    let s = &report.summary;
    let m = &s.metrics;
    let opt = |x: Option<f64>| x.map_or_else(|| "-".to_owned(), |v| format!("{v:.4}"));
    outln!("run `{}`: {} ({})", s.name, s.status.as_str(), s.reason);
    outln!("  {:<28} {:>12}", "simulated time [s]", format!("{:.3}", s.sim_time_s));
    outln!("  {:<28} {:>12}", "steps", s.steps);
    outln!("  {:<28} {:>12}", "wall time [s]", format!("{:.3}", s.wall_time_s));
    outln!("  {:<28} {:>12}", "real-time factor", format!("{:.1}", s.sim_time_s / s.wall_time_s.max(1e-9)));
    outln!("  {:<28} {:>12}", "tracking error max [m]", format!("{:.4}", m.tracking_error_max_m));
    outln!("  {:<28} {:>12}", "tracking error final [m]", format!("{:.4}", m.tracking_error_final_m));
    outln!("  {:<28} {:>12}", "coverage error initial", opt(m.coverage_error_initial));
    outln!("  {:<28} {:>12}", "coverage error final", opt(m.coverage_error_final));
    outln!("  {:<28} {:>12}", "max strain (e* = 0.1716)", format!("{:.4}", m.max_strain));
    outln!("  {:<28} {:>12}", "min leader clearance [m]", opt(m.min_leader_clearance_m));
    outln!("  {:<28} {:>12}", "max followers outside", m.max_followers_outside);
    outln!("  {:<28} {:>12}", "max reference lag [m]", format!("{:.4}", m.reference_lag_max_m));
    outln!("  {:<28} {:>12}", "min follower clearance [m]", opt(m.min_follower_clearance_m));
    outln!("  {:<28} {:>12}", "max penetration [m]", format!("{:.4}", m.max_penetration_m));
    outln!("  (e* = 3 − 2√2, the Lemma's strain bound: while every spring's |strain| < e*, every mesh stays convex)");
    if m.strain_bound_exceeded {
        outln!(
            "warning: the largest strain {:.4} exceeded the Lemma's bound e* = 0.1716: mesh convexity was not \
             guaranteed (docs/MATH.md §3)",
            m.max_strain
        );
    }
    outln!("outputs in {}", dir.display());
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {}", error_chain(&err));
            let invalid_input = err.chain().any(|e| {
                e.downcast_ref::<ScenarioError>().is_some()
                    || matches!(e.downcast_ref::<SimError>(), Some(SimError::Invalid(_)))
            });
            if invalid_input { ExitCode::from(2) } else { ExitCode::from(1) }
        }
    }
}

/// The error and its causes, outermost first, joined by ": ". A cause whose text an outer
/// message already contains (library errors often embed their source) is not repeated.
fn error_chain(err: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in err.chain() {
        let msg = cause.to_string();
        if out.contains(&msg) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&msg);
    }
    out
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Check { scenario, shard } => {
            if is_batch_file(&scenario) {
                let registries = herd_sim::registry::Registries::default();
                let plan = herd_sim::load_batch_shard(&scenario, &registries, shard).map_err(batch_error)?;
                let of = shard.map_or_else(String::new, |s| format!(" (shard {s}: {} runs)", plan.runs.len()));
                outln!("batch `{}`: {} runs valid{of}", plan.name, plan.total);
                return Ok(());
            }
            if shard.is_some() {
                anyhow::bail!("{}: --shard is for batch files (with `base = ...`)", scenario.display());
            }
            let loaded = load_scenario(&scenario)?;
            // The same start-up as `herd run`: plan, build both layers (stability limit, initial
            // state), evaluate t = 0; no step, no output.
            in_pool(|| herd_sim::Simulation::builder(loaded.clone()).estimate_outputs(true).build())
                .map_err(|e| located(&loaded, e))?;
            out!("{}", loaded.resolved_toml());
            Ok(())
        }
        Command::Plan { scenario, out } => {
            let loaded = load_scenario(&scenario)?;
            let dir = out.unwrap_or_else(|| loaded.default_run_dir());
            let report = herd_sim::plan::run_plan(&loaded, &dir).with_context(|| {
                format!("{}: planning with planner.kind = {:?}", scenario.display(), loaded.config.planner.kind)
            })?;
            let path = report.planned.trajectory.path();
            outln!(
                "planned {:.2} m ({} grid points, {} waypoints), {:.1} s at {} m/s",
                path.length(),
                report.planned.grid_path.len(),
                report.planned.waypoints.len(),
                report.planned.trajectory.duration_s(),
                loaded.config.planner.speed_mps
            );
            for f in &report.files {
                outln!("wrote {}", f.display());
            }
            Ok(())
        }
        Command::Leaders { scenario, out } => simulate(scenario, out, RunMode::LeadersOnly, false, false),
        Command::Run { scenario, out, no_figures, no_replay } => {
            simulate(scenario, out, RunMode::Full, no_figures, no_replay)
        }
        Command::Bench { scenario, repeat, t_max_s } => bench(scenario, repeat, t_max_s),
        Command::Batch(args) => batch(args),
        Command::Render { run_dir, gif, fps, width } => {
            let request = gif.map(|path| herd_sim::render::GifRequest { path, fps, width_px: width });
            let report = herd_sim::render::render_run_dir(&run_dir, request.as_ref())?;
            for note in &report.notes {
                outln!("note: {note}");
            }
            for f in &report.files {
                outln!("wrote {}", f.display());
            }
            Ok(())
        }
    }
}

fn simulate(scenario: PathBuf, out: Option<PathBuf>, mode: RunMode, no_figures: bool, no_replay: bool) -> Result<()> {
    let mut loaded = load_scenario(&scenario)?;
    if mode == RunMode::LeadersOnly {
        loaded.config.output.figures = false;
        loaded.config.output.replay = false;
    }
    loaded.config.output.figures &= !no_figures;
    loaded.config.output.replay &= !no_replay;
    let dir = out.unwrap_or_else(|| loaded.default_run_dir());
    let mut progress = Progress::new();
    let report = in_pool(|| run_scenario(&loaded, &dir, mode, &mut progress)).map_err(|e| located(&loaded, e))?;
    drop(progress);
    print_summary(&report, &dir);
    Ok(())
}

/// Whether `path` is a batch file: TOML with a top-level `base` key. Anything unreadable or
/// unparsable is left to the scenario loader, which words the error.
fn is_batch_file(path: &Path) -> bool {
    std::fs::File::open(path)
        .and_then(|f| {
            let mut text = String::new();
            std::io::Read::read_to_string(&mut std::io::Read::take(f, 16 << 20), &mut text).map(|_| text)
        })
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .is_some_and(|t| t.contains_key("base"))
}

/// A run's error: a value the scenario set that a layer rejected at start-up is located in the
/// scenario file (file:line:column, key; exit status 2); anything else names the file.
fn located(loaded: &herd_sim::LoadedScenario, e: SimError) -> anyhow::Error {
    match e {
        SimError::Invalid(key) => anyhow::Error::new(loaded.invalid(key)),
        other => anyhow::Error::new(other).context(loaded.origin.display().to_string()),
    }
}

/// A batch error as an anyhow error; an invalid batch file keeps its `ScenarioError` in the
/// chain, so `main` exits with status 2.
fn batch_error(e: herd_sim::BatchError) -> anyhow::Error {
    match e {
        herd_sim::BatchError::Input(inner) => anyhow::Error::new(inner).context("invalid batch"),
        other => anyhow::Error::new(other),
    }
}

/// The batch progress bar (runs done, failed, ETA), on a terminal only.
struct BatchProgress {
    bar: Option<ProgressBar>,
    failed: std::sync::atomic::AtomicUsize,
    /// Runs complete: found on disk at the start, then each finished run (read by the
    /// Ctrl-C handler).
    complete: std::sync::Arc<std::sync::atomic::AtomicUsize>,
}

impl herd_sim::batch::BatchObserver for BatchProgress {
    fn start(&self, to_run: usize, already_done: usize) {
        self.complete.store(already_done, std::sync::atomic::Ordering::Relaxed);
        if already_done > 0 {
            outln!("{already_done} runs already complete, {to_run} to run");
        }
        if let Some(bar) = &self.bar {
            bar.set_length(to_run as u64);
            bar.set_message("failed 0");
            bar.reset_eta();
        }
    }

    fn finished(&self, run: &herd_sim::batch::BatchRun, outcome: &herd_sim::batch::RunOutcome) {
        use std::sync::atomic::Ordering;
        self.complete.fetch_add(1, Ordering::Relaxed);
        let failed = if let herd_sim::batch::RunOutcome::Failed(f) = outcome {
            let msg = format!("run {} (#{}) failed: {}", run.id, run.index + 1, f.error);
            match &self.bar {
                Some(bar) => bar.println(msg),
                None => eprintln!("{msg}"),
            }
            self.failed.fetch_add(1, Ordering::Relaxed) + 1
        } else {
            if self.bar.is_none() {
                // Not a terminal (a cluster log): one line per finished run.
                eprintln!("run {} (#{}) {}", run.id, run.index + 1, outcome.status());
            }
            self.failed.load(Ordering::Relaxed)
        };
        if let Some(bar) = &self.bar {
            bar.set_message(format!("failed {failed}"));
            bar.inc(1);
        }
    }
}

/// Ctrl-C (SIGINT, also SIGTERM) during a batch: clear the bar, say how many runs are
/// complete and that running the same command again resumes, exit 130. Runs in flight
/// stay incomplete (no `summary.json`) and are redone by the rerun.
fn on_interrupt(progress: &BatchProgress, selected: usize, batch: &Path, out: &Path, shard: Option<herd_sim::Shard>) {
    let complete = progress.complete.clone();
    let bar = progress.bar.clone();
    let shard = shard.map_or_else(String::new, |s| format!(" --shard {s}"));
    let rerun = format!("herd batch {}{shard} -o {}", batch.display(), out.display());
    let out = out.to_owned();
    // Only one handler per process; if another is set already, the default behaviour stays.
    let _ = ctrlc::set_handler(move || {
        if let Some(bar) = &bar {
            bar.finish_and_clear();
        }
        let done = complete.load(std::sync::atomic::Ordering::Relaxed);
        eprintln!(
            "interrupted: {done} of {selected} runs are complete in {}; the runs in progress were stopped and are \
             redone by a rerun. Run `{rerun}` to resume.",
            out.display()
        );
        std::process::exit(130);
    });
}

fn batch(args: BatchArgs) -> Result<()> {
    // A shard builds and validates only its own runs; --merge needs them all.
    let registries = herd_sim::registry::Registries::default();
    let plan = herd_sim::load_batch_shard(&args.batch, &registries, args.shard).map_err(batch_error)?;
    let out = args.out.unwrap_or_else(|| plan.default_out_dir());
    let report = if args.merge {
        herd_sim::merge_batch(&plan, &out).map_err(batch_error)?
    } else {
        let selected = plan.selected(args.shard).count();
        let shard = args.shard.map_or_else(String::new, |s| format!(", shard {s}"));
        outln!("batch `{}`: {} runs{shard} of {} into {}", plan.name, selected, plan.total, out.display());
        let progress = BatchProgress {
            bar: std::io::stderr().is_terminal().then(|| {
                let bar = ProgressBar::new(selected as u64);
                bar.set_style(
                    ProgressStyle::with_template(
                        "{spinner} [{bar:40}] {pos}/{len} runs, {msg}, {elapsed_precise} eta {eta}",
                    )
                    .expect("valid template")
                    .progress_chars("=> "),
                );
                bar
            }),
            failed: std::sync::atomic::AtomicUsize::new(0),
            complete: std::sync::Arc::default(),
        };
        on_interrupt(&progress, selected, &args.batch, &out, args.shard);
        let options = herd_sim::BatchOptions {
            jobs: args.jobs.map_or(0, |j| j as usize),
            shard: args.shard,
            ..herd_sim::BatchOptions::default()
        };
        let report = herd_sim::run_batch(&plan, &out, &options, &progress).map_err(batch_error);
        if let Some(bar) = &progress.bar {
            bar.finish_and_clear();
        }
        report?
    };
    let counts: Vec<String> = report.counts.iter().map(|(k, v)| format!("{k} {v}")).collect();
    outln!(
        "{} runs: {} (ran {}, skipped {} already complete)",
        report.total,
        counts.join(", "),
        report.ran,
        report.skipped
    );
    for f in &report.files {
        outln!("wrote {}", f.display());
    }
    if !report.missing.is_empty() {
        let shown: Vec<&str> = report.missing.iter().take(10).map(String::as_str).collect();
        let more = if report.missing.len() > 10 { ", ..." } else { "" };
        anyhow::bail!(
            "{}: {} of {} runs have no results in {} (missing: {}{more}); run the missing shards, then --merge again",
            args.batch.display(),
            report.missing.len(),
            report.total,
            out.join("runs").display(),
            shown.join(", ")
        );
    }
    Ok(())
}
