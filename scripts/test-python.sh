#!/usr/bin/env bash
# The Python package's tests (python/tests), the second half of the README's test command:
# a virtual environment with what python/requirements-test.txt pins (from PyPI), the release
# `echelon` the tests compare against, the wheel built by maturin and installed into it, then
# pytest. Extra arguments go to pytest (e.g. `-k ray`, `-x`).
#
#   ECHELON_VENV       the virtual environment (default target/python-venv, made if missing)
#   CARGO_TARGET_DIR   cargo's, as usual; the wheel goes to its wheels/
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
target=$(realpath -m "${CARGO_TARGET_DIR:-target}")
venv=${ECHELON_VENV:-$root/target/python-venv}
step() { printf '== test-python: %s (%ss)\n' "$1" "$SECONDS"; }

step "virtual environment $venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install --disable-pip-version-check -q -r python/requirements-test.txt

step "release build of the command line (the tests compare against it)"
cargo build --release -q -p echelon

step "the wheel (maturin), installed"
rm -rf "$target/wheels"
(cd python && "$venv/bin/maturin" build --release --out "$target/wheels")
"$venv/bin/pip" install --disable-pip-version-check -q --force-reinstall --no-deps "$target"/wheels/echelon-*.whl

step "pytest"
# pytest's own executable, not `python -m pytest`: the latter puts the working directory on
# sys.path, where python/echelon (without the compiled extension) could shadow the wheel.
ECHELON_CLI="$target/release/echelon" RAY_USAGE_STATS_ENABLED=0 "$venv/bin/pytest" python/tests "$@"
step "done"
