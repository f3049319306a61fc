"""Sweeps: tasks x agents x agent configs x seeds, resumable, local or on a Dask cluster.

``sweep(file_or_mapping)`` validates the whole sweep first (see :mod:`fml.experiment.config`),
skips every run already stored with status ``ok`` under the same config hash and seed, and runs
the rest: in this process (``n_jobs=1``), in local worker processes (default: one per core), or on
a Dask distributed cluster (``scheduler="tcp://host:port"``). Runs come back to this process, which
writes each one into the store as soon as it finishes, so a killed sweep loses only the runs in
flight. A run that raises is stored as ``failed`` with its traceback; the others go on.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
import traceback
from collections.abc import Iterator, Mapping
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
from tqdm.auto import tqdm

from fml.experiment.config import RunRequest, SweepConfig, load_sweep
from fml.experiment.cost import estimate, store_index
from fml.experiment.provenance import cpu_line, git_commit, lock_hash, package_versions
from fml.experiment.store import ResultsStore
from fml.experiment.train import EPISODE_COLUMNS, prepare, run


def execute(req: RunRequest) -> tuple[dict[str, Any], pd.DataFrame]:
    """Run one request and never raise: ``(metadata, episodes)``; failures carry a traceback."""
    meta: dict[str, Any] = {
        "run_id": req.run_id, "task": req.task, "agent": req.agent, "seed": req.seed,
        "steps": req.steps, "params": req.params, "config": req.config,
        "identity": req.identity, "config_hash": req.config_hash,
        "package_versions": package_versions(), "git_commit": git_commit(),
        "lock_hash": lock_hash(), "cpu": cpu_line(), "host_pid": os.getpid(),
    }  # fmt: skip
    t0 = time.perf_counter()
    try:
        result = run(prepare(req.agent, req.task, req.steps, req.seed, req.params))
    except Exception as exc:  # a failed run is recorded, not fatal
        meta.update(status="failed", error=f"{type(exc).__name__}: {exc}",
                    traceback=traceback.format_exc(), wall_seconds=time.perf_counter() - t0,
                    episodes=0, created=time.strftime("%Y-%m-%dT%H:%M:%S%z"))  # fmt: skip
        return meta, pd.DataFrame(columns=EPISODE_COLUMNS)
    meta.update(status="ok", wall_seconds=result.wall_seconds, timings=result.timings,
                episodes=len(result.episodes), created=time.strftime("%Y-%m-%dT%H:%M:%S%z"))  # fmt: skip
    return meta, result.episodes


@dataclass
class SweepReport:
    """What a sweep did. ``failed`` maps run ids to their error line."""

    config: SweepConfig
    ran: list[str] = field(default_factory=list)
    reused: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    left: list[str] = field(default_factory=list)
    """Runs not started because they could not finish before the deadline."""
    wall_seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.failed

    def episodes(self) -> pd.DataFrame:
        """The episode tables of every successful run of this sweep."""
        ids = [r.run_id for r in self.config.runs]
        return ResultsStore(self.config.store).load(ids)

    def summary(self) -> str:
        c = self.config
        lines = [
            f"sweep {c.name!r}: {len(c.runs)} runs; ran {len(self.ran)}, reused {len(self.reused)}"
            f" from the store, failed {len(self.failed)}; {self.wall_seconds:.1f}s; store {c.store}"
        ]
        if self.left:
            lines.append(f"  left for later (would not finish before the deadline): "
                         f"{len(self.left)} runs")  # fmt: skip
        for s in c.skipped:
            lines.append(f"  skipped (incompatible): {s}")
        for run_id, err in self.failed.items():
            lines.append(f"  FAILED {run_id}: {err}")
        return "\n".join(lines)


def _local(
    todo: list[tuple[RunRequest, float]], n_jobs: int, deadline: float | None, left: list
) -> Iterator[tuple[RunRequest, tuple]]:
    """Run ``(request, estimated seconds)`` pairs, longest first, ``n_jobs`` at a time; with a
    ``deadline`` (a ``time.time()``), start only runs whose estimate ends before it, and put the
    others in ``left``."""
    queue = list(todo)

    def next_fitting() -> RunRequest | None:
        for i, (_req, secs) in enumerate(queue):
            if deadline is None or time.time() + secs <= deadline:
                return queue.pop(i)[0]
        return None

    if n_jobs == 1:
        while (req := next_fitting()) is not None:
            yield req, execute(req)
        left.extend(r for r, _ in queue)
        return
    # spawn: no fork of numba/torch thread pools; runs are submitted one by one as workers free up
    with ProcessPoolExecutor(max_workers=n_jobs, mp_context=mp.get_context("spawn")) as pool:
        running: dict[Any, RunRequest] = {}
        while True:
            while len(running) < n_jobs and (req := next_fitting()) is not None:
                running[pool.submit(execute, req)] = req
            if not running:
                break
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            for fut in done:
                yield running.pop(fut), fut.result()
    left.extend(r for r, _ in queue)


def _dask(todo: list[RunRequest], address: str) -> Iterator[tuple[RunRequest, tuple]]:
    from distributed import Client
    from distributed import as_completed as dask_completed

    with Client(address) as client:
        futures = client.map(execute, todo, pure=False)
        owner = {f.key: req for f, req in zip(futures, todo, strict=True)}
        for fut in dask_completed(futures):
            yield owner[fut.key], fut.result()


def sweep(
    source: str | Path | Mapping[str, Any],
    store: str | Path | None = None,
    n_jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    deadline: float | None = None,
) -> SweepReport:
    """Run (or resume) the sweep in ``source``; arguments given here win over the file's.

    Runs start longest first (by :func:`fml.experiment.cost.estimate`). With a ``deadline``
    (seconds since the epoch) no run starts whose estimate would end after it (local runs only);
    those are listed in ``report.left``.
    """
    import fml

    if not fml.CPU_PINNED:
        raise RuntimeError("FML_CPU_PIN=off: runs would not match stored runs; sweeps refuse it")
    cfg = load_sweep(source, store=str(store) if store else None, n_jobs=n_jobs,
                     scheduler=scheduler)  # fmt: skip
    st = ResultsStore(cfg.store)
    st.clean_partial()
    report = SweepReport(cfg)
    stored = store_index([cfg.store])
    todo = []
    for req in cfg.runs:
        if st.status(req.run_id) == "ok":
            report.reused.append(req.run_id)
        else:
            todo.append((req, estimate(req.task, req.agent, req.steps, stored).seconds))
    todo.sort(key=lambda pair: -pair[1])  # longest first (stable: file order among equals)
    t0 = time.perf_counter()
    bar = tqdm(total=len(todo), desc=f"sweep {cfg.name}", unit="run", disable=not progress)
    left: list[RunRequest] = []
    if cfg.scheduler:
        results = _dask([r for r, _ in todo], cfg.scheduler)
    else:
        results = _local(todo, cfg.n_jobs or os.cpu_count() or 1, deadline, left)
    for req, (meta, episodes) in results:
        st.write(req.run_id, episodes, meta)
        report.ran.append(req.run_id)
        if meta["status"] != "ok":
            report.failed[req.run_id] = meta["error"]
        bar.update(1)
        bar.set_postfix(failed=len(report.failed), refresh=False)
    bar.close()
    report.left = [r.run_id for r in left]
    report.wall_seconds = time.perf_counter() - t0
    return report


def estimate_sweep(
    source: str | Path | Mapping[str, Any], store: str | Path | None = None,
    n_jobs: int | None = None,
) -> str:  # fmt: skip
    """A printable estimate of a sweep's cost: per cell, the runs still to do, hours per run and
    core-hours, where each estimate comes from; the totals and the wall time on the workers."""
    from fml.experiment.cost import estimate_table, makespan

    cfg = load_sweep(source, store=str(store) if store else None, n_jobs=n_jobs)
    st = ResultsStore(cfg.store)
    stored = store_index([cfg.store])
    todo = [r for r in cfg.runs if st.status(r.run_id) != "ok"]
    table = estimate_table(todo, stored)
    workers = cfg.n_jobs or os.cpu_count() or 1
    secs = [estimate(r.task, r.agent, r.steps, stored).seconds for r in todo]
    with pd.option_context("display.width", 160, "display.max_columns", 20):
        body = table.to_string(index=False, float_format=lambda v: f"{v:.2f}") if len(table) else ""
    return (
        f"sweep {cfg.name!r}: {len(cfg.runs)} runs, {len(cfg.runs) - len(todo)} stored, "
        f"{len(todo)} to run\n{body}\n"
        f"total {sum(secs) / 3600:.1f} core-hours; about {makespan(secs, workers) / 3600:.1f} h "
        f"wall on {workers} workers (longest first). Sources: stored = median of stored runs of "
        "the cell at this budget; scaled = stored runs at other budgets scaled by the cost law; "
        "prior = measured one-core times (fml.experiment.cost.PRIORS)"
    )
