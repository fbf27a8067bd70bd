#!/usr/bin/env bash
# Whole-process speed of the swarm engine (docs/performance.md, "Swarm scale"): a binary
# against a baseline binary (another commit's build) and two threads against one, on the
# workloads of the issue that set the targets:
#
#   point mass, 1 000 agents, 30 s (3·10⁶ agent-steps)     --threads 1 and 2
#   point mass, 10 000 agents, 3 s (3·10⁶ agent-steps)     --threads 1 and 2
#   point mass, 1 000 agents, 30 s, --threads 2 beside a busy loop pinned to the last core
#   6-DOF fixed wing, 1 000 agents, 10 s (10⁶ agent-steps) --threads 1 and 2
#
# Recording is off but for one agent (--record-every 100000 --record-agents 1), so the engine
# is what is timed. The two binaries run alternately, REPEATS times each (default 5); every
# row gives the median wall time of each and their ratio, and agent-steps per second.
#
#   cargo build --release -p echelon && cp target/release/echelon /tmp/echelon-new
#   git stash; cargo build --release -p echelon; cp target/release/echelon /tmp/echelon-old
#   bash scripts/engine-bench.sh /tmp/echelon-old /tmp/echelon-new
#
# Build both the same way: the workspace aligns loops (.cargo/config.toml), and a commit
# without that file builds unaligned unless RUSTFLAGS="-C llvm-args=-align-loops=64" is given.
#
# With one argument the binary is compared with itself (only the thread ratios then mean
# something). NEW_ARGS are added to the new binary's runs only, e.g. the fast arithmetic
# against the exact one of the same binary or of a baseline:
#
#   NEW_ARGS=--fast bash scripts/engine-bench.sh /tmp/echelon-old target/release/echelon
#
# BASE_ARGS are added to the baseline's runs only, e.g. two builds' fast arithmetic:
#
#   BASE_ARGS=--fast NEW_ARGS=--fast bash scripts/engine-bench.sh /tmp/echelon-old target/release/echelon
# Needs /usr/bin/time and taskset (util-linux) for the busy-core row.
set -euo pipefail
base=${1:?usage: engine-bench.sh BASELINE_BINARY [NEW_BINARY]}
new=${2:-$base}
repeats=${REPEATS:-5}
read -r -a new_args <<<"${NEW_ARGS:-}"
read -r -a base_args <<<"${BASE_ARGS:-}"
for tool in /usr/bin/time taskset; do
  command -v "$tool" >/dev/null || { echo "engine-bench: needs $tool" >&2; exit 2; }
done
for b in "$base" "$new"; do
  [[ -x $b ]] || { echo "engine-bench: no executable $b" >&2; exit 2; }
done
work=$(mktemp -d "${TMPDIR:-/tmp}/engine-bench.XXXXXX")
busy_pid=
cleanup() {
  [[ -n $busy_pid ]] && kill "$busy_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

# Wall seconds of one run of BINARY with ARGS.
wall() {
  local bin=$1
  shift
  /usr/bin/time -f %e -o "$work/t" "$bin" run --quiet --record-every 100000 --record-agents 1 \
    --out "$work/out" "$@" >/dev/null 2>&1
  cat "$work/t"
}

median() { sort -g | awk '{v[NR]=$1} END {print (NR%2 ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2)}'; }

# One row: LABEL AGENT-STEPS ARGS... (both binaries alternately).
row() {
  local label=$1 steps=$2
  shift 2
  : >"$work/a"
  : >"$work/b"
  for _ in $(seq "$repeats"); do
    wall "$base" "$@" "${base_args[@]}" >>"$work/a"
    wall "$new" "$@" "${new_args[@]}" >>"$work/b"
  done
  local a b
  a=$(median <"$work/a")
  b=$(median <"$work/b")
  echo "$a $b" >"$work/row-$(( ++rows ))"
  awk -v l="$label" -v a="$a" -v b="$b" -v s="$steps" 'BEGIN {
    printf "| %s | %.2f s | %.2f s | %.2f | %.2f M/s |\n", l, a, b, a / b, s / b / 1e6 }'
}

rows=0
echo "| workload (median of $repeats, alternated) | baseline | new | baseline / new | new agent-steps/s |"
echo "|---|---|---|---|---|"
row "1 000 agents, 1 thread" 3e6 --agents 1000 --horizon 30 --threads 1
row "1 000 agents, 2 threads" 3e6 --agents 1000 --horizon 30 --threads 2
row "10 000 agents, 1 thread" 3e6 --agents 10000 --horizon 3 --threads 1
row "10 000 agents, 2 threads" 3e6 --agents 10000 --horizon 3 --threads 2
row "6-DOF, 1 000 agents, 1 thread" 1e6 --agents 1000 --plant fixed_wing --horizon 10 --threads 1
row "6-DOF, 1 000 agents, 2 threads" 1e6 --agents 1000 --plant fixed_wing --horizon 10 --threads 2
last=$(($(nproc) - 1))
taskset -c "$last" sh -c 'while :; do :; done' &
busy_pid=$!
row "1 000 agents, 1 thread, busy core $last" 3e6 --agents 1000 --horizon 30 --threads 1
row "1 000 agents, 2 threads, busy core $last" 3e6 --agents 1000 --horizon 30 --threads 2

# Two threads against one (speed-up, from the rows above: 1–2, 3–4, 5–6, 7–8).
echo
echo "| two threads against one | baseline | new |"
echo "|---|---|---|"
for pair in "1 000 agents:1:2" "10 000 agents:3:4" "6-DOF, 1 000 agents:5:6" "1 000 agents, busy core:7:8"; do
  IFS=: read -r label one two <<<"$pair"
  read -r a1 b1 <"$work/row-$one"
  read -r a2 b2 <"$work/row-$two"
  awk -v l="$label" -v a1="$a1" -v a2="$a2" -v b1="$b1" -v b2="$b2" 'BEGIN {
    printf "| %s | %.2f× | %.2f× |\n", l, a1 / a2, b1 / b2 }'
done
