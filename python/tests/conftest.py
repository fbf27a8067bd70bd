"""What the tests share: the repository, the command line they compare against, reading its
outputs back exactly, comparing arrays bit for bit."""

from __future__ import annotations

import csv
import os
import secrets
import sqlite3
import subprocess
from pathlib import Path
from typing import Dict, List

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]

#: The environment of the tests' Ray cluster and of every driver of it, set here because Ray
#: reads it when first imported: a token of the session's own (Ray refuses a cluster without
#: one), a single-node cluster whose node address is 127.0.0.1 (otherwise Ray replaces
#: 127.0.0.1 by the machine's own address, and a driver looks for its node there), no usage
#: reports.
RAY_ENV = {
    "RAY_AUTH_TOKEN": secrets.token_hex(32),
    "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",
    "RAY_USAGE_STATS_ENABLED": "0",
}
os.environ.update(RAY_ENV)


def _cli_path() -> Path:
    given = os.environ.get("ECHELON_CLI")
    if given:
        return Path(given)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "release" / "echelon"


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def cli() -> Path:
    """The release `echelon` (scripts/test-python.sh builds it and sets ECHELON_CLI)."""
    path = _cli_path()
    if not path.is_file():
        pytest.fail(f"no echelon binary at {path}: run scripts/test-python.sh (or set ECHELON_CLI)")
    return path


def run_cli(cli: Path, *args: object, timeout: float = 300, cwd=None) -> subprocess.CompletedProcess:
    """`echelon ARGS…`, its output captured; never left running past `timeout`."""
    return subprocess.run(
        [str(cli), *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
    )


def read_csv(path: Path) -> Dict[str, np.ndarray]:
    """timeseries.csv as columns, every number read back to the exact f64 it was written
    from (Python's float() is correctly rounded; the CSV holds shortest round-trip forms)."""
    with open(path, newline="") as f:
        rows = csv.reader(f)
        header = next(rows)
        cells: List[List[str]] = [[] for _ in header]
        for row in rows:
            for c, v in zip(cells, row):
                c.append(v)
    out = {}
    for name, values in zip(header, cells):
        if name == "agent":
            out[name] = np.array([int(v) for v in values], dtype=np.int64)
        else:
            out[name] = np.array([float(v) for v in values], dtype=np.float64)
    return out


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two arrays hold the same values bit for bit (NaNs match any NaN: a text file
    keeps no NaN payload)."""
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    if a.dtype.kind != "f":
        return bool(np.array_equal(a, b))
    nan = np.isnan(a)
    if not np.array_equal(nan, np.isnan(b)):
        return False
    return bool(np.array_equal(a[~nan].view(np.uint64), b[~nan].view(np.uint64)))


def assert_same_series(ours: Dict[str, np.ndarray], theirs: Dict[str, np.ndarray]) -> None:
    assert list(ours) == list(theirs)
    for name in theirs:
        assert same_bits(ours[name], theirs[name]), f"column {name} differs"


def store_rows(path: Path) -> dict:
    """A campaign store's content, every table in key order, without what differs between two
    sessions of the same campaign (each run's wall time)."""
    con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        return {
            "meta": con.execute("SELECT key, value FROM meta ORDER BY key").fetchall(),
            "points": con.execute('SELECT point, "values" FROM points ORDER BY point').fetchall(),
            "runs": con.execute(
                "SELECT run, point, replicate, seed, scenario_hash, status, reason, divergence,"
                ' "values" FROM runs ORDER BY run'
            ).fetchall(),
            "metrics": [
                (run, agent, metric, None if v is None else float(v).hex())
                for run, agent, metric, v in con.execute(
                    "SELECT run, agent, metric, value FROM metrics ORDER BY run, agent, metric"
                )
            ],
        }
    finally:
        con.close()
