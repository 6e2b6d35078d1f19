//! Adds an output sink defined right here: at every recorded frame it prints `t` and the mean
//! follower speed (m/s) as CSV, and at the end `# status <status>`. No files are written.
//!
//! ```sh
//! cargo run --release --example custom_sink -- scenarios/paper.toml
//! ```

use herd_sim::sink::{Frame, RunEnd, Sink, SinkError};
use herd_sim::{Simulation, load_scenario};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Prints the mean follower speed of every recorded frame.
struct MeanSpeed<W: Write + Send> {
    out: W,
}

impl<W: Write + Send> Sink for MeanSpeed<W> {
    fn name(&self) -> &str {
        "mean-speed"
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), SinkError> {
        let Some(followers) = frame.followers else { return Ok(()) };
        let speeds = followers.velocities.iter().map(|v| v.norm());
        let mean = speeds.sum::<f64>() / followers.velocities.len() as f64;
        writeln!(self.out, "{},{mean:.6}", frame.t_text)?;
        Ok(())
    }

    fn finish(&mut self, end: &RunEnd<'_>) -> Result<Vec<PathBuf>, SinkError> {
        writeln!(self.out, "# status {}", end.summary.status.as_str())?;
        self.out.flush()?;
        Ok(Vec::new())
    }
}

fn main() -> ExitCode {
    let Some(path) = std::env::args_os().nth(1) else {
        eprintln!("usage: custom_sink SCENARIO");
        return ExitCode::from(2);
    };
    let result = (|| -> Result<(), Box<dyn std::error::Error>> {
        let scenario = load_scenario(path.as_ref())?;
        let out = std::io::BufWriter::new(std::io::stdout());
        println!("t,mean_speed_mps");
        let mut sim = Simulation::builder(scenario).sink(Box::new(MeanSpeed { out })).build()?;
        sim.run_to_end()?;
        sim.finish()?;
        Ok(())
    })();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
