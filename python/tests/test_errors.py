"""Invalid input raises ScenarioError with the command line's message, and with the field's
dotted path, line and column that message gives: every case of the Rust catalogue of bad
scenarios (crates/echelon/tests/bad_scenarios/), bad settings, dicts and text."""

from __future__ import annotations

import re
from pathlib import Path
from typing import List, Optional, Tuple

import pytest
from conftest import REPO, run_cli

import echelon

CATALOGUE = REPO / "crates" / "echelon" / "tests" / "bad_scenarios"
CASES = sorted(CATALOGUE.glob("*.toml"))


def lines(path: Path) -> List[str]:
    """A sidecar file's lines that are not blank or `#` comments (as bad_scenarios.rs reads)."""
    if not path.is_file():
        return []
    return [
        line.strip()
        for line in path.read_text().splitlines()
        if line.strip() and not line.strip().startswith("#")
    ]


def place(message: str) -> Tuple[Optional[str], Optional[int], Optional[int]]:
    """The field and place a message names, read by a regular expression (a second reading
    of the format, beside the library's own)."""
    m = re.search(
        r"invalid scenario field `([^`]+)`"
        r"(?: at line (\d+), column (\d+)| \(not set in the file; `[^`]+` is at line (\d+), column (\d+)\))?",
        message,
    )
    t = re.search(r"invalid TOML(?: at line (\d+), column (\d+))?", message)
    if m and (not t or m.start() < t.start()):
        line = m.group(2) or m.group(4)
        column = m.group(3) or m.group(5)
        return m.group(1), line and int(line), column and int(column)
    if t:
        return None, t.group(1) and int(t.group(1)), t.group(2) and int(t.group(2))
    return None, None, None


def test_the_catalogue_is_there() -> None:
    assert len(CASES) >= 30, CATALOGUE


@pytest.mark.parametrize("case", CASES, ids=[c.stem for c in CASES])
def test_every_bad_scenario_raises_the_command_lines_error(
    case: Path, cli: Path, tmp_path: Path
) -> None:
    args = lines(case.with_suffix(".args"))
    expected = lines(case.with_suffix(".expected"))
    p = run_cli(cli, "run", case, *args, "--out", tmp_path / "out")
    assert p.returncode == 2, p.stderr
    assert not (tmp_path / "out").exists()
    presets = [args[i + 1] for i, a in enumerate(args) if a == "--preset"]
    settings = [args[i + 1] for i, a in enumerate(args) if a == "--set"]
    assert len(args) == 2 * (len(presets) + len(settings)), f"{case.stem}: unhandled {args}"
    with pytest.raises(echelon.ScenarioError) as info:
        echelon.run(case, presets=presets, set=settings)
    e = info.value
    assert str(e) == e.message
    assert isinstance(e, ValueError)
    if any(a.startswith("--preset") for a in args):
        # clap, not the library, refuses an unknown --preset on the command line; the
        # package says the same things in the library's words.
        for name in presets:
            assert f"`{name}`" in e.message
        for hint in re.findall(r"a similar value exists: '([^']+)'", p.stderr):
            assert f"did you mean `{hint}`" in e.message
        assert e.path == "preset"
    else:
        assert p.stderr == f"error: {e.message}\n"
        for needle in expected:
            assert needle in e.message, needle
    assert (e.path, e.line, e.column) == place(e.message)
    # validate refuses it the same way.
    with pytest.raises(echelon.ScenarioError) as again:
        echelon.validate(case, presets=presets, set=settings)
    assert again.value.message == e.message


def test_most_catalogue_cases_are_located() -> None:
    """The place is not vacuous: most cases name a field and a line."""
    located = 0
    for case in CASES:
        try:
            echelon.validate(case)
        except echelon.ScenarioError as e:
            located += e.line is not None
    assert located >= len(CASES) // 2


def test_a_bad_setting_is_the_command_lines(cli: Path, tmp_path: Path) -> None:
    p = run_cli(cli, "run", "--set", "controller.guidance.k_y=-1", "--out", tmp_path / "o")
    assert p.returncode == 2
    for set_ in ({"controller.guidance.k_y": -1}, ["controller.guidance.k_y=-1"]):
        with pytest.raises(echelon.ScenarioError) as info:
            echelon.run(set=set_)
        assert p.stderr == f"error: {info.value}\n"
        assert info.value.path == "controller.guidance.k_y"
        assert info.value.line is None
    with pytest.raises(echelon.ScenarioError, match="is not KEY=VALUE"):
        echelon.run(set=["time.horizon"])
    with pytest.raises(echelon.ScenarioError, match="formation.followers"):
        echelon.run(set={"formation.followers[9].initial.x": 1.0})
    with pytest.raises(TypeError, match="one string"):
        echelon.run(set="time.horizon=1")
    with pytest.raises(TypeError, match="no TOML form"):
        echelon.run(set={"time.horizon": object()})


def test_a_bad_dict_or_text_names_the_field() -> None:
    with pytest.raises(echelon.ScenarioError) as info:
        echelon.run({"time": {"h": -0.01}})
    assert info.value.path == "time.h"
    assert info.value.message.startswith("scenario <dict>: ")
    with pytest.raises(echelon.ScenarioError) as info:
        echelon.run("[time]\nh = -0.01\n")
    e = info.value
    assert (e.path, e.line, e.column) == ("time.h", 2, 5)
    assert e.message.startswith("scenario <string>: invalid scenario field `time.h` at line 2")
    with pytest.raises(echelon.ScenarioError) as info:
        echelon.run("[time]\nhh = 1\n")
    assert "did you mean `h`" in info.value.message
    with pytest.raises(TypeError, match="a scenario is"):
        echelon.run(42)


def test_a_missing_file_is_an_io_error_as_on_the_command_line(cli: Path, tmp_path: Path) -> None:
    missing = tmp_path / "nowhere.toml"
    p = run_cli(cli, "run", missing, "--out", tmp_path / "o")
    assert p.returncode == 1
    with pytest.raises(FileNotFoundError) as info:
        echelon.run(missing)
    assert p.stderr == f"error: {info.value}\n"
