//! Steps a run one integration step at a time and prints, to stdout, the CSV `t,id,x,y` of
//! every follower at every whole simulated second (t = 0, 1, 2, …) until the run ends, then
//! `# status <status>` with the `summary.json` status string.
//!
//! The rows equal those of `followers.csv` written by `herd run SCENARIO` at the same times
//! (same numbers, same 6 decimals): both come from the same [`Simulation`].
//!
//! ```sh
//! cargo run --release --example step_by_step -- scenarios/paper.toml
//! ```

use herd_sim::format::{STATE_DECIMALS, TIME_DECIMALS, push_fixed};
use herd_sim::{Outcome, Simulation, load_scenario};
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let Some(path) = std::env::args_os().nth(1) else {
        eprintln!("usage: step_by_step SCENARIO");
        return ExitCode::from(2);
    };
    match run(path.as_ref()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(path: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    let scenario = load_scenario(path)?;
    let mut sim = Simulation::new(scenario)?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    writeln!(out, "t,id,x,y")?;
    print_followers(&mut out, &sim, 0.0)?;
    let mut second = 1.0;
    while !sim.is_finished() {
        // Step by step up to the next whole second (or the end of the run).
        while !sim.is_finished() && sim.time_s() < second - 0.5 * sim.dt_s() {
            sim.step()?;
        }
        let reached = (sim.time_s() - second).abs() < 0.5 * sim.dt_s();
        // A step that diverges ends the run before its state is recorded.
        if reached && !matches!(sim.outcome(), Some(Outcome::Diverged(_))) {
            print_followers(&mut out, &sim, second)?;
        }
        second += 1.0;
    }
    let status = sim.outcome().expect("the loop ends with the run").status();
    writeln!(out, "# status {}", status.as_str())?;
    out.flush()?;
    Ok(())
}

fn print_followers(out: &mut impl Write, sim: &Simulation, t_s: f64) -> std::io::Result<()> {
    let mut line = String::new();
    for (i, p) in sim.follower_positions().iter().enumerate() {
        line.clear();
        push_fixed(&mut line, t_s, TIME_DECIMALS);
        line.push_str(&format!(",{}", i + 1));
        for x in [p.x, p.y] {
            line.push(',');
            push_fixed(&mut line, x, STATE_DECIMALS);
        }
        writeln!(out, "{line}")?;
    }
    Ok(())
}
