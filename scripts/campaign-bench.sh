#!/usr/bin/env bash
# Measures campaigns and columnar output (docs/performance.md, "Campaigns and columnar output"):
#
#   1. a 1000-run campaign of the paper scenario (campaigns/table2_spread.toml with
#      `replicates = 1000`) with --jobs 1 and --jobs 2: wall times, the speed-up, and the
#      campaign overhead (wall time against the sum of the runs' own wall times, `runs.wall_s`);
#      then the same command again into the finished store (nothing left to run: planning,
#      opening the store and skipping every run);
#   2. a 1000-agent run recording every step (10^6 rows) into timeseries.csv and into
#      timeseries.parquet: wall time, maximum RSS and file size, and a check (with pyarrow and
#      pandas, if python3 has them) that both files hold the same rows;
#   3. the same 1000-run campaign with a 1 s horizon, where the per-run overhead shows most.
#
#   bash scripts/campaign-bench.sh [ECHELON_BINARY]      # default: target/release/echelon
#   REPEATS=5 bash scripts/campaign-bench.sh ...         # repeats of every measurement (default 3)
#
# Measurements are interleaved (jobs 1, jobs 2, csv, parquet, ... in each repeat) so that the
# ratios compare runs made under the same load; every figure is printed as min–max over the
# repeats. Each measurement first waits for the machine to be idle (QUIET_WAIT, default 120 s);
# one made beside other load is repeated (RETRIES, default 3), and the load is reported. Needs python3 (its sqlite3 module reads the stores) and /usr/bin/time (maximum RSS).
# Everything is written into one temporary directory, removed at exit.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$root/target/release/echelon}
repeats=${REPEATS:-3}
if [[ ! -x $bin ]]; then
  echo "campaign-bench: no executable $bin (cargo build --release -p echelon)" >&2
  exit 2
fi
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
for tool in python3 /usr/bin/time; do
  command -v "$tool" >/dev/null || { echo "campaign-bench: needs $tool" >&2; exit 2; }
done

work=$(mktemp -d "${TMPDIR:-/tmp}/campaign-bench.XXXXXX")
trap 'rm -rf "$work"' EXIT

# The campaign: campaigns/table2_spread.toml with 1000 replicates (the embedded paper scenario,
# 100 s, every follower's start perturbed), and the same with a 1 s horizon.
campaign() { # NAME [BASE-SECTION]
  cat <<EOF
name = "$1"
seed = 25
replicates = 1000
${2:-}

[[draws]]
key = "formation.followers[*].initial.x"
distribution = "uniform"
low = -0.5
high = 0.5
relative = true

[[draws]]
key = "formation.followers[*].initial.y"
distribution = "uniform"
low = -0.5
high = 0.5
relative = true

[[draws]]
key = "formation.followers[*].initial.psi"
distribution = "uniform"
low = -0.0349
high = 0.0349
relative = true

[metrics]
keys = [
    "events.heading.mean", "events.velocity.mean", "events.heading.count",
    "events.velocity.count", "trigger_ratio_mean", "bound.max_ratio_x", "bound.max_ratio_y",
    "bound.violation_time", "settle.x", "settle.y", "tracking.iae_x", "tracking.iae_y",
]
EOF
}
campaign paper1000 >"$work/paper1000.toml"
campaign tiny1000 $'\n[base]\nset = ["time.horizon=1"]' >"$work/tiny1000.toml"

results=$work/results.txt # lines: MEASUREMENT VALUE
: >"$results"

# busy: the CPU time every process on the machine has used since boot, in clock ticks.
busy() { awk '/^cpu / { print $2 + $3 + $4 + $7 + $8 + $9 }' /proc/stat; }
hz=$(getconf CLK_TCK)

# quiet: waits (at most QUIET_WAIT seconds, default 120) until the machine is idle (other
# processes using less than 0.15 of a core over one second), so that the measurements are not
# run beside a build. The load that remains is reported with the results.
quiet() {
  local deadline=$((SECONDS + ${QUIET_WAIT:-120})) b0 b1
  while :; do
    b0=$(busy); sleep 1; b1=$(busy)
    (((b1 - b0) * 100 < 15 * hz)) && return
    if ((SECONDS >= deadline)); then
      echo "campaign-bench: the machine is busy (other processes); measuring anyway" >&2
      return
    fi
  done
}

# timed LABEL DIR CMD...: runs CMD under /usr/bin/time -v (DIR, unless it is -, removed first)
# and records LABEL.wall (seconds, from a nanosecond clock around it), LABEL.rss (maximum
# resident set size, kB), LABEL.cpu (user + system time, seconds) and LABEL.other (the CPU time
# other processes used meanwhile, in cores: the machine's busy time minus CMD's, over the wall
# time; tick-accurate only, ~0.02 s). A measurement longer than 0.2 s beside more than 0.2 of a
# core of other load is thrown away and repeated, at most RETRIES times (default 3), each after
# waiting for quiet.
retried=0
timed() {
  local label=$1 dir=$2 attempt t0 t1 b0 b1 wall cpu other
  shift 2
  for ((attempt = 0; ; attempt++)); do
    [[ $dir == - ]] || rm -rf "$dir"
    quiet
    b0=$(busy)
    t0=$(date +%s%N)
    /usr/bin/time -v -o "$work/time.txt" "$@"
    t1=$(date +%s%N)
    b1=$(busy)
    wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.4f", (b - a) / 1e9 }')
    cpu=$(awk -F': ' '/(User|System) time/ { s += $2 } END { print s }' "$work/time.txt")
    other=$(awk -v b="$((b1 - b0))" -v hz="$hz" -v c="$cpu" -v w="$wall" \
      'BEGIN { o = (b / hz - c) / w; printf "%.3f", o < 0 ? 0 : o }')
    if awk -v o="$other" -v w="$wall" 'BEGIN { exit !(o > 0.2 && w > 0.2) }' &&
      ((attempt < ${RETRIES:-3})); then
      echo "  $label: other processes used $other of a core; measuring again" >&2
      retried=$((retried + 1))
      continue
    fi
    break
  done
  {
    echo "$label.wall $wall"
    echo "$label.rss $(awk -F': ' '/Maximum resident set size/ { print $2 }' "$work/time.txt")"
    echo "$label.cpu $cpu"
    echo "$label.other $other"
  } >>"$results"
}

# store_sum DIR: the number of stored runs and the sum of their own wall times.
store_sum() {
  python3 - "$1/campaign.sqlite" <<'EOF'
import sqlite3, sys
n, s = sqlite3.connect(sys.argv[1]).execute("SELECT count(*), sum(wall_s) FROM runs").fetchone()
print(n, f"{s:.4f}")
EOF
}

# same_store A B: whether two stores hold the same runs and metrics (wall times aside).
same_store() {
  python3 - "$1/campaign.sqlite" "$2/campaign.sqlite" <<'EOF'
import sqlite3, sys
def rows(path):
    c = sqlite3.connect(path)
    runs = c.execute('SELECT run, point, replicate, seed, scenario_hash, status, reason, '
                     'divergence, "values" FROM runs ORDER BY run').fetchall()
    metrics = c.execute("SELECT run, agent, metric, value FROM metrics "
                        "ORDER BY run, agent, metric").fetchall()
    return runs, metrics
print("yes" if rows(sys.argv[1]) == rows(sys.argv[2]) else "NO")
EOF
}

# same_rows CSV PARQUET: compares the two time series column by column (needs pyarrow and pandas).
same_rows() {
  python3 - "$1" "$2" <<'EOF' || echo "not checked (python3 lacks pandas or pyarrow)"
import sys
import numpy as np, pyarrow.csv as pc, pyarrow.parquet as pq   # pyarrow parses floats exactly
c = pc.read_csv(sys.argv[1]).to_pandas()
p = pq.read_table(sys.argv[2]).to_pandas()
bad = [k for k in c.columns if k not in p.columns
       or not np.array_equal(c[k].to_numpy(float), p[k].to_numpy(float), equal_nan=True)]
same = len(c) == len(p) and list(c.columns) == list(p.columns) and not bad
print(f"{len(c)} rows and {len(c.columns)} columns in both files, every value equal" if same
      else f"DIFFERENT: {len(c)} against {len(p)} rows, columns differing: {bad}")
EOF
}

check_store=""
check_rows=""
for ((i = 1; i <= repeats; i++)); do
  echo "repeat $i/$repeats ..." >&2

  # 1. The 100 s campaign, jobs 1 then jobs 2, then the no-op rerun.
  timed paper.j1 "$work/j1" "$bin" campaign run "$work/paper1000.toml" --out "$work/j1" --jobs 1 -q
  read -r n sum <<<"$(store_sum "$work/j1")"
  echo "paper.j1.runs $n" >>"$results"
  echo "paper.j1.sum $sum" >>"$results"
  timed paper.j2 "$work/j2" "$bin" campaign run "$work/paper1000.toml" --out "$work/j2" --jobs 2 -q
  read -r n sum <<<"$(store_sum "$work/j2")"
  echo "paper.j2.runs $n" >>"$results"
  echo "paper.j2.sum $sum" >>"$results"
  timed paper.noop - "$bin" campaign run "$work/paper1000.toml" --out "$work/j1" --jobs 1 -q
  [[ -n $check_store ]] || check_store=$(same_store "$work/j1" "$work/j2")

  # 2. 10^6 rows into CSV and into Parquet.
  timed ts.csv "$work/csv" "$bin" run --agents 1000 --horizon 10 --record-every 1 --out "$work/csv" -q
  timed ts.parquet "$work/parquet" "$bin" run --agents 1000 --horizon 10 --record-every 1 --timeseries parquet \
    --out "$work/parquet" -q
  echo "ts.csv.bytes $(stat -c %s "$work/csv/timeseries.csv")" >>"$results"
  echo "ts.parquet.bytes $(stat -c %s "$work/parquet/timeseries.parquet")" >>"$results"
  [[ -n $check_rows ]] || check_rows=$(same_rows "$work/csv/timeseries.csv" "$work/parquet/timeseries.parquet")
  rm -rf "$work/csv" "$work/parquet"

  # 3. The 1 s campaign.
  timed tiny.j1 "$work/t1" "$bin" campaign run "$work/tiny1000.toml" --out "$work/t1" --jobs 1 -q
  read -r n sum <<<"$(store_sum "$work/t1")"
  echo "tiny.j1.sum $sum" >>"$results"
  timed tiny.j2 "$work/t2" "$bin" campaign run "$work/tiny1000.toml" --out "$work/t2" --jobs 2 -q
done

python3 - "$results" "$repeats" "$bin" "$check_store" "$check_rows" "$retried" <<'EOF'
import sys
from collections import defaultdict
path, repeats, binary, check_store, check_rows, retried = sys.argv[1:]
v = defaultdict(list)
for line in open(path):
    k, x = line.split()
    v[k].append(float(x))
def per(f):                    # f(i) for every repeat i
    return [f(i) for i in range(len(v["paper.j1.wall"]))]
def rng(xs, fmt):
    lo, hi = min(xs), max(xs)
    return fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else fmt.format(lo) + "–" + fmt.format(hi)
w = lambda k: v[k + ".wall"]
mb = lambda k: [x / 1024 for x in v[k + ".rss"]]
rows = [
    ("1000 runs, 100 s, --jobs 1: wall", rng(w("paper.j1"), "{:.2f} s")),
    ("  sum of the runs' wall_s", rng(v["paper.j1.sum"], "{:.2f} s")),
    ("  overhead (wall − sum) / sum", rng(per(lambda i: 100 * (w("paper.j1")[i] / v["paper.j1.sum"][i] - 1)), "{:.1f} %")),
    ("  max RSS", rng(mb("paper.j1"), "{:.1f} MB")),
    ("1000 runs, 100 s, --jobs 2: wall", rng(w("paper.j2"), "{:.2f} s")),
    ("  sum of the runs' wall_s", rng(v["paper.j2.sum"], "{:.2f} s")),
    ("  runs' own time, jobs 2 / jobs 1", rng(per(lambda i: v["paper.j2.sum"][i] / v["paper.j1.sum"][i]), "{:.2f}×")),
    ("  CPU time (user + sys), jobs 1 / jobs 2", rng(v["paper.j1.cpu"], "{:.2f} s") + " / " + rng(v["paper.j2.cpu"], "{:.2f} s")),
    ("  speed-up, jobs 1 / jobs 2 wall", rng(per(lambda i: w("paper.j1")[i] / w("paper.j2")[i]), "{:.2f}×")),
    ("rerun into the finished store (no-op)", rng([1000 * x for x in w("paper.noop")], "{:.0f} ms")),
    ("1000 runs, 1 s, --jobs 1: wall", rng(w("tiny.j1"), "{:.3f} s")),
    ("  sum of the runs' wall_s", rng(v["tiny.j1.sum"], "{:.3f} s")),
    ("  overhead (wall − sum) / sum", rng(per(lambda i: 100 * (w("tiny.j1")[i] / v["tiny.j1.sum"][i] - 1)), "{:.1f} %")),
    ("  overhead per run", rng(per(lambda i: 1e3 * (w("tiny.j1")[i] - v["tiny.j1.sum"][i])), "{:.0f} µs")),
    ("1000 runs, 1 s, --jobs 2: wall", rng(w("tiny.j2"), "{:.3f} s")),
    ("  speed-up, jobs 1 / jobs 2 wall", rng(per(lambda i: w("tiny.j1")[i] / w("tiny.j2")[i]), "{:.2f}×")),
    ("10^6 rows, CSV: wall", rng(w("ts.csv"), "{:.2f} s")),
    ("  max RSS / file size", rng(mb("ts.csv"), "{:.1f} MB") + " / " + rng([x / 1e6 for x in v["ts.csv.bytes"]], "{:.1f} MB")),
    ("10^6 rows, Parquet: wall", rng(w("ts.parquet"), "{:.2f} s")),
    ("  max RSS / file size", rng(mb("ts.parquet"), "{:.1f} MB") + " / " + rng([x / 1e6 for x in v["ts.parquet.bytes"]], "{:.1f} MB")),
    ("  CSV / Parquet: wall", rng(per(lambda i: w("ts.csv")[i] / w("ts.parquet")[i]), "{:.2f}×")),
    ("  CSV / Parquet: file size", rng(per(lambda i: v["ts.csv.bytes"][i] / v["ts.parquet.bytes"][i]), "{:.2f}×")),
    ("  Parquet / CSV: max RSS", rng(per(lambda i: v["ts.parquet.rss"][i] / v["ts.csv.rss"][i]), "{:.2f}×")),
]
print(f"{binary}, {repeats} repeats (min–max)")
width = max(len(r[0]) for r in rows)
for name, value in rows:
    print(f"{name:<{width}}  {value}")
print("runs stored per campaign:", sorted(set(int(x) for x in v["paper.j1.runs"] + v["paper.j2.runs"])))
other = max(x for k, xs in v.items() if k.endswith(".other") and k != "paper.noop.other" for x in xs)
print(f"other processes during the measurements: at most {other:.2f} of a core on average"
      + f" ({retried} measurements repeated for it)" + (", noisy" if other > 0.2 else ""))
print(f"stores of --jobs 1 and --jobs 2 identical (runs and metrics): {check_store}")
print(f"timeseries.csv against timeseries.parquet: {check_rows}")
EOF
