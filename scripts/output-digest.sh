#!/usr/bin/env bash
# Runs every command whose outputs must not move by accident and prints one SHA-256 line per
# output file (relative path, hash). Compare two revisions by running it with each binary:
#
#   scripts/output-digest.sh target/release/echelon /tmp/digest-new > new.txt
#   diff old.txt new.txt
#
# Covered: `run` on the embedded scenario and with every preset, `compare`, `reproduce`
# (point mass), `fidelity`, a 1000-agent generated swarm and the example scenarios.
# Exit statuses are recorded too (a diverging configuration is an output like any other).
set -uo pipefail
bin=${1:?usage: output-digest.sh ECHELON_BINARY WORK_DIR}
work=${2:?usage: output-digest.sh ECHELON_BINARY WORK_DIR}
root=$(cd "$(dirname "$0")/.." && pwd)
rm -rf "$work"
mkdir -p "$work"
status() { echo "exit $1 $2" >>"$work/exit-status.txt"; }

"$bin" run --quiet --out "$work/run/default"; status $? run/default
for preset in $("$bin" presets | awk '{print $1}'); do
  "$bin" run --quiet --preset "$preset" --out "$work/run/$preset"; status $? "run/$preset"
done
"$bin" compare --quiet --out "$work/compare" >/dev/null; status $? compare
"$bin" reproduce --out "$work/reproduce" >/dev/null; status $? reproduce
"$bin" reproduce --plant fixed_wing --out "$work/reproduce_fw" >/dev/null; status $? reproduce_fw
"$bin" fidelity --quiet --out "$work/fidelity" >/dev/null; status $? fidelity
"$bin" run --quiet --agents 1000 --formation grid --graph nearest --desired-motion relayed \
  --horizon 20 --record-every 10 --record-agents 1,500,1000 --out "$work/swarm1000"
status $? swarm1000
for f in "$root"/scenarios/aircraft_*.toml; do
  name=$(basename "$f" .toml)
  "$bin" run --quiet --horizon 20 "$f" --out "$work/scenarios/$name"; status $? "scenarios/$name"
done
cd "$work" && find . -type f ! -name '*.partial' | LC_ALL=C sort | xargs sha256sum
