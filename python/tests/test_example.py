"""The notebook-style example runs as a user runs it (a fresh interpreter, a local Ray cluster
of its own), small: its figures are written and its campaign is stored and exported whole."""

from __future__ import annotations

import os
import struct
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO, RAY_ENV

pytest.importorskip("ray")
pytest.importorskip("matplotlib")
pd = pytest.importorskip("pandas")

EXAMPLE = REPO / "python" / "examples" / "paper_and_tradeoff.py"


def png_size(path: Path) -> tuple:
    """A PNG's width and height, from its signature and IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.mark.timeout(300)
def test_the_example_runs_and_draws_its_figures(tmp_path: Path) -> None:
    p = subprocess.run(
        [sys.executable, str(EXAMPLE), "--out", str(tmp_path), "--small"],
        capture_output=True,
        text=True,
        timeout=280,
        env={**os.environ, **RAY_ENV},
        cwd=tmp_path,
    )
    assert p.returncode == 0, p.stderr[-4000:]
    for name in ("paper_e_y.png", "trigger_tradeoff.png"):
        width, height = png_size(tmp_path / name)
        assert width >= 600 and height >= 300, (name, width, height)
    assert "executor='ray', total=6, stored=6" in p.stdout, p.stdout
    results = pd.read_parquet(tmp_path / "trigger_tradeoff" / "results.parquet")
    # 3 trigger factors × 2 starts, a row per run for the fleet and each of three followers.
    assert len(results) == 6 * 4 and set(results["status"]) == {"completed"}
    assert results["value.trigger.yaw.gamma"].nunique() == 3
