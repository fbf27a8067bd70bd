"""Echelon from Python: fault-tolerant, event-triggered formation control of UAV swarms.

A thin layer over the Rust library (the extension ``echelon._echelon``): a run from Python is
the run ``echelon run`` makes, bit for bit — the same scenario pipeline, presets and ``--set``
settings, the same engine, summary and time series.

    import echelon
    r = echelon.run(set={"time.horizon": 10})
    r.status                                   # 'completed'
    r.timeseries["e_y"]                        # NumPy arrays, one per column of timeseries.csv
    r.summary["agents"][0]["events"]["heading"]["count"]

Scenarios are given as ``None`` (the embedded paper scenario), a path, TOML text or a dict
(the scenario's TOML form). An invalid one raises :class:`ScenarioError` with the message the
command line prints; a run that diverges is a result (``status == "diverged"``), not an
exception. Runs release the GIL and stop on Ctrl-C. Campaigns: :mod:`echelon.campaign`.
"""

from __future__ import annotations

import json
import os
from typing import TYPE_CHECKING, Any, Dict, Iterable, List, Mapping, Optional, Union

from . import _echelon
from ._echelon import CampaignError, ScenarioError, __version__

if TYPE_CHECKING:  # pragma: no cover
    import numpy
    import pandas
    import polars

__all__ = [
    "CampaignError",
    "RunResult",
    "ScenarioError",
    "Scenario",
    "Settings",
    "__version__",
    "campaign",
    "columns",
    "default_scenario",
    "presets",
    "run",
    "validate",
]

#: A scenario: ``None`` for the embedded paper scenario, a path (``str`` or ``os.PathLike``),
#: TOML text (a ``str`` that is empty, spans lines or holds a ``=``) or a dict of its TOML form.
Scenario = Union[None, str, "os.PathLike[str]", Mapping[str, Any]]

#: Settings as ``--set`` takes them: a mapping of dotted keys to values
#: (``{"trigger.yaw.gamma": 0.2}``) or ``KEY=VALUE`` strings (``["time.horizon=60"]``).
Settings = Union[None, Mapping[str, Any], Iterable[str]]


class RunResult:
    """What a run produced: the contents of ``echelon run``'s three files.

    Attributes:
        status: ``"completed"`` or ``"diverged"`` (a numerical outcome, not an error).
        summary: summary.json as a dict (docs/outputs.md lists every key).
        summary_json: summary.json's text, byte for byte (without its final newline).
        scenario: the resolved scenario, scenario.toml's text; ``echelon.run(r.scenario)``
            repeats the run bit for bit.
        timeseries: timeseries.csv's columns as NumPy arrays, in its order: ``t`` (float64),
            ``agent`` (int64), then ``x``, ``y``, ``psi``, … ``thrust_event`` (float64), and
            with a ``[network]`` section ``age`` and ``formation_error``; one element per
            recorded step and agent, the values the CSV holds (:func:`columns` lists them).
    """

    __slots__ = ("status", "summary_json", "scenario", "timeseries", "_summary")

    def __init__(
        self,
        status: str,
        summary_json: str,
        scenario: str,
        timeseries: Dict[str, "numpy.ndarray"],
    ) -> None:
        self.status = status
        self.summary_json = summary_json
        self.scenario = scenario
        self.timeseries = timeseries
        self._summary: Optional[Dict[str, Any]] = None

    @property
    def summary(self) -> Dict[str, Any]:
        """summary.json as a dict (parsed once, on first use)."""
        if self._summary is None:
            self._summary = json.loads(self.summary_json)
        return self._summary

    @property
    def divergence(self) -> Optional[Dict[str, Any]]:
        """Where and why a diverged run stopped (``t``, ``agent``, ``signal``, ``value``,
        ``reason``), or None when it completed."""
        return self.summary["divergence"]

    def to_pandas(self) -> "pandas.DataFrame":
        """The time series as a pandas DataFrame (needs pandas)."""
        import pandas

        return pandas.DataFrame(self.timeseries)

    def to_polars(self) -> "polars.DataFrame":
        """The time series as a polars DataFrame (needs polars)."""
        import polars

        return polars.DataFrame(self.timeseries)

    def __repr__(self) -> str:
        rows = len(self.timeseries["t"]) if self.timeseries else 0
        name = self.summary.get("scenario", "?")
        return f"RunResult(scenario={name!r}, status={self.status!r}, rows={rows})"


def run(
    scenario: Scenario = None,
    presets: Union[str, Iterable[str]] = (),
    set: Settings = None,
    record_every: Optional[int] = None,
    record_agents: Optional[Iterable[int]] = None,
    threads: Optional[int] = None,
) -> RunResult:
    """Flies a scenario as ``echelon run`` does and returns its result.

    Args:
        scenario: ``None`` (the embedded paper scenario), a path, TOML text or a dict.
        presets: preset names applied in order (``echelon.presets()`` lists them), as
            ``--preset``.
        set: settings applied after the presets, as ``--set KEY=VALUE``: a dict of dotted keys
            to values (a ``str`` value is read as ``--set`` reads it) or ``KEY=VALUE`` strings.
        record_every: keep every k-th step in the time series (and the last), as
            ``--record-every``; None keeps the scenario's ``[record] every`` (1 unless it says
            otherwise).
        record_agents: keep only these agents' rows (vertex ids), as ``--record-agents``; None
            keeps the scenario's ``[record] agents`` (all unless it says otherwise).
        threads: threads stepping the agents (swarms of 64 or more are stepped in parallel);
            None uses one per core. Results are bit-identical for any number.

    Raises:
        ScenarioError: the scenario, a preset or a setting is invalid (the message names the
            field, its line and column, what is allowed).
        FileNotFoundError, OSError: the scenario file cannot be read.
        KeyboardInterrupt: Ctrl-C stopped the run (between two steps).
    """
    out = _echelon.run(
        scenario,
        presets,
        set,
        record_every,
        None if record_agents is None else list(record_agents),
        threads,
    )
    return RunResult(out["status"], out["summary_json"], out["scenario"], out["columns"])


def validate(
    scenario: Scenario = None,
    presets: Union[str, Iterable[str]] = (),
    set: Settings = None,
) -> str:
    """Loads and checks a scenario as ``echelon run`` does, without flying it.

    Returns the resolved scenario (scenario.toml's text). Raises :class:`ScenarioError` when it
    is invalid; the arguments are those of :func:`run`.
    """
    return _echelon.validate(scenario, presets, set)


def presets() -> Dict[str, str]:
    """The named presets with what each does, as ``echelon presets`` lists them."""
    return dict(_echelon.presets())


def default_scenario() -> str:
    """The embedded paper scenario's TOML text, as ``echelon default-scenario`` prints it."""
    return _echelon.default_scenario()


def columns(network: bool = False) -> List[str]:
    """The time series' column names in order: ``t``, ``agent``, then timeseries.csv's; a run
    with a ``[network]`` section (``network=True``) adds ``age`` and ``formation_error``."""
    return list(_echelon.columns(network))


from . import campaign  # noqa: E402  (uses the names above)
