"""Runs from Python are the command line's runs: the same summary.json and scenario.toml, byte
for byte, and the same time series, bit for bit; a scenario given as a path, TOML text or a
dict is the same scenario; presets and the default scenario are the command line's."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_same_series, read_csv, run_cli, same_bits

import echelon


def cli_run(cli: Path, out: Path, *args: object):
    """`echelon run ARGS --out OUT -q`: (exit status, summary.json text, scenario.toml text,
    the time series read back)."""
    p = run_cli(cli, "run", *args, "--out", out, "-q")
    assert p.returncode in (0, 3), p.stderr
    return (
        p.returncode,
        (out / "summary.json").read_text(),
        (out / "scenario.toml").read_text(),
        read_csv(out / "timeseries.csv"),
    )


def assert_same_run(result: echelon.RunResult, cli_outputs) -> None:
    status, summary, scenario, series = cli_outputs
    assert result.summary_json + "\n" == summary
    assert result.scenario == scenario
    assert_same_series(result.timeseries, series)
    assert result.status == ("completed" if status == 0 else "diverged")


def test_the_wheel_is_what_is_tested() -> None:
    """The package imported is the installed wheel, not python/echelon without its extension."""
    assert "site-packages" in echelon.__file__, echelon.__file__
    assert echelon.__version__ == echelon._echelon.__version__


def test_the_paper_run_is_the_command_lines_bit_for_bit(cli: Path, tmp_path: Path) -> None:
    result = echelon.run()
    assert_same_run(result, cli_run(cli, tmp_path / "cli"))
    assert result.status == "completed"
    assert result.summary["scenario"] == "paper"
    assert result.divergence is None
    # Three followers, every step of 100 s at h = 0.01 (k = 0 … N).
    assert len(result.timeseries["t"]) == 3 * 10001
    assert list(result.timeseries) == echelon.columns()


def test_presets_settings_and_recording_options_are_the_command_lines(
    cli: Path, tmp_path: Path
) -> None:
    result = echelon.run(
        presets=["robust", "fault_late"],
        set={"trigger.yaw.gamma": 0.2, "controller.guidance.mode": "robust"},
        record_every=7,
        record_agents=[1, 3],
        threads=1,
    )
    assert_same_run(
        result,
        cli_run(
            cli,
            tmp_path / "cli",
            "--preset",
            "robust",
            "--preset",
            "fault_late",
            "--set",
            "trigger.yaw.gamma=0.2",
            "--set",
            "controller.guidance.mode=robust",
            "--record-every",
            "7",
            "--record-agents",
            "1,3",
        ),
    )
    assert set(result.timeseries["agent"].tolist()) == {1, 3}
    # Every 7th step and the final one: t = 0, 0.07, …, 99.96, then 100.
    t = np.unique(result.timeseries["t"])
    assert len(t) == 10000 // 7 + 2 and t[-1] == 100.0
    # KEY=VALUE strings are the same settings.
    again = echelon.run(
        presets="robust",
        set=["trigger.yaw.gamma=0.2"],
        record_every=50,
    )
    assert again.summary_json == echelon.run(
        presets=["robust"], set={"trigger.yaw.gamma": "0.2"}, record_every=50
    ).summary_json


def test_a_diverged_run_is_a_result_not_an_exception(cli: Path, tmp_path: Path) -> None:
    settings = {"time.horizon": 2, "divergence.max_position_error": 1.0}
    result = echelon.run(set=settings)
    assert result.status == "diverged"
    d = result.divergence
    assert d is not None and d["signal"] == "position_error" and d["agent"] >= 1
    # What was recorded up to the divergence is kept: the last rows are at its step.
    assert result.timeseries["t"][-1] <= d["t"]
    assert_same_run(
        result,
        cli_run(
            cli,
            tmp_path / "cli",
            "--set",
            "time.horizon=2",
            "--set",
            "divergence.max_position_error=1.0",
        ),
    )


def test_a_swarm_is_the_same_for_any_number_of_threads(cli: Path, tmp_path: Path) -> None:
    """80 followers are stepped in parallel chunks: 1, 2 and 3 threads and the command line
    give the same bits."""
    p = run_cli(
        cli,
        "run",
        "--agents",
        "80",
        "--formation",
        "grid",
        "--horizon",
        "3",
        "--record-every",
        "10",
        "--out",
        tmp_path / "swarm",
        "-q",
        "--threads",
        "2",
    )
    assert p.returncode == 0, p.stderr
    scenario = tmp_path / "swarm" / "scenario.toml"
    outputs = cli_run(cli, tmp_path / "replay", scenario)
    for threads in (1, 2, 3, None):
        result = echelon.run(scenario, threads=threads)
        assert_same_run(result, outputs)
    assert len(result.summary["agents"]) == 80
    with pytest.raises(ValueError, match="at least 1"):
        echelon.run(scenario, threads=0)


def test_the_fast_arithmetic_is_the_command_lines(cli: Path, tmp_path: Path) -> None:
    """`set={"engine.arithmetic": "fast"}` is `echelon run --fast`, bit for bit, on one thread
    and two (70 followers: 8 groups of eight and one of six), and is not the exact run."""
    args = ("--agents", "70", "--formation", "grid", "--horizon", "3", "--record-every", "10")
    outputs = cli_run(cli, tmp_path / "fast", *args, "--fast")
    assert '[engine]\narithmetic = "fast"' in outputs[2]
    settings = {"engine.arithmetic": "fast"}
    for threads in (1, 2):
        result = echelon.run(outputs[2], threads=threads)
        assert_same_run(result, outputs)
    exact = echelon.run(outputs[2], set={"engine.arithmetic": "exact"})
    assert exact.summary_json != result.summary_json
    assert '[engine]\narithmetic = "fast"' in echelon.validate(set=settings)


def test_a_path_toml_text_and_a_dict_are_the_same_scenario(tmp_path: Path) -> None:
    text = echelon.default_scenario().replace("horizon = 100.0", "horizon = 20.0")
    assert text != echelon.default_scenario()
    path = tmp_path / "short.toml"
    path.write_text(text)
    if sys.version_info >= (3, 11):
        import tomllib

        as_dict = tomllib.loads(text)
    else:  # pragma: no cover
        pytest.skip("tomllib needs Python 3.11")
    results = [
        echelon.run(str(path)),
        echelon.run(path),
        echelon.run(text),
        echelon.run(as_dict),
    ]
    first = results[0]
    assert first.summary["scenario"] == "paper+edited"
    assert first.summary["horizon"] == 20.0
    for r in results[1:]:
        assert r.summary_json == first.summary_json
        assert r.scenario == first.scenario
        assert_same_series(r.timeseries, first.timeseries)
    # The resolved scenario repeats the run, as scenario.toml does.
    again = echelon.run(first.scenario)
    assert again.summary_json == first.summary_json
    # validate gives the resolved scenario without flying it.
    assert echelon.validate(as_dict) == first.scenario


def test_presets_and_the_default_scenario_are_the_command_lines(cli: Path) -> None:
    listed = run_cli(cli, "presets").stdout.splitlines()
    ours = echelon.presets()
    assert [line.split()[0] for line in listed] == list(ours)
    for line, (name, description) in zip(listed, ours.items()):
        assert line.split(None, 1)[1].strip() == description, name
    assert run_cli(cli, "default-scenario").stdout == echelon.default_scenario()


def test_the_time_series_converts_to_pandas_and_polars() -> None:
    result = echelon.run(set={"time.horizon": 1})
    series = result.timeseries
    df = result.to_pandas()
    assert list(df.columns) == list(series)
    assert str(df["agent"].dtype) == "int64"
    assert same_bits(df["e_y"].to_numpy(), series["e_y"])
    pl = result.to_polars()
    assert pl.columns == list(series)
    assert same_bits(pl["tau_applied"].to_numpy(), series["tau_applied"])
    # The bound holds its closed form b(t) = 2 + 40 e^{-0.2 t} (the scenario's default).
    b = series["b_y"]
    t = series["t"]
    assert np.allclose(b, 2 + 40 * np.exp(-0.2 * t), rtol=1e-12)
    assert math.isclose(result.summary["h"], 0.01)
    assert "rows=303" in repr(result)


@pytest.mark.parametrize("name", ["network_delay_loss", "network_event_broadcast"])
def test_a_run_over_an_imperfect_network_is_the_command_lines(
    name: str, cli: Path, tmp_path: Path, repo: Path
) -> None:
    """The [network] section (random delays and losses drawn from the scenario's seed, dead
    reckoning, event-triggered broadcasting) flies the same bits from Python, its accounting
    in the summary and the age of information in the time series."""
    path = repo / "scenarios" / f"{name}.toml"
    result = echelon.run(path)
    assert_same_run(result, cli_run(cli, tmp_path / "cli", path))
    network = [a["network"] for a in result.summary["agents"] if a.get("network")]
    assert network, "no agent's network accounting in the summary"
    assert list(result.timeseries) == echelon.columns(network=True)
    assert echelon.columns(network=True)[-2:] == ["age", "formation_error"]
    assert np.isfinite(result.timeseries["age"]).all() and (result.timeseries["age"] > 0).any()
    # The section as a dict is the same scenario.
    if sys.version_info >= (3, 11):
        import tomllib

        as_dict = tomllib.loads(path.read_text())
        assert "network" in as_dict
        assert echelon.run(as_dict).summary_json == result.summary_json
