"""Campaigns from Python (the local executor) are `echelon campaign run`'s: the same store, row
for row and bit for bit; a worker plans the same campaign without its files; a store missing
runs is resumed; exports are the command line's, byte for byte; errors are its messages."""

from __future__ import annotations

import shutil
import sqlite3
from pathlib import Path

import pytest
from conftest import run_cli, store_rows

import echelon
import echelon.campaign

#: Nine short runs: a factor axis over both trigger thresholds (and the robust gains that must
#: exceed them), three replicates with drawn
#: start headings, on a base scenario file of its own (relative to the campaign file).
CAMPAIGN = """
name = "small"
seed = 11
replicates = 3

[base]
scenario = "base.toml"
presets = ["robust"]
set = ["time.horizon=8"]

[[axes]]
key = ["trigger.yaw.gamma", "trigger.thrust.gamma", "controller.yaw_rate.robust_gain", "controller.speed.robust_gain"]
multiply = true
values = [0.5, 1.0, 2.0]

[[draws]]
key = "formation.followers[*].initial.psi"
distribution = "normal"
mean = 0.0
std = 0.05
relative = true

[metrics]
keys = ["bound.max_ratio_y", "tracking.iae_y", "events.heading.count", "settle.y"]
"""


def write_campaign(dir: Path, text: str = CAMPAIGN) -> Path:
    dir.mkdir(parents=True, exist_ok=True)
    (dir / "base.toml").write_text(echelon.default_scenario().replace("name = \"paper\"", "name = \"base\""))
    path = dir / "small.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def reference(tmp_path_factory, cli: Path):
    """The campaign run by the command line: (campaign file, its directory)."""
    root = tmp_path_factory.mktemp("campaign")
    spec = write_campaign(root / "spec")
    out = root / "cli"
    p = run_cli(cli, "campaign", "run", spec, "--out", out, "--jobs", "2", "-q")
    assert p.returncode == 0, p.stderr
    return spec, out


def test_the_local_executor_stores_what_the_command_line_stores(reference, tmp_path: Path) -> None:
    spec, cli_out = reference
    outcome = echelon.campaign.run(spec, tmp_path / "py", jobs=2)
    assert (outcome.total, outcome.stored, outcome.resumed_from) == (9, 9, 0)
    assert not outcome.interrupted and outcome.executor == "local"
    assert store_rows(tmp_path / "py" / "campaign.sqlite") == store_rows(cli_out / "campaign.sqlite")
    assert (tmp_path / "py" / "campaign.toml").read_text() == (cli_out / "campaign.toml").read_text()
    # Run again: nothing to do.
    again = echelon.campaign.run(spec, tmp_path / "py")
    assert (again.resumed_from, again.stored) == (9, 9)


def test_a_store_missing_runs_is_resumed(reference, tmp_path: Path) -> None:
    spec, cli_out = reference
    out = tmp_path / "resumed"
    shutil.copytree(cli_out, out)
    con = sqlite3.connect(out / "campaign.sqlite")
    with con:
        con.execute("DELETE FROM metrics WHERE run IN (1, 4, 8)")
        con.execute("DELETE FROM runs WHERE run IN (1, 4, 8)")
    con.close()
    outcome = echelon.campaign.run(spec, out)
    assert (outcome.resumed_from, outcome.stored) == (6, 9)
    assert store_rows(out / "campaign.sqlite") == store_rows(cli_out / "campaign.sqlite")


def test_a_worker_plans_the_campaign_without_its_files(reference, tmp_path: Path) -> None:
    """What a Ray task does, in this process: the campaign planned from the driver's portable
    form, after the campaign file and its base scenario are gone, flies the stored runs."""
    spec, cli_out = reference
    copy = tmp_path / "spec"
    shutil.copytree(spec.parent, copy)
    driver = echelon._echelon.Campaign(copy / "small.toml", tmp_path / "out")
    portable = driver.portable()
    shutil.rmtree(copy)
    flown = echelon.campaign.fly_batch(portable, [0, 5, 8])
    for r in flown:
        driver.record(r)
    want = store_rows(cli_out / "campaign.sqlite")
    got = store_rows(tmp_path / "out" / "campaign.sqlite")
    assert got["runs"] == [row for row in want["runs"] if row[0] in (0, 5, 8)]
    assert got["metrics"] == [row for row in want["metrics"] if row[0] in (0, 5, 8)]
    assert driver.pending() == [1, 2, 3, 4, 6, 7]
    # A worker with other code (or another campaign) refuses to fly.
    with pytest.raises(echelon.CampaignError, match="plans differently"):
        echelon._echelon.CampaignPlan({**portable, "code": "echelon 0.0.0 numerics 0"})
    with pytest.raises(ValueError, match="not a run of the campaign"):
        echelon._echelon.CampaignPlan(portable).fly([9])


def test_exports_are_the_command_lines(reference, tmp_path: Path, cli: Path) -> None:
    spec, cli_out = reference
    p = run_cli(cli, "campaign", "export", cli_out, "--out", tmp_path / "pq", "-q")
    assert p.returncode == 0, p.stderr
    p = run_cli(cli, "campaign", "export", cli_out, "--format", "csv", "--out", tmp_path / "csv", "-q")
    assert p.returncode == 0, p.stderr
    parquet = echelon.campaign.export(cli_out, tmp_path / "ours.parquet")
    assert Path(parquet).read_bytes() == (tmp_path / "pq" / "results.parquet").read_bytes()
    csv = echelon.campaign.export(cli_out, tmp_path / "ours.csv")
    assert Path(csv).read_text() == (tmp_path / "csv" / "results.csv").read_text()
    import pandas

    d = pandas.read_parquet(parquet)
    assert len(d) == 9 * 4  # a row per run and agent: the fleet and three followers
    assert d["value.trigger.yaw.gamma"].notna().all()
    # Default path: DIR/results.parquet.
    copy = tmp_path / "copy"
    shutil.copytree(cli_out, copy)
    assert echelon.campaign.export(copy) == str(copy / "results.parquet")
    with pytest.raises(OSError, match="holds no campaign store"):
        echelon.campaign.export(tmp_path)


def test_campaign_errors_are_the_command_lines(tmp_path: Path, cli: Path) -> None:
    spec = write_campaign(tmp_path / "bad", CAMPAIGN.replace("trigger.yaw.gamma", "trigger.yaw.gama"))
    p = run_cli(cli, "campaign", "run", spec, "--out", tmp_path / "o1", "-q")
    assert p.returncode == 2
    with pytest.raises(echelon.CampaignError) as info:
        echelon.campaign.run(spec, tmp_path / "o2")
    assert p.stderr == f"error: {info.value}\n"
    assert "axes[0]" in str(info.value) and "line " in str(info.value)
    # A directory of something else is refused unless forced.
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "notes.txt").write_text("mine")
    good = write_campaign(tmp_path / "good", CAMPAIGN.replace("replicates = 3", "replicates = 1"))
    with pytest.raises(echelon.CampaignError, match="notes.txt"):
        echelon.campaign.run(good, busy)
    assert echelon.campaign.run(good, busy, force=True).stored == 3
    # Another campaign in the same directory is refused unless force_new.
    other = write_campaign(tmp_path / "other", CAMPAIGN.replace("replicates = 3", "replicates = 2"))
    with pytest.raises(echelon.CampaignError, match="does not match"):
        echelon.campaign.run(other, busy)
    assert echelon.campaign.run(other, busy, force_new=True).stored == 6
    with pytest.raises(ValueError, match="executor"):
        echelon.campaign.run(good, busy, executor="spark")
    with pytest.raises(OSError, match="cannot read"):
        echelon.campaign.run(tmp_path / "none.toml", tmp_path / "o3")
