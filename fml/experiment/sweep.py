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
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
from tqdm.auto import tqdm

from fml.experiment.config import RunRequest, SweepConfig, load_sweep
from fml.experiment.provenance import git_commit, package_versions
from fml.experiment.store import ResultsStore
from fml.experiment.train import EPISODE_COLUMNS, prepare, run


def execute(req: RunRequest) -> tuple[dict[str, Any], pd.DataFrame]:
    """Run one request and never raise: ``(metadata, episodes)``; failures carry a traceback."""
    meta: dict[str, Any] = {
        "run_id": req.run_id, "task": req.task, "agent": req.agent, "seed": req.seed,
        "steps": req.steps, "params": req.params, "config": req.config,
        "config_hash": req.config_hash, "package_versions": package_versions(),
        "git_commit": git_commit(), "host_pid": os.getpid(),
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
        for s in c.skipped:
            lines.append(f"  skipped (incompatible): {s}")
        for run_id, err in self.failed.items():
            lines.append(f"  FAILED {run_id}: {err}")
        return "\n".join(lines)


def _local(todo: list[RunRequest], n_jobs: int) -> Iterator[tuple[RunRequest, tuple]]:
    if n_jobs == 1:
        for req in todo:
            yield req, execute(req)
        return
    # spawn: no fork of numba/torch thread pools
    with ProcessPoolExecutor(max_workers=n_jobs, mp_context=mp.get_context("spawn")) as pool:
        futures = {pool.submit(execute, req): req for req in todo}
        for fut in as_completed(futures):
            yield futures[fut], fut.result()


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
) -> SweepReport:
    """Run (or resume) the sweep in ``source``; arguments given here win over the file's."""
    cfg = load_sweep(source, store=str(store) if store else None, n_jobs=n_jobs,
                     scheduler=scheduler)  # fmt: skip
    st = ResultsStore(cfg.store)
    st.clean_partial()
    report = SweepReport(cfg)
    todo = []
    for req in cfg.runs:
        if st.status(req.run_id) == "ok":
            report.reused.append(req.run_id)
        else:
            todo.append(req)
    t0 = time.perf_counter()
    bar = tqdm(total=len(todo), desc=f"sweep {cfg.name}", unit="run", disable=not progress)
    if cfg.scheduler:
        results = _dask(todo, cfg.scheduler)
    else:
        results = _local(todo, cfg.n_jobs or os.cpu_count() or 1)
    for req, (meta, episodes) in results:
        st.write(req.run_id, episodes, meta)
        report.ran.append(req.run_id)
        if meta["status"] != "ok":
            report.failed[req.run_id] = meta["error"]
        bar.update(1)
        bar.set_postfix(failed=len(report.failed), refresh=False)
    bar.close()
    report.wall_seconds = time.perf_counter() - t0
    return report
