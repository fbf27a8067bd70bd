"""What Python and Ray cost: the per-run overhead of a Python call against the command line for
the paper scenario, and a campaign's throughput on the Ray executor against the local one, on
the same cores. Every ratio is of timings taken in the same session, alternated.

    python python/benchmarks/python_and_ray.py --cli target/release/echelon

(in the virtual environment scripts/test-python.sh makes: the wheel, ray, pandas). Prints a
Markdown table of medians and ratios.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import echelon
import echelon.campaign

REPO = Path(__file__).resolve().parents[2]


def wall(f) -> float:
    start = time.perf_counter()
    f()
    return time.perf_counter() - start


def run(args) -> subprocess.CompletedProcess:
    return subprocess.run(args, check=True, capture_output=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cli", type=Path, default=REPO / "target" / "release" / "echelon")
    parser.add_argument("--repeats", type=int, default=10, help="per-run timings of each kind")
    parser.add_argument("--campaign-repeats", type=int, default=3)
    parser.add_argument("--replicates", type=int, default=40, help="of the trade-off campaign")
    parser.add_argument("--cpus", type=int, default=2)
    a = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="echelon-bench-"))
    rows = []

    # --- One paper run: whole processes, then calls in a warm interpreter ---------------------
    cli = [str(a.cli), "run", "--out", str(tmp / "cli"), "--force", "-q"]
    py_process = [sys.executable, "-c", "import echelon; echelon.run()"]
    py_import = [sys.executable, "-c", "import echelon, numpy"]
    # The same with (almost) nothing recorded: the run and the process without the CSV.
    sparse = ["--record-every", "1000000"]
    cli_sparse = cli + sparse
    py_sparse = [sys.executable, "-c", "import echelon; echelon.run(record_every=1000000)"]
    times = {k: [] for k in ("cli", "py_process", "py_import", "py_call", "py_call_csv",
                             "cli_sparse", "py_process_sparse", "py_call_sparse")}
    echelon.run()  # warm the file cache and the import
    for _ in range(a.repeats):
        times["cli"].append(wall(lambda: run(cli)))
        times["py_process"].append(wall(lambda: run(py_process)))
        times["py_import"].append(wall(lambda: run(py_import)))
        times["py_call"].append(wall(echelon.run))
        times["py_call_csv"].append(
            wall(lambda: echelon.run().to_pandas().to_csv(tmp / "ts.csv", index=False))
        )
        times["cli_sparse"].append(wall(lambda: run(cli_sparse)))
        times["py_process_sparse"].append(wall(lambda: run(py_sparse)))
        times["py_call_sparse"].append(wall(lambda: echelon.run(record_every=1000000)))
    med = {k: statistics.median(v) for k, v in times.items()}
    rows += [
        ("`echelon run` (a process: the run, writing its CSV and JSON)", med["cli"], 1.0),
        ("`python -c 'import echelon; echelon.run()'` (a process)", med["py_process"],
         med["py_process"] / med["cli"]),
        ("`python -c 'import echelon, numpy'` (the interpreter, the imports)", med["py_import"],
         med["py_import"] / med["cli"]),
        ("`echelon.run()` in a running interpreter (arrays, no files)", med["py_call"],
         med["py_call"] / med["cli"]),
        ("`echelon.run()` then `.to_pandas().to_csv()`", med["py_call_csv"],
         med["py_call_csv"] / med["cli"]),
        ("`echelon run --record-every 1000000` (a process, two rows recorded)",
         med["cli_sparse"], 1.0),
        ("`python -c 'import echelon; echelon.run(record_every=1000000)'`",
         med["py_process_sparse"], med["py_process_sparse"] / med["cli_sparse"]),
        ("`echelon.run(record_every=1000000)` in a running interpreter", med["py_call_sparse"],
         med["py_call_sparse"] / med["cli_sparse"]),
    ]

    # --- A campaign: local executor against Ray on the same CPUs ------------------------------
    text = (REPO / "campaigns" / "trigger_tradeoff.toml").read_text()
    text = text.replace("replicates = 20", f"replicates = {a.replicates}")
    runs = 9 * a.replicates
    spec = tmp / "tradeoff.toml"
    spec.write_text(text)
    n = [0]

    def out() -> Path:
        n[0] += 1
        return tmp / f"c{n[0]}"

    import ray

    cold_ray = wall(lambda: echelon.campaign.run(spec, out(), executor="ray", jobs=a.cpus))
    ray.init(num_cpus=a.cpus, include_dashboard=False, logging_level="WARNING")
    camp = {"cli": [], "local": [], "ray": []}
    for _ in range(a.campaign_repeats):
        camp["cli"].append(
            wall(lambda: run([str(a.cli), "campaign", "run", str(spec), "--out", str(out()),
                              "--jobs", str(a.cpus), "-q"]))
        )
        camp["local"].append(wall(lambda: echelon.campaign.run(spec, out(), jobs=a.cpus)))
        camp["ray"].append(wall(lambda: echelon.campaign.run(spec, out(), executor="ray")))
    ray.shutdown()
    cm = {k: statistics.median(v) for k, v in camp.items()}
    rows += [
        (f"`echelon campaign run --jobs {a.cpus}`, {runs} runs", cm["cli"], 1.0),
        (f"`echelon.campaign.run(executor=\"local\", jobs={a.cpus})`", cm["local"],
         cm["local"] / cm["cli"]),
        (f"`executor=\"ray\"`, a running {a.cpus}-CPU local cluster", cm["ray"],
         cm["ray"] / cm["cli"]),
        ("`executor=\"ray\"`, starting and stopping that cluster", cold_ray, cold_ray / cm["cli"]),
    ]

    print(f"CPUs: {os.cpu_count()}, Python {sys.version.split()[0]}, ray {ray.__version__}, "
          f"{a.repeats} single runs and {a.campaign_repeats} campaigns of each kind, alternated")
    print()
    print("| what | median wall time [s] | ratio |")
    print("|---|---:|---:|")
    for what, t, ratio in rows:
        print(f"| {what} | {t:.3f} | {ratio:.2f} |")
    print()
    for k in ("cli", "local", "ray"):
        print(f"campaign {k}: {runs / cm[k]:.1f} runs/s")


if __name__ == "__main__":
    main()
