"""Campaigns from Python: the campaign file, run identities and store of ``echelon campaign``.

    import echelon.campaign
    outcome = echelon.campaign.run("campaigns/trigger_tradeoff.toml", "out/tradeoff")
    outcome = echelon.campaign.run(spec, out, executor="ray", address="auto")
    echelon.campaign.export("out/tradeoff")          # out/tradeoff/results.parquet

Two executors fly the runs:

- ``"local"``: this process's cores, through the command line's own runner (``echelon
  campaign run --jobs``).
- ``"ray"``: a Ray cluster. The driver (this process) plans the campaign, sends the pending
  runs in batches as Ray tasks (each a call into the extension: a worker needs only the
  ``echelon`` wheel, not the campaign's files), and stores every run as its batch comes back,
  one SQLite transaction per run; it alone writes the store. A task that fails or whose result
  is lost (its worker or node killed) is sent again, up to ``max_retries`` times.

Either way the store holds the same rows, bit for bit (a run is a pure function of the
campaign and its index), and a campaign stopped at any moment (Ctrl-C, a killed driver)
resumes where it was when run again: stored runs are skipped.
"""

from __future__ import annotations

import collections
import logging
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Union

from . import _echelon
from ._echelon import CampaignError

__all__ = ["CampaignError", "Outcome", "export", "fly_batch", "run"]

#: A campaign file: a path (``str`` or ``os.PathLike``) or its TOML text.
Spec = Union[str, "os.PathLike[str]"]


@dataclass(frozen=True)
class Outcome:
    """What a campaign session did.

    Attributes:
        dir: the campaign's directory (campaign.sqlite, campaign.toml).
        executor: ``"local"`` or ``"ray"``.
        total: runs of the campaign.
        stored: runs in the store at the end (earlier sessions' included).
        resumed_from: runs already stored when the session began.
        diverged: runs of this session that diverged (stored, with their divergence).
        invalid: runs of this session whose scenario was invalid (stored as such).
        interrupted: whether the session ended before every run was stored.
        retried: batches sent again after their task failed or was lost (Ray only).
    """

    dir: str
    executor: str
    total: int
    stored: int
    resumed_from: int
    diverged: int
    invalid: int
    interrupted: bool
    retried: int = 0


def run(
    spec: Spec,
    out: Union[None, str, "os.PathLike[str]"] = None,
    executor: str = "local",
    address: Optional[str] = None,
    *,
    jobs: Optional[int] = None,
    batch_size: Optional[int] = None,
    max_retries: int = 3,
    force_new: bool = False,
    force: bool = False,
) -> Outcome:
    """Runs every run of a campaign that its store lacks, as ``echelon campaign run``.

    Args:
        spec: the campaign file (a path, or its TOML text; docs/campaigns.md).
        out: the campaign's directory; default ``out/campaigns/NAME``.
        executor: ``"local"`` (this process's cores) or ``"ray"`` (a Ray cluster).
        address: the Ray cluster to use (``"auto"``, ``"127.0.0.1:6379"``, ``"ray://…"``);
            None uses the Ray this process has initialised, or starts a local one.
        jobs: local: runs in parallel (default every core); Ray, when it starts a local
            cluster: its CPUs.
        batch_size: runs per Ray task (default: about four tasks per CPU of the cluster,
            at most 64 runs each).
        max_retries: how often a Ray task that failed or was lost is sent again.
        force_new: discard a store of another campaign (or of other code) in ``out``.
        force: write into an ``out`` that holds other files.

    Raises:
        CampaignError: the campaign file is invalid (field, line and column), ``out`` holds a
            store of another campaign or other code (unless ``force_new``) or other files
            (unless ``force``), or a batch failed more than ``max_retries`` times.
        OSError: a file or the store cannot be read or written.
        KeyboardInterrupt: Ctrl-C; the runs already flown are stored (rerun to resume).
    """
    if executor not in ("local", "ray"):
        raise ValueError(f"executor {executor!r}: 'local' or 'ray'")
    if batch_size is not None and batch_size < 1:
        raise ValueError("batch_size must be at least 1")
    campaign = _echelon.Campaign(spec, out, force_new, force)
    try:
        if executor == "local":
            counts = campaign.run_local(jobs)
            retried = 0
        else:
            counts, retried = _run_on_ray(campaign, address, jobs, batch_size, max_retries)
    except KeyboardInterrupt:
        campaign.finish()
        raise
    campaign.finish()
    return Outcome(dir=str(campaign.dir), executor=executor, retried=retried, **counts)


def export(
    dir: Union[str, "os.PathLike[str]"],
    path: Union[None, str, "os.PathLike[str]"] = None,
    format: Optional[str] = None,
) -> str:
    """Writes a campaign's results as one table, ``echelon campaign export``'s: a row per run
    and agent (the fleet, agent 0, first), the run's identity, status, values and metrics.

    Args:
        dir: the campaign's directory (holding campaign.sqlite).
        path: the file to write; default ``DIR/results.parquet`` (``results.csv`` for CSV).
        format: ``"parquet"`` or ``"csv"``; default from the path's suffix, else Parquet.

    Returns the path written (atomically: a killed export leaves no partial file).
    """
    return str(_echelon.export(dir, path, format))


# --- The Ray executor --------------------------------------------------------------------

#: Campaigns planned in this (worker) process, by their meta: a worker plans once per campaign.
_PLANS: Dict[tuple, Any] = {}


def fly_batch(portable: Dict[str, Any], runs: List[int]) -> List[Dict[str, Any]]:
    """The Ray task: flies ``runs`` of the campaign a driver described (``portable``) and
    returns one dict per run for the driver to store. Runs anywhere the wheel is installed."""
    key = (portable["spec_hash"], portable["code"])
    plan = _PLANS.get(key)
    if plan is None:
        plan = _PLANS[key] = _echelon.CampaignPlan(portable)
    return plan.fly(list(runs))


def _run_on_ray(campaign, address, jobs, batch_size, max_retries):
    import ray
    from ray.exceptions import RayError, RayTaskError

    started = False
    if not ray.is_initialized():
        kwargs: Dict[str, Any] = {"logging_level": logging.WARNING}
        if address is None:
            kwargs.update(num_cpus=jobs, include_dashboard=False)
        else:
            kwargs["address"] = address
        ray.init(**kwargs)
        started = True
    in_flight: Dict[Any, List[int]] = {}
    try:
        pending = campaign.pending()
        total = campaign.total
        resumed_from = total - len(pending)
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        size = batch_size or min(64, max(1, -(-len(pending) // (4 * cpus))))
        queue = collections.deque(pending[i : i + size] for i in range(0, len(pending), size))
        # Ray's own retries are off: the driver sends a failed batch again itself, so it can
        # count the retries and give up after max_retries.
        task = ray.remote(num_cpus=1, max_retries=0)(fly_batch)
        portable = ray.put(campaign.portable())
        counts = {"diverged": 0, "invalid": 0}
        stored = set()
        failures: Dict[int, int] = collections.Counter()
        retried = 0
        window = 2 * cpus
        while queue or in_flight:
            while queue and len(in_flight) < window:
                batch = queue.popleft()
                in_flight[task.remote(portable, batch)] = batch
            ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=1.0)
            for ref in ready:
                batch = in_flight.pop(ref)
                try:
                    results = ray.get(ref)
                except RayError as e:
                    cause = getattr(e, "cause", None) if isinstance(e, RayTaskError) else None
                    if isinstance(cause, CampaignError):
                        raise cause from None  # the worker plans another campaign: no retry
                    failures[batch[0]] += 1
                    if failures[batch[0]] > max_retries:
                        raise CampaignError(
                            f"runs {batch[0]}–{batch[-1]} failed {failures[batch[0]]} times "
                            f"on the Ray cluster; the last error: {e}"
                        ) from e
                    retried += 1
                    queue.appendleft(batch)
                    continue
                for r in results:
                    if r["run"] in stored:
                        continue
                    status = campaign.record(r)
                    stored.add(r["run"])
                    if status in counts:
                        counts[status] += 1
    except KeyboardInterrupt:
        for ref in in_flight:
            ray.cancel(ref)
        raise
    finally:
        if started:
            ray.shutdown()
    done = total - len(campaign.pending())
    return (
        {
            "total": total,
            "stored": done,
            "resumed_from": resumed_from,
            "diverged": counts["diverged"],
            "invalid": counts["invalid"],
            "interrupted": done < total,
        },
        retried,
    )
