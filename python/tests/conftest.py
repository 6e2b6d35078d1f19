"""Shared fixtures: the repository's scenarios and the `herd` binary to compare against."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "scenarios"


def herd_binary() -> Path | None:
    """`$HERD_BIN` (scripts/test sets it; an error if it is missing), else target/release/herd."""
    env = os.environ.get("HERD_BIN")
    if env:
        path = Path(env)
        if not path.is_file():
            raise FileNotFoundError(f"HERD_BIN={env} does not exist")
        return path
    path = REPO / "target" / "release" / "herd"
    return path if path.is_file() else None


@pytest.fixture(scope="session")
def herd() -> Path:
    """The `herd` CLI (build it with `cargo build --release`)."""
    path = herd_binary()
    if path is None:
        pytest.skip("no herd binary: run `cargo build --release` or set HERD_BIN")
    return path


@pytest.fixture(scope="session")
def paper_cli_run(herd: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`herd run scenarios/paper.toml -o DIR`, run once for the session."""
    out = tmp_path_factory.mktemp("cli") / "paper"
    subprocess.run([str(herd), "run", str(SCENARIOS / "paper.toml"), "-o", str(out)], check=True,
                   capture_output=True, cwd=REPO)
    return out
