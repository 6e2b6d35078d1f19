"""The Python examples run (briefly): examples/python/*.py."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO

EXAMPLES = REPO / "examples" / "python"


@pytest.mark.parametrize(("name", "args"), [("quickstart.py", ["--until-s", "1"]), ("own_controller.py", ["--until-s", "2"])])
def test_example_runs(name: str, args: list[str], tmp_path: Path) -> None:
    pytest.importorskip("numpy")
    extra = ["--out", str(tmp_path)] if name == "quickstart.py" else []
    done = subprocess.run([sys.executable, str(EXAMPLES / name), *args, *extra], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120)
    assert done.returncode == 0, done.stderr
    if name == "own_controller.py":
        assert "E_c ours" in done.stdout and "2.00" in done.stdout
    else:
        assert "t =  1.00 s" in done.stdout
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            return
        assert (tmp_path / "quickstart.png").is_file()
        try:
            import PIL  # noqa: F401
        except ImportError:
            return
        gif = (tmp_path / "quickstart.gif").read_bytes()
        assert gif[:6] in (b"GIF87a", b"GIF89a") and len(gif) > 1000
