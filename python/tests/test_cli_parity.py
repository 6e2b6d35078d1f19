"""The bindings are the CLI's Simulation: same scenario and seed, same numbers and files."""

from __future__ import annotations

import csv
import filecmp
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import swarm_herding as sh
from conftest import REPO, SCENARIOS


def fixed(x: float, decimals: int = 6) -> float:
    """`x` as followers.csv prints it (herd_sim::format::fixed), read back."""
    return float(f"{x:.{decimals}f}")


def followers_rows(path: Path, t: str) -> list[dict[str, str]]:
    with open(path / "followers.csv", newline="") as f:
        return [r for r in csv.DictReader(f) if r["t"] == t]


def test_stepped_followers_equal_followers_csv_at_whole_seconds(paper_cli_run: Path) -> None:
    sim = sh.Simulation(sh.Scenario.from_file(SCENARIOS / "paper.toml"))
    for t in (1, 2, 5, 10):
        sim.run(until_s=float(t))
        assert sim.t == pytest.approx(t, abs=1e-12)
        rows = followers_rows(paper_cli_run, str(t))
        assert len(rows) == len(sim.followers) == 20
        p, v = sim.followers, sim.follower_velocities
        mesh, uv = sim.follower_mesh, sim.follower_virtual
        for i, r in enumerate(rows):
            assert int(r["id"]) == i + 1
            assert [float(r["x"]), float(r["y"])] == [fixed(p[i, 0]), fixed(p[i, 1])], (t, i)
            assert [float(r["vx"]), float(r["vy"])] == [fixed(v[i, 0]), fixed(v[i, 1])], (t, i)
            assert int(r["mesh"]) == mesh[i]
            assert [float(r["u"]), float(r["v"])] == [fixed(uv[i, 0]), fixed(uv[i, 1])], (t, i)


def test_leaders_and_metrics_equal_the_csv_files(paper_cli_run: Path) -> None:
    sim = sh.Simulation(sh.Scenario.from_file(SCENARIOS / "paper.toml"))
    sim.run(until_s=3.0)
    with open(paper_cli_run / "leaders.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["t"] == "3"]
    x = sim.leaders
    assert [(float(r["x"]), float(r["y"])) for r in rows] == [(fixed(a), fixed(b)) for a, b in x]
    with open(paper_cli_run / "metrics.csv", newline="") as f:
        row = next(r for r in csv.DictReader(f) if r["t"] == "3")
    m = sim.metrics
    assert set(m) == set(row)
    for k, text in row.items():
        assert float(text) == fixed(float(m[k]), 9), k


def test_module_run_writes_the_clis_files_byte_for_byte(paper_cli_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "py"
    summary = sh.run(str(SCENARIOS / "paper.toml"), out)
    assert summary["status"] == "goal_reached"
    cli_files = sorted(p.name for p in paper_cli_run.iterdir())
    assert sorted(p.name for p in out.iterdir()) == cli_files
    for name in cli_files:
        if name == ".herd.lock":
            continue  # the advisory lock file names the process that held it
        if name == "summary.json":
            a = json.loads((out / name).read_text())
            b = json.loads((paper_cli_run / name).read_text())
            a.pop("wall_time_s")
            b.pop("wall_time_s")
            assert a == b
            assert a == {k: v for k, v in summary.items() if k != "wall_time_s"}
        else:
            assert filecmp.cmp(out / name, paper_cli_run / name, shallow=False), name


def test_run_to_the_end_from_a_simulation_gives_the_summary_status(paper_cli_run: Path) -> None:
    summary = json.loads((paper_cli_run / "summary.json").read_text())
    sim = sh.Simulation(sh.Scenario.from_file(SCENARIOS / "paper.toml"))
    assert sim.run() == summary["status"]
    assert sim.reason == summary["reason"]
    assert sim.steps == summary["steps"]


def test_load_run_reads_the_tables(paper_cli_run: Path) -> None:
    tables = sh.load_run(paper_cli_run)
    assert {"leaders", "followers", "metrics", "path", "reference"} <= set(tables)
    followers = tables["followers"]
    assert list(followers.keys())[:4] == ["t", "id", "x", "y"]
    assert len(np.asarray(followers["x"])) == 20 * (len(np.asarray(tables["metrics"]["t"])))


def test_load_run_without_pandas_gives_numpy_columns(paper_cli_run: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` now raises ImportError
    tables = sh.load_run(paper_cli_run)
    f = tables["followers"]
    assert isinstance(f, dict)
    assert f["id"].dtype == np.int64 and f["x"].dtype == np.float64
    with pytest.raises(FileNotFoundError):
        sh.load_run(paper_cli_run / "nowhere")


@pytest.mark.parametrize("bad", ["bad_scenarios"])
def test_scenario_errors_have_the_clis_text(herd: Path, bad: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(REPO)
    cases = sorted((REPO / "tests" / bad).glob("*.toml"))
    assert cases, "tests/bad_scenarios holds the table of bad scenarios"
    checked = 0
    for path in cases:
        rel = os.path.relpath(path, REPO)
        cli = subprocess.run([str(herd), "check", rel], capture_output=True, text=True, cwd=REPO)
        if cli.returncode != 2:
            continue
        try:
            sh.Simulation(sh.Scenario.from_file(rel))
        except sh.ScenarioError as e:
            assert "error: " + str(e) == cli.stderr.strip(), rel
            checked += 1
        else:
            pytest.fail(f"{rel}: the CLI refuses it but the bindings did not")
    assert checked >= 5


def test_load_run_reads_parquet_tables_like_csv(herd: Path, tmp_path: Path) -> None:
    """`output.format = "parquet"`: the same tables, columns and rows as CSV (values at full
    precision where the CSV rounds to 6 or 9 decimals)."""
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    text = (SCENARIOS / "traffic.toml").read_text()
    runs: dict[str, dict[str, object]] = {}
    for fmt in ("csv", "parquet"):
        scenario = tmp_path / f"traffic-{fmt}.toml"
        scenario.write_text(text + f'\n[output]\nformat = "{fmt}"\nfigures = false\nreplay = false\n')
        out = tmp_path / fmt
        subprocess.run([str(herd), "run", str(scenario), "-o", str(out)], check=True, capture_output=True, cwd=REPO)
        runs[fmt] = sh.load_run(out)
    assert set(runs["csv"]) == set(runs["parquet"]) >= {"leaders", "followers", "metrics", "obstacles", "paths"}
    for name, table_obj in runs["csv"].items():
        table, pq = pd.DataFrame(table_obj), pd.DataFrame(runs["parquet"][name])
        assert list(table.columns) == list(pq.columns), name
        assert len(table) == len(pq), name
        for col in table.columns:
            if np.issubdtype(table[col].dtype, np.number):
                assert np.allclose(table[col].to_numpy(float), pq[col].to_numpy(float), rtol=0, atol=1e-6, equal_nan=True), (name, col)
