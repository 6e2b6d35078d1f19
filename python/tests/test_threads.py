"""Long calls release the GIL; Ctrl-C stops them within 0.2 s."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import pytest

import swarm_herding as sh
from conftest import SCENARIOS

# 2 000 followers: each step takes long enough that a run lasts well beyond these tests' timers.
CROWD = SCENARIOS / "crowd.toml"


class Counter(threading.Thread):
    """Counts in Python as fast as it can until stopped: progress only while it has the GIL."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.count = 0
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.is_set():
            self.count += 1


def counts_during(call: object) -> tuple[int, float]:
    counter = Counter()
    counter.start()
    time.sleep(0.05)
    before = counter.count
    started = time.perf_counter()
    call()  # type: ignore[operator]
    elapsed = time.perf_counter() - started
    during = counter.count - before
    counter.stop.set()
    counter.join()
    return during, elapsed


def test_simulation_run_releases_the_gil() -> None:
    sim = sh.Simulation(sh.Scenario.from_file(CROWD))
    during, elapsed = counts_during(lambda: sim.run(until_s=4.0))
    assert elapsed > 0.1
    # Holding the GIL, the counter would advance only at the interpreter's switch interval
    # (every 5 ms at best, a few hundred counts); released, it counts millions per second.
    assert during > 20_000 * elapsed, (during, elapsed)


def test_module_run_and_step_release_the_gil(tmp_path: Path) -> None:
    scenario = sh.Scenario.from_file(CROWD).with_overrides({"sim.t_max_s": 3.0, "output.figures": False,
                                                            "output.replay": False})
    during, elapsed = counts_during(lambda: sh.run(scenario, tmp_path / "crowd"))
    assert elapsed > 0.1 and during > 20_000 * elapsed, (during, elapsed)
    sim = sh.Simulation(scenario)
    during, elapsed = counts_during(lambda: sim.step(3000))
    assert elapsed > 0.1 and during > 20_000 * elapsed, (during, elapsed)


def interrupt_after(delay_s: float, how: str) -> list[float]:
    """SIGINT to this process after `delay_s`, from a timer thread; returns [time sent]."""
    sent: list[float] = []

    def fire() -> None:
        sent.append(time.perf_counter())
        if how == "kill":
            os.kill(os.getpid(), signal.SIGINT)
        else:
            signal.raise_signal(signal.SIGINT)

    threading.Timer(delay_s, fire).start()
    return sent


@pytest.mark.parametrize("how", ["kill", "raise_signal"])
def test_ctrl_c_stops_simulation_run_within_0_2_s(how: str) -> None:
    sim = sh.Simulation(sh.Scenario.from_file(CROWD))
    sent = interrupt_after(0.3, how)
    with pytest.raises(KeyboardInterrupt):
        sim.run()
    latency = time.perf_counter() - sent[0]
    assert latency < 0.2, latency
    # Still usable at the step reached.
    t = sim.t
    assert 0 < t < sim.t_max_s and sim.status is None
    sim.step()
    assert sim.t > t


def test_ctrl_c_stops_module_run_within_0_2_s(tmp_path: Path) -> None:
    out = tmp_path / "crowd"
    sent = interrupt_after(0.5, "kill")
    with pytest.raises(KeyboardInterrupt):
        sh.run(CROWD, out)
    latency = time.perf_counter() - sent[0]
    assert latency < 0.2, latency
    assert not (out / "summary.json").exists()  # an interrupted run leaves no summary
    # The folder is not left locked: the next run into it works.
    summary = sh.run(CROWD, out, overrides={"sim.t_max_s": 0.2, "output.figures": False, "output.replay": False})
    assert summary["status"] == "time_limit"


def test_a_second_thread_cannot_touch_a_running_simulation() -> None:
    sim = sh.Simulation(sh.Scenario.from_file(CROWD))
    seen: list[BaseException] = []
    done = threading.Event()

    def poke() -> None:
        while not done.is_set():
            try:
                sim.followers
            except RuntimeError as e:
                seen.append(e)
                return
            time.sleep(0.005)

    other = threading.Thread(target=poke)
    other.start()
    sim.run(until_s=4.0)
    done.set()
    other.join()
    assert seen and "borrowed" in str(seen[0])
    assert sim.followers.shape == (2000, 2)  # and the run itself is fine
