"""The README's test command is the one CI runs, and it runs these tests."""

from __future__ import annotations

from conftest import REPO


def test_ci_runs_the_readmes_test_command() -> None:
    readme = (REPO / "README.md").read_text().splitlines()
    commands = [line for line in readme if line.startswith("cargo fmt --all --check")]
    assert len(commands) == 1, commands
    (command,) = commands
    ci = [line for line in (REPO / ".ci" / "run").read_text().splitlines() if line.strip()]
    assert ci[-1] == command
    assert command.endswith("cargo test --workspace && bash scripts/test-python.sh")
