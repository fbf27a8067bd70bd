"""Type stubs of the compiled extension ``echelon._echelon`` (crates/echelon-py).

The package ``echelon`` wraps these with its own signatures and docstrings; use those
(``echelon.run``, ``echelon.campaign.run``, …). python/tests/test_stubs.py checks that every
name and parameter here is the extension's.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Tuple, TypedDict, Union

import numpy

__version__: str

_Scenario = Union[None, str, os.PathLike[str], Mapping[str, Any]]
_Presets = Union[None, str, Iterable[str]]
_Settings = Union[None, Mapping[str, Any], Iterable[str]]
_Path = Union[str, os.PathLike[str]]

class ScenarioError(ValueError):
    """An invalid scenario, preset or setting, with the command line's message."""

    #: The message ``echelon run`` prints after ``error: `` (also ``str(e)``).
    message: str
    #: The dotted path of the field (``"controller.guidance.k_y"``), or None.
    path: Optional[str]
    #: The field's line in the scenario's text (1-based), or None when it is not in the text.
    line: Optional[int]
    #: The field's column in that line (1-based), or None.
    column: Optional[int]

class CampaignError(ValueError):
    """An invalid campaign file, or a campaign directory that cannot be used as given."""

class _Run(TypedDict):
    status: str
    summary_json: str
    scenario: str
    columns: Dict[str, numpy.ndarray]

def run(
    scenario: _Scenario = None,
    presets: _Presets = None,
    set: _Settings = None,
    record_every: Optional[int] = None,
    record_agents: Optional[List[int]] = None,
    threads: Optional[int] = None,
) -> _Run:
    """Flies a scenario as ``echelon run`` does (see ``echelon.run``)."""

def validate(
    scenario: _Scenario = None,
    presets: _Presets = None,
    set: _Settings = None,
    record_every: Optional[int] = None,
    record_agents: Optional[List[int]] = None,
) -> str:
    """Loads and checks a scenario; returns the resolved scenario.toml."""

def presets() -> List[Tuple[str, str]]:
    """The named presets with what each does, in ``echelon presets``' order."""

def default_scenario() -> str:
    """The embedded paper scenario's TOML."""

def columns(network: bool = False) -> List[str]:
    """The time series' column names in order (with a ``[network]`` section's, ``network``)."""

def export(dir: _Path, path: Optional[_Path] = None, format: Optional[str] = None) -> Path:
    """Writes a campaign store's results table (Parquet or CSV); returns the path written."""

class _Counts(TypedDict):
    total: int
    stored: int
    resumed_from: int
    diverged: int
    invalid: int
    interrupted: bool

class _Portable(TypedDict):
    text: str
    origin: str
    dir: Optional[Path]
    base_text: Optional[str]
    spec_hash: str
    code: str

class _FlownRun(TypedDict):
    run: int
    point: int
    replicate: int
    seed: int
    scenario_hash: str
    status: str
    reason: Optional[str]
    divergence: Optional[str]
    wall_s: float
    #: The run's axis values as JSON text.
    values: str
    metrics: List[Tuple[int, str, Optional[float]]]

class Campaign:
    """A campaign planned and its store open: the driver's side."""

    def __new__(
        cls,
        spec: _Path,
        out: Optional[_Path] = None,
        force_new: bool = False,
        force: bool = False,
    ) -> Campaign: ...
    @property
    def name(self) -> str:
        """The campaign's name."""
    @property
    def dir(self) -> Path:
        """The campaign's directory."""
    @property
    def total(self) -> int:
        """Runs of the campaign."""
    def pending(self) -> List[int]:
        """The runs not in the store yet, in order."""
    def run_local(self, jobs: Optional[int] = None) -> _Counts:
        """Flies every pending run on this process's cores and stores it."""
    def portable(self) -> _Portable:
        """What a worker needs to plan the same campaign without its files."""
    def record(self, run: Mapping[str, Any]) -> str:
        """Stores one run flown by ``CampaignPlan.fly``; returns its status."""
    def finish(self) -> None:
        """Writes campaign.toml into the campaign's directory."""

class CampaignPlan:
    """A campaign planned on a worker from a driver's ``Campaign.portable()``."""

    def __new__(cls, portable: Mapping[str, Any]) -> CampaignPlan: ...
    @property
    def total(self) -> int:
        """Runs of the campaign."""
    def fly(self, runs: Iterable[int]) -> List[_FlownRun]:
        """Flies runs by index (GIL released); a dict per run for ``Campaign.record``."""
