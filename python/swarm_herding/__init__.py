"""swarm_herding: leader-follower multi-robot navigation (Xu & Diaz-Mercado) from Python.

The classes are bindings of the same Rust ``herd_sim::Simulation`` the ``herd`` command line
drives, so a run stepped from Python is the run ``herd run`` makes::

    import swarm_herding as sh

    scenario = sh.Scenario.from_file("scenarios/paper.toml")
    sim = sh.Simulation(scenario.with_overrides({"leaders.stiffness": 20.0}))
    while sim.status is None:
        sim.step()
    print(sim.status, sim.metrics["coverage_error"])

    summary = sh.run("scenarios/paper.toml", "out/paper")   # the files of `herd run`
    tables = sh.load_run("out/paper")                       # followers.csv, metrics.csv, ...

See docs/python.md for the whole API.
"""

from __future__ import annotations

import csv
import importlib
import os
from typing import Any, Dict, List, Union

import numpy as np

from ._native import (
    RunEndedError,
    Scenario,
    ScenarioError,
    Simulation,
    SimulationError,
    __version__,
    run,
)

__all__ = [
    "RUN_TABLES",
    "RunEndedError",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "SimulationError",
    "__version__",
    "load_run",
    "run",
]

#: The CSV tables a run folder may hold (``herd run`` writes each when it applies).
RUN_TABLES = ("leaders", "followers", "metrics", "reference", "path", "paths", "replans", "obstacles")


def _column(values: List[str]) -> "np.ndarray[Any, Any]":
    """One CSV column as int64 if every value is a whole number, else float64, else str."""
    try:
        return np.array([int(v) for v in values], dtype=np.int64)
    except ValueError:
        pass
    try:
        return np.array([float(v) if v != "" else np.nan for v in values], dtype=np.float64)
    except ValueError:
        return np.array(values, dtype=str)


def _read_csv(path: str) -> Dict[str, "np.ndarray[Any, Any]"]:
    """A CSV file with a header row as a dict of column name to NumPy array."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: _column([r[i] for r in body]) for i, name in enumerate(header)}


def load_run(out_dir: Union[str, "os.PathLike[str]"]) -> Dict[str, Any]:
    """The tables of a run folder written by ``herd run`` or ``run()``.

    Returns a dict from table name (``leaders``, ``followers``, ``metrics``, ``reference``,
    ``path``, ``paths``, ``replans``, ``obstacles``: the files present, without ``.csv`` or
    ``.parquet``) to the table: a pandas DataFrame when pandas can be imported, else a dict of
    column name to NumPy array (int64 for whole-number columns, float64 for numbers, str
    otherwise). Column names are the files' (README, "Output columns"). Tables written as
    Parquet (``output.format = "parquet"``) are read with ``pandas.read_parquet`` (which needs
    pyarrow); without pandas they raise ImportError. Raises FileNotFoundError when the folder
    holds no summary.json (no complete run).
    """
    folder = os.fspath(out_dir)
    if not os.path.isfile(os.path.join(folder, "summary.json")):
        raise FileNotFoundError(f"{folder}: no summary.json, not a complete run folder")
    pd: Any
    try:
        pd = importlib.import_module("pandas")
    except ImportError:
        pd = None
    tables: Dict[str, Any] = {}
    for name in RUN_TABLES:
        path = os.path.join(folder, name + ".csv")
        if os.path.isfile(path):
            tables[name] = pd.read_csv(path) if pd is not None else _read_csv(path)
        parquet = os.path.join(folder, name + ".parquet")
        if os.path.isfile(parquet):
            if pd is None:
                raise ImportError(f"{parquet}: reading Parquet tables needs pandas and pyarrow")
            tables[name] = pd.read_parquet(parquet)
    return tables
