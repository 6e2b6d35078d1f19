//! How much memory a run will need, estimated from its scenario before anything is
//! allocated, and the memory this machine can give it.
//!
//! [`MemoryEstimate::for_run`] adds up the parts that grow with the scenario's numbers (the
//! followers, the leaders, the planner's grid and the recording kept for the figures and the
//! replay); [`MemoryEstimate::check`] refuses a run that would not fit, naming the keys that
//! make it large. [`Simulation`](crate::Simulation) checks before it plans, and `herd check`
//! and `herd run` both go through it, so a scenario that cannot fit is a clear error at
//! start, never an allocation failure (an abort) hours into a run.
//!
//! The per-item sizes are measured peaks (`/usr/bin/time -v`, `docs/PERFORMANCE.md`) rounded
//! up: 1.42 kB per follower measured for 10⁵–4·10⁵ followers, 17 B per robot per recorded
//! frame. The budget is, in this order: `HERD_MEMORY_BUDGET` (bytes, or with a suffix
//! `K`, `M`, `G`, `T`: powers of 1024), else the smaller of `MemAvailable` in `/proc/meminfo`
//! and the room left under the cgroup's `memory.max`; where neither can be read there is no
//! limit.

use crate::run::RunMode;
use crate::scenario::LoadedScenario;
use herd_core::InvalidKey;
use std::fmt;

/// Fixed part of every run (the program, the world, the reference, buffers), bytes.
const BASE_BYTES: f64 = 64.0 * MIB;
/// Per follower: state, Voronoi cells, triangulation, coverage buffers (measured 1.42 kB).
const FOLLOWER_BYTES: f64 = 1600.0;
/// Per leader: state, integrator buffers, meshes, monitor.
const LEADER_BYTES: f64 = 512.0;
/// Per cell of a built-in planner's occupancy grid: the mask and the search's cost, parent,
/// closed flag and heap entries.
const GRID_CELL_BYTES: f64 = 40.0;
/// Per robot per recorded frame (two f64 coordinates, measured 17 B with the vector headers).
const FRAME_ROBOT_BYTES: f64 = 18.0;
/// Per recorded frame: time, metrics sample, vector headers.
const FRAME_BYTES: f64 = 256.0;

const MIB: f64 = 1024.0 * 1024.0;

/// The planner kinds of [`herd_planner`] that rasterise the world at `planner.resolution_m`.
const GRID_PLANNERS: [&str; 3] = ["potential-field", "dijkstra", "a-star"];

/// One part of an estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryPart {
    /// What it is (`"followers"`, `"recording for figures and replay"`).
    pub what: &'static str,
    /// Bytes.
    pub bytes: f64,
    /// The scenario keys that size it, the first the one to change first.
    pub keys: &'static [&'static str],
    /// How many items (followers, frames, cells), for the message.
    pub items: f64,
}

/// The memory a run needs, by part.
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryEstimate {
    /// The parts, largest first.
    pub parts: Vec<MemoryPart>,
}

/// Bytes as a message prints them (`1.5 GiB`, `80 MiB`).
#[derive(Clone, Copy, Debug)]
pub struct Bytes(pub f64);

impl fmt::Display for Bytes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let units = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
        let mut x = self.0;
        let mut u = 0;
        while x >= 1024.0 && u + 1 < units.len() {
            x /= 1024.0;
            u += 1;
        }
        if !x.is_finite() || x >= 1024.0 {
            return write!(f, "{} B", herd_core::error::Short(self.0));
        }
        write!(f, "{} {}", herd_core::error::Short((x * 10.0).round() / 10.0), units[u])
    }
}

impl MemoryEstimate {
    /// The estimate for `scenario` run in `mode`; `outputs`: whether the run writes its
    /// output files (the recording for figures and replay is kept only then).
    /// `t_max_s`: the run's time limit when known (`sim.t_max_s = "auto"` is known only once
    /// the path is planned; without it the recording is left out).
    pub fn for_run(scenario: &LoadedScenario, mode: RunMode, outputs: bool, t_max_s: Option<f64>) -> Self {
        let cfg = &scenario.config;
        let followers = if mode == RunMode::Full { cfg.followers.count as f64 } else { 0.0 };
        let leaders = cfg.leaders.count as f64;
        let mut parts = vec![
            MemoryPart { what: "program and world", bytes: BASE_BYTES, keys: &[], items: 1.0 },
            MemoryPart {
                what: "followers",
                bytes: followers * FOLLOWER_BYTES,
                keys: &["followers.count"],
                items: followers,
            },
            MemoryPart { what: "leaders", bytes: leaders * LEADER_BYTES, keys: &["leaders.count"], items: leaders },
        ];
        if GRID_PLANNERS.contains(&cfg.planner.kind.as_str()) {
            let b = scenario.world.bounds();
            let r = cfg.planner.resolution_m;
            let cells = ((b.max.x - b.min.x) / r).ceil().max(1.0) * ((b.max.y - b.min.y) / r).ceil().max(1.0);
            parts.push(MemoryPart {
                what: "planner grid",
                bytes: cells * GRID_CELL_BYTES,
                keys: &["planner.resolution_m", "world.bounds"],
                items: cells,
            });
        }
        if let Some(t_max_s) = t_max_s.filter(|_| outputs && (cfg.output.figures || cfg.output.replay)) {
            let frames = (t_max_s / cfg.output.every_s).floor() + 1.0;
            parts.push(MemoryPart {
                what: "recording for the figures and the replay",
                bytes: frames * (FRAME_BYTES + FRAME_ROBOT_BYTES * (followers + leaders)),
                keys: &["output.every_s", "sim.t_max_s", "output.figures", "output.replay", "followers.count"],
                items: frames,
            });
        }
        parts.sort_by(|a, b| b.bytes.total_cmp(&a.bytes));
        Self { parts }
    }

    /// Total bytes.
    pub fn total_bytes(&self) -> f64 {
        self.parts.iter().map(|p| p.bytes).sum()
    }

    /// Fails unless the run fits in `budget_bytes`; the error is about the largest part's
    /// first key and names every key that sizes it.
    pub fn check(&self, budget_bytes: f64) -> Result<(), InvalidKey> {
        let total = self.total_bytes();
        if total <= budget_bytes || total.is_nan() {
            return Ok(());
        }
        let Some(big) = self.parts.iter().find(|p| !p.keys.is_empty()) else { return Ok(()) };
        let count =
            if big.items < 1e12 { format!("{:.0}", big.items) } else { herd_core::error::Short(big.items).to_string() };
        let items = match big.what {
            "followers" => format!("{count} followers"),
            "leaders" => format!("{count} leaders"),
            "planner grid" => format!("{count} cells"),
            _ => format!("{count} frames"),
        };
        let advice = match big.what {
            "followers" => "lower followers.count".to_owned(),
            "leaders" => "lower leaders.count".to_owned(),
            "planner grid" => "use a coarser planner.resolution_m (or smaller world.bounds)".to_owned(),
            _ => "record less often (a larger output.every_s), shorten sim.t_max_s, or set output.figures = false \
                  and output.replay = false (the CSV files are streamed and need no memory)"
                .to_owned(),
        };
        Err(InvalidKey::new(
            big.keys[0],
            format!(
                "the run would need about {} of memory, more than the {} available; the largest part is the {} \
                 ({items}, {}, sized by {}): {advice}",
                Bytes(total),
                Bytes(budget_bytes),
                big.what,
                Bytes(big.bytes),
                big.keys.join(", "),
            ),
        ))
    }
}

/// Why `HERD_MEMORY_BUDGET` could not be used.
#[derive(Debug, thiserror::Error)]
#[error("HERD_MEMORY_BUDGET = {value:?} is not a number of bytes (e.g. 512M, 8G, 1000000)")]
pub struct BudgetError {
    value: String,
}

/// The memory a run may use, bytes (see the module docs); `f64::INFINITY` when unknown.
pub fn memory_budget() -> Result<f64, BudgetError> {
    if let Ok(value) = std::env::var("HERD_MEMORY_BUDGET") {
        return parse_bytes(&value).ok_or(BudgetError { value });
    }
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        let line = t.lines().find(|l| l.starts_with("MemAvailable:"))?;
        Some(line.split_whitespace().nth(1)?.parse::<f64>().ok()? * 1024.0)
    });
    let cgroup = (|| {
        let max = std::fs::read_to_string("/sys/fs/cgroup/memory.max").ok()?;
        let max: f64 = max.trim().parse().ok()?;
        let used: f64 = std::fs::read_to_string("/sys/fs/cgroup/memory.current").ok()?.trim().parse().ok()?;
        Some((max - used).max(0.0))
    })();
    Ok(match (available, cgroup) {
        (Some(a), Some(c)) => a.min(c),
        (Some(a), None) => a,
        (None, Some(c)) => c,
        (None, None) => f64::INFINITY,
    })
}

/// `512M`, `8G`, `1.5G`, `1000000`: bytes (suffixes are powers of 1024, an optional `B`/`iB`).
fn parse_bytes(text: &str) -> Option<f64> {
    let t = text.trim();
    let t = t.strip_suffix("iB").or_else(|| t.strip_suffix('B')).unwrap_or(t);
    let (number, scale) = match t.char_indices().last()? {
        (i, 'K' | 'k') => (&t[..i], 1024f64),
        (i, 'M' | 'm') => (&t[..i], MIB),
        (i, 'G' | 'g') => (&t[..i], 1024.0 * MIB),
        (i, 'T' | 't') => (&t[..i], 1024.0 * 1024.0 * MIB),
        _ => (t, 1.0),
    };
    let x: f64 = number.trim().parse().ok()?;
    (x.is_finite() && x > 0.0).then_some(x * scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_parse_with_suffixes() {
        assert_eq!(parse_bytes("1000"), Some(1000.0));
        assert_eq!(parse_bytes("512M"), Some(512.0 * MIB));
        assert_eq!(parse_bytes("1.5G"), Some(1.5 * 1024.0 * MIB));
        assert_eq!(parse_bytes("2GiB"), Some(2.0 * 1024.0 * MIB));
        assert_eq!(parse_bytes("8 k"), Some(8192.0));
        for bad in ["", "G", "-1G", "nan", "1e400", "x1"] {
            assert_eq!(parse_bytes(bad), None, "{bad}");
        }
    }

    fn scenario(extra: &str) -> LoadedScenario {
        let text = format!(
            "[world]\nbounds = [[-2.0, -3.0], [12.0, 3.0]]\n[start]\nposition = [0.0, 0.0]\n[goal]\n\
             position = [10.0, 0.0]\n{extra}"
        );
        crate::parse_scenario(&text, "m.toml".as_ref()).unwrap()
    }

    #[test]
    fn the_estimate_adds_up_its_parts_and_names_the_largest() {
        let s = scenario("[followers]\ncount = 1000\n[sim]\nt_max_s = 10.0\n[output]\nevery_s = 0.01\n");
        let e = MemoryEstimate::for_run(&s, RunMode::Full, true, Some(10.0));
        let part = |what: &str| e.parts.iter().find(|p| p.what == what).map(|p| p.bytes);
        assert_eq!(part("followers"), Some(1000.0 * FOLLOWER_BYTES));
        // 1001 frames of 1010 robots; the potential-field default plans on a grid.
        let frames = 1001.0 * (FRAME_BYTES + FRAME_ROBOT_BYTES * 1010.0);
        assert_eq!(part("recording for the figures and the replay"), Some(frames));
        assert_eq!(part("planner grid"), Some(280.0 * 120.0 * GRID_CELL_BYTES));
        assert!((e.total_bytes() - e.parts.iter().map(|p| p.bytes).sum::<f64>()).abs() < 1e-6);
        assert!(e.parts.windows(2).all(|w| w[0].bytes >= w[1].bytes), "largest first");
        // Without output files nothing is recorded; leaders-only runs have no followers.
        let quiet = MemoryEstimate::for_run(&s, RunMode::LeadersOnly, false, Some(10.0));
        assert!(quiet.parts.iter().all(|p| p.what != "recording for the figures and the replay"));
        assert_eq!(quiet.parts.iter().find(|p| p.what == "followers").map(|p| p.bytes), Some(0.0));
        assert!(e.check(e.total_bytes()).is_ok());
        let err = e.check(e.total_bytes() / 2.0).unwrap_err();
        assert_eq!(err.key, "output.every_s", "{err}");
        assert!(err.message.contains("1001 frames") && err.message.contains("more than the"), "{err}");
        let err = MemoryEstimate::for_run(&scenario("[followers]\ncount = 10000000\n"), RunMode::Full, false, None)
            .check(1e9)
            .unwrap_err();
        assert_eq!(err.key, "followers.count", "{err}");
    }

    #[test]
    fn bytes_print_short() {
        assert_eq!(Bytes(512.0).to_string(), "512 B");
        assert_eq!(Bytes(1.5 * 1024.0 * MIB).to_string(), "1.5 GiB");
        assert_eq!(Bytes(80e9).to_string(), "74.5 GiB");
        assert_eq!(Bytes(1e300).to_string(), "1e300 B");
    }
}
