"""The Ray executor on a real local cluster (`ray start --head`, 2 CPUs, addressed on
127.0.0.1, started and stopped by these tests): its store is the local executor's, bit for bit;
a Ray worker killed mid-campaign loses nothing (its batch is sent again); a killed driver,
started again, resumes."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from pathlib import Path
from typing import List

import pytest
from conftest import RAY_ENV, store_rows

import echelon
import echelon.campaign

ray = pytest.importorskip("ray")

# A cluster that never answers fails its test within minutes instead of stalling CI.
pytestmark = pytest.mark.timeout(240)

#: 24 runs of about 50 ms each: long enough to kill a worker in the middle of a batch.
CAMPAIGN = """
name = "ray_small"
seed = 5
replicates = 8

[base]
presets = ["robust"]
set = ["time.horizon=400"]

[[axes]]
key = ["trigger.yaw.gamma", "trigger.thrust.gamma", "controller.yaw_rate.robust_gain", "controller.speed.robust_gain"]
multiply = true
values = [0.5, 1.0, 2.0]

[[draws]]
key = "formation.followers[*].initial.x"
distribution = "uniform"
low = -3.0
high = 3.0
relative = true
"""

def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def parent_of(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/stat") as f:
            # The command may hold spaces and parentheses: the fields follow the last ')'.
            return int(f.read().rsplit(")", 1)[1].split()[1])
    except (OSError, IndexError, ValueError):
        return 0


def descendants(root: int) -> List[int]:
    """The processes below `root` (by their parent links in /proc)."""
    parents = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            parents[int(entry)] = parent_of(int(entry))
    out, frontier = [], [root]
    while frontier:
        p = frontier.pop()
        children = [c for c, q in parents.items() if q == p]
        out.extend(children)
        frontier.extend(children)
    return out


def command(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


class Cluster:
    """A head node started by `ray start --head --block`, stopped by signalling that process
    (it stops everything it started), and any process of it left over killed by its id."""

    def __init__(self, venv_bin: Path, cpus: int = 2) -> None:
        self.port = free_port()
        self.address = f"127.0.0.1:{self.port}"
        self.temp = tempfile.mkdtemp(prefix="ray", dir="/tmp")  # short: Ray's socket paths
        self.log = open(Path(self.temp) / "head.log", "w")
        self.head = subprocess.Popen(
            [
                str(venv_bin / "ray"),
                "start",
                "--head",
                "--block",
                "--node-ip-address=127.0.0.1",
                f"--port={self.port}",
                f"--num-cpus={cpus}",
                "--include-dashboard=false",
                "--disable-usage-stats",
                f"--temp-dir={self.temp}",
            ],
            stdout=self.log,
            stderr=subprocess.STDOUT,
            env={**os.environ, **RAY_ENV},
            start_new_session=True,
        )
        deadline = time.monotonic() + 120
        while True:
            if self.head.poll() is not None:
                raise RuntimeError(f"ray start exited: {Path(self.temp, 'head.log').read_text()}")
            try:
                with socket.create_connection(("127.0.0.1", self.port), timeout=1):
                    break
            except OSError:
                if time.monotonic() > deadline:
                    raise RuntimeError("the Ray head did not open its port within 120 s")
                time.sleep(0.2)

    def workers_flying(self) -> List[int]:
        """The Ray workers running the campaign's task now."""
        return [p for p in descendants(self.head.pid) if command(p).startswith("ray::fly_batch")]

    def stop(self) -> None:
        left = descendants(self.head.pid)
        if self.head.poll() is None:
            self.head.send_signal(signal.SIGTERM)
            try:
                self.head.wait(timeout=60)
            except subprocess.TimeoutExpired:
                self.head.kill()
                self.head.wait(timeout=10)
        for pid in left:
            if "ray" in command(pid):  # still one of the cluster's, not a reused id
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
        self.log.close()
        shutil.rmtree(self.temp, ignore_errors=True)


@pytest.fixture(scope="module")
def cluster():
    assert os.environ["RAY_AUTH_TOKEN"] == RAY_ENV["RAY_AUTH_TOKEN"]
    c = Cluster(Path(sys.executable).parent)
    try:
        yield c
    finally:
        if ray.is_initialized():
            ray.shutdown()
        c.stop()


@pytest.fixture(scope="module")
def spec(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("ray_spec") / "ray_small.toml"
    path.write_text(CAMPAIGN)
    return path


@pytest.fixture(scope="module")
def local(spec: Path, tmp_path_factory) -> dict:
    """The campaign flown by the local executor: the rows every Ray session must store."""
    out = tmp_path_factory.mktemp("ray_local")
    outcome = echelon.campaign.run(spec, out, jobs=2)
    assert outcome.stored == outcome.total == 24
    return store_rows(out / "campaign.sqlite")


def test_the_ray_executor_stores_what_the_local_one_stores(
    cluster: Cluster, spec: Path, local: dict, tmp_path: Path
) -> None:
    outcome = echelon.campaign.run(
        spec, tmp_path / "ray", executor="ray", address=cluster.address, batch_size=3
    )
    assert (outcome.executor, outcome.total, outcome.stored, outcome.retried) == ("ray", 24, 24, 0)
    assert not outcome.interrupted
    assert store_rows(tmp_path / "ray" / "campaign.sqlite") == local
    # Again: everything is stored, nothing is sent.
    again = echelon.campaign.run(spec, tmp_path / "ray", executor="ray", address=cluster.address)
    assert (again.resumed_from, again.stored) == (24, 24)


def test_a_worker_killed_mid_campaign_loses_nothing(
    cluster: Cluster, spec: Path, local: dict, tmp_path: Path
) -> None:
    killed: List[int] = []
    done = threading.Event()

    def kill_one_worker() -> None:
        deadline = time.monotonic() + 120
        while not done.is_set() and time.monotonic() < deadline:
            flying = cluster.workers_flying()
            if flying:
                os.kill(flying[0], signal.SIGKILL)
                killed.append(flying[0])
                return
            time.sleep(0.005)

    killer = threading.Thread(target=kill_one_worker)
    killer.start()
    try:
        outcome = echelon.campaign.run(
            spec, tmp_path / "ray", executor="ray", address=cluster.address, batch_size=4
        )
    finally:
        done.set()
        killer.join(timeout=30)
    assert killed, "no worker was seen flying a batch"
    assert outcome.retried >= 1, "the killed worker's batch was not sent again"
    assert outcome.stored == 24
    assert store_rows(tmp_path / "ray" / "campaign.sqlite") == local


def stored(store: Path) -> int:
    if not store.exists():
        return 0
    try:
        con = sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=5)
        try:
            return con.execute("SELECT count(*) FROM runs").fetchone()[0]
        finally:
            con.close()
    except sqlite3.Error:
        return 0


def test_a_killed_driver_started_again_resumes(
    cluster: Cluster, spec: Path, local: dict, tmp_path: Path
) -> None:
    out = tmp_path / "ray"
    driver = subprocess.Popen(
        [
            sys.executable,
            "-c",
            textwrap.dedent(
                f"""
                import echelon.campaign
                echelon.campaign.run({str(spec)!r}, {str(out)!r}, executor="ray",
                                     address={cluster.address!r}, batch_size=1)
                """
            ),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env={**os.environ, **RAY_ENV},
    )
    try:
        deadline = time.monotonic() + 120
        while stored(out / "campaign.sqlite") < 4:
            assert driver.poll() is None, driver.stderr.read().decode() if driver.stderr else ""
            assert time.monotonic() < deadline, "the driver stored nothing within 120 s"
            time.sleep(0.01)
        driver.send_signal(signal.SIGKILL)
        driver.wait(timeout=30)
    finally:
        if driver.poll() is None:
            driver.kill()
            driver.wait()
    before = stored(out / "campaign.sqlite")
    assert 4 <= before < 24, f"{before} runs stored when the driver was killed"
    outcome = echelon.campaign.run(spec, out, executor="ray", address=cluster.address)
    assert outcome.resumed_from == before
    assert outcome.stored == 24
    assert store_rows(out / "campaign.sqlite") == local
