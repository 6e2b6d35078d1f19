"""Benchmark of the bindings against the `herd` CLI (figures for docs/PERFORMANCE.md).

    python python/benches/bench.py [--herd target/release/herd] [--repeat 5]

Measures, on this machine:
- on scenarios/paper.toml and scenarios/crowd.toml, medians: `Simulation.run()` to the end
  (no files) vs `herd bench`'s wall_time_s (the run loop, writing the CSVs); and the whole
  run with its files, figures and replay off: `swarm_herding.run()` vs a `herd run` process;
- `step()` per-call overhead: the time of `sim.step()` from Python minus the core's own time
  of the same steps (`Simulation.run()` over as many steps, one call), paper scenario;
- reading `followers` (N = 20 000, scenarios/crowd-20k.toml, 0.05 s simulated).
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import tempfile
import time
from pathlib import Path
from typing import List, Optional

import swarm_herding as sh

REPO = Path(__file__).resolve().parents[2]


def cli_wall_s(herd: str, scenario: Path, repeat: int) -> float:
    out = subprocess.run([herd, "bench", str(scenario), "--repeat", str(repeat)], check=True, capture_output=True,
                         text=True).stdout
    walls = [float(w) for w in re.findall(r"run \d+: .*wall_time_s=([0-9.]+)", out)]
    return statistics.median(walls)


def py_wall_s(scenario: Path, repeat: int) -> float:
    base = sh.Scenario.from_file(scenario)
    walls = []
    for _ in range(repeat):
        sim = sh.Simulation(base)  # planning and set-up are not in wall_time_s either
        started = time.perf_counter()
        sim.run()
        walls.append(time.perf_counter() - started)
    return statistics.median(walls)


def end_to_end_s(herd: str, scenario: Path, repeat: int, tmp: Path) -> tuple[float, float]:
    """`herd run --no-figures --no-replay` (a process: start, load, plan, run, write) vs
    `swarm_herding.run()` with figures and replay off (load, plan, run, write)."""
    cli, py = [], []
    for i in range(repeat):
        started = time.perf_counter()
        subprocess.run([herd, "run", str(scenario), "-o", str(tmp / f"cli{i}"), "--no-figures", "--no-replay"],
                       check=True, capture_output=True)
        cli.append(time.perf_counter() - started)
        started = time.perf_counter()
        sh.run(scenario, tmp / f"py{i}", overrides={"output.figures": False, "output.replay": False})
        py.append(time.perf_counter() - started)
    return statistics.median(cli), statistics.median(py)


def step_overhead_us(steps: int = 20_000) -> tuple[float, float]:
    base = sh.Scenario.from_file(REPO / "scenarios" / "paper.toml")
    per_call, per_step = [], []
    for _ in range(5):
        a, b = sh.Simulation(base), sh.Simulation(base)
        started = time.perf_counter()
        for _ in range(steps):
            a.step()
        per_call.append((time.perf_counter() - started) / steps)
        started = time.perf_counter()
        b.step(steps)
        per_step.append((time.perf_counter() - started) / steps)
    call, step = statistics.median(per_call), statistics.median(per_step)
    return call * 1e6, (call - step) * 1e6


def read_followers_us(reads: int = 2000) -> float:
    base = sh.Scenario.from_file(REPO / "scenarios" / "crowd-20k.toml").with_overrides({"sim.t_max_s": 0.05})
    sim = sh.Simulation(base)
    sim.step(10)
    assert sim.followers.shape == (20_000, 2)
    times = []
    for _ in range(5):
        started = time.perf_counter()
        for _ in range(reads):
            sim.followers
        times.append((time.perf_counter() - started) / reads)
    return statistics.median(times) * 1e6


def main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--herd", default=str(REPO / "target" / "release" / "herd"))
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    for name in ("paper", "crowd"):
        path = REPO / "scenarios" / f"{name}.toml"
        cli = cli_wall_s(args.herd, path, args.repeat)
        py = py_wall_s(path, args.repeat)
        print(f"{name:6} run loop: herd bench wall_time_s {cli:.4f} s (writes the CSVs), Simulation.run() "
              f"{py:.4f} s (no files), ratio {py / cli:.3f} (median of {args.repeat})")
        with tempfile.TemporaryDirectory() as tmp:
            cli, py = end_to_end_s(args.herd, path, args.repeat, Path(tmp))
        print(f"{name:6} whole run with files: herd run {cli:.4f} s, swarm_herding.run() {py:.4f} s, "
              f"ratio {py / cli:.3f} (median of {args.repeat})")
    call, overhead = step_overhead_us()
    print(f"paper  step(): {call:.2f} µs per call, {overhead:.2f} µs above step(n) per step")
    print(f"crowd-20k followers (20 000 x 2): {read_followers_us():.1f} µs per read")


if __name__ == "__main__":
    main()
