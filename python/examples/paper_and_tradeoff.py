# %% [markdown]
# # Echelon from Python: the paper's run, and the trigger trade-off on Ray
#
# A notebook-style script (each `# %%` is a cell in Jupyter, VS Code or PyCharm):
#
# 1. fly the paper's scenario and plot each follower's cross-track error e_y with its bound
#    ±b_y(t), straight from the NumPy columns of the result;
# 2. run a small trigger trade-off campaign (campaigns/trigger_tradeoff.toml, fewer points and
#    starts) on a local Ray cluster, export its results to Parquet and plot, from that file,
#    how many actuator updates the triggers send against how well the formation tracks.
#
#     pip install 'echelon[ray]' matplotlib pandas pyarrow
#     python python/examples/paper_and_tradeoff.py --out out/python_example
#
# `--small` flies 3 trigger factors × 2 starts instead of 9 × 6 (the test suite runs it so).

# %%
import argparse
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # write files, open no window (leave this out in a notebook)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import echelon  # noqa: E402
import echelon.campaign  # noqa: E402

REPO = Path(__file__).resolve().parents[2]

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--out", type=Path, default=Path("out/python_example"))
parser.add_argument("--small", action="store_true", help="3 factors × 2 starts (seconds)")
args = parser.parse_args()
args.out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1. The paper's run
#
# `echelon.run()` flies the embedded paper scenario, the run `echelon run` makes, bit for bit.
# Its time series is a dict of NumPy arrays, one per column of timeseries.csv, one element
# per recorded step and follower.

# %%
paper = echelon.run()
ts = paper.timeseries
print(paper)
print("status:", paper.status, "| bounds held:", paper.summary["bounds_held"])

fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
for ax, agent in zip(axes, sorted(set(ts["agent"].tolist()))):
    rows = ts["agent"] == agent
    t, e_y, b_y = ts["t"][rows], ts["e_y"][rows], ts["b_y"][rows]
    ax.fill_between(t, -b_y, b_y, color="tab:blue", alpha=0.12, label="±b_y(t)")
    ax.plot(t, b_y, color="tab:blue", lw=0.8)
    ax.plot(t, -b_y, color="tab:blue", lw=0.8)
    ax.plot(t, e_y, color="tab:red", lw=1.2, label="e_y")
    outside = np.abs(e_y) >= b_y
    if outside.any():
        ax.plot(t[outside], e_y[outside], ".", color="black", ms=2, label="outside the bound")
    # The summary's largest |e_y|/b_y is the one these columns give.
    ratio = float(np.max(np.abs(e_y) / b_y))
    (summary,) = [a for a in paper.summary["agents"] if a["id"] == agent]
    assert ratio == summary["bound"]["max_ratio_y"], (ratio, summary["bound"])
    # The whole range: the early excursions (UAV1, UAV2) are what leaves the bound.
    top = 1.05 * max(float(np.max(np.abs(e_y))), float(np.max(b_y)))
    ax.set_ylim(-top, top)
    ax.set_ylabel(f"UAV{agent}  e_y [m]")
    ax.set_title(f"UAV{agent}: max |e_y|/b_y = {ratio:.2f}", fontsize=9, loc="left")
    ax.grid(alpha=0.3)
axes[0].legend(loc="upper right", fontsize=8)
axes[-1].set_xlabel("t [s]")
fig.suptitle("Paper scenario: cross-track error and its bound (Fig. 6)")
fig.tight_layout()
fig.savefig(args.out / "paper_e_y.png", dpi=110)
plt.close(fig)

# %% [markdown]
# ## 2. The trigger trade-off on Ray
#
# The campaign file of `echelon campaign run`, with fewer points and random starts. With
# `executor="ray"` and no address, Ray starts a cluster on this machine (`jobs` CPUs); give
# `address="auto"` (or `"HEAD:6379"`) to use a running cluster instead. Runs go to Ray tasks
# in batches; the driver, this process, stores each run in the campaign's SQLite store. Rerun
# the cell after a crash: stored runs are skipped.

# %%
text = (REPO / "campaigns" / "trigger_tradeoff.toml").read_text()
points, starts = (3, 2) if args.small else (9, 6)
small = text.replace("replicates = 20", f"replicates = {starts}").replace(
    "count = 9", f"count = {points}"
)
assert small.count(f"replicates = {starts}") == 1 and small.count(f"count = {points}") == 1
outcome = echelon.campaign.run(
    small, args.out / "trigger_tradeoff", executor="ray", jobs=min(2, os.cpu_count() or 1)
)
print(outcome)
parquet = echelon.campaign.export(outcome.dir)

# %%
results = pd.read_parquet(parquet)
fleet = results[results["agent"] == 0]  # agent 0: the fleet's aggregate of the followers
factor = fleet["value.trigger.yaw.gamma"] / fleet["value.trigger.yaw.gamma"].median()
fleet = fleet.assign(factor=factor.round(6))
per_point = fleet.groupby("factor").agg(
    ratio=("fleet_trigger_ratio_mean", "mean"),
    iae=("tracking.iae_y", "mean"),
    tail=("tail.max_abs_e_y", "mean"),
)
print(per_point)

fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
left.scatter(fleet["factor"], 100 * fleet["fleet_trigger_ratio_mean"], s=12, alpha=0.5)
left.plot(per_point.index, 100 * per_point["ratio"], "o-", color="tab:blue", label="mean")
left.set_xscale("log", base=2)
left.set_xlabel("trigger factor (γ, φ and the robust gains × factor)")
left.set_ylabel("actuator updates [% of steps]")
left.set_title("Updates against the trigger factor", fontsize=10)
left.grid(alpha=0.3)
left.legend(fontsize=8)
points_ = right.scatter(
    100 * fleet["fleet_trigger_ratio_mean"],
    fleet["tail.max_abs_e_y"],
    c=np.log2(fleet["factor"]),
    cmap="viridis",
    s=14,
    alpha=0.7,
)
right.plot(100 * per_point["ratio"], per_point["tail"], "-", color="black", lw=0.8)
right.plot(100 * per_point["ratio"], per_point["tail"], "o", color="black", ms=5, label="mean")
for f, row in per_point.iterrows():
    right.annotate(f"×{f:.3g}", (100 * row["ratio"], row["tail"]), xytext=(5, 3),
                   textcoords="offset points", fontsize=7)
right.set_yscale("log")
right.set_xlabel("actuator updates [% of steps]")
right.set_ylabel("steady-state |e_y|, fleet max over the tail [m]")
right.set_title("Updates against tracking (means joined in factor order)", fontsize=10)
right.grid(alpha=0.3, which="both")
right.legend(fontsize=8)
fig.colorbar(points_, ax=right, label="log₂ trigger factor")
fig.suptitle(f"Trigger trade-off: {len(per_point)} factors × {starts} random starts (Ray)")
fig.tight_layout()
fig.savefig(args.out / "trigger_tradeoff.png", dpi=110)
plt.close(fig)
print("figures:", args.out / "paper_e_y.png", args.out / "trigger_tradeoff.png")
