"""Sweeps: tasks x agents x agent configs x seeds, resumable, local or on a Dask cluster.

``sweep(file_or_mapping)`` validates the whole sweep first (see :mod:`fml.experiment.config`),
skips every run already stored with status ``ok`` under the same config hash and seed, and runs
the rest: in this process (``n_jobs=1``), in local worker processes (default: one per core), or on
a Dask distributed cluster (``scheduler="tcp://host:port"``). Runs come back to this process, which
writes each one into the store as soon as it finishes. A run that raises is stored as ``failed``
with its traceback; the others go on.

Runs of step-wise agents checkpoint (every five minutes of work by default) under
``<store>/.checkpoints/<run_id>/``, and a sweep started again continues each interrupted run from
its checkpoint, to identical episodes (:mod:`fml.experiment.checkpoint`). At a ``deadline``, or on
SIGTERM, running runs checkpoint and stop, and the sweep exits with a summary of what is done, in
progress and left; the next invocation continues.
"""

from __future__ import annotations

import difflib
import multiprocessing as mp
import os
import signal
import threading
import time
import traceback
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import pandas as pd
from tqdm.auto import tqdm

from fml.experiment import checkpoint
from fml.experiment.config import RunRequest, SweepConfig, load_sweep
from fml.experiment.cost import estimate, store_index, work_left
from fml.experiment.provenance import cpu_line, git_commit, lock_hash, package_versions
from fml.experiment.store import ResultsStore
from fml.experiment.train import empty_episodes, prepare, run
from fml.settings import ConfigError


@dataclass(frozen=True)
class RunControl:
    """How a sweep's runs checkpoint and stop. Nothing here is part of a run's identity."""

    checkpoints: Path | None = None
    """Root of the runs' checkpoint folders (``<root>/<run_id>/``); None: no checkpoints."""
    every_steps: int | None = None
    """Checkpoint every this many steps; None: every ``every_seconds`` of wall time."""
    every_seconds: float = 300.0
    """With ``every_steps=None``: seconds of work between checkpoints."""
    stop_at: float | None = None
    """A ``time.time()`` at which running runs checkpoint and stop (the sweep's deadline)."""
    stop_file: Path | None = None
    """A file whose appearance makes running runs checkpoint and stop (SIGTERM creates it)."""

    def for_run(self, run_id: str) -> checkpoint.Checkpointing | None:
        if self.checkpoints is None:
            return None
        return checkpoint.Checkpointing(
            folder=self.checkpoints / run_id, every_steps=self.every_steps,
            every_seconds=self.every_seconds, stop_at=self.stop_at, stop_file=self.stop_file,
        )  # fmt: skip


def execute(
    req: RunRequest, control: RunControl | None = None
) -> tuple[dict[str, Any], pd.DataFrame]:
    """Run one request and never raise: ``(metadata, episodes)``; failures carry a traceback,
    a run stopped at a deadline has ``status="interrupted"`` and the step it checkpointed."""
    meta: dict[str, Any] = {
        "run_id": req.run_id, "task": req.task, "agent": req.agent, "seed": req.seed,
        "steps": req.steps, "params": req.params, "config": req.config,
        "identity": req.identity, "config_hash": req.config_hash,
        "package_versions": package_versions(), "git_commit": git_commit(),
        "lock_hash": lock_hash(), "cpu": cpu_line(), "host_pid": os.getpid(),
    }  # fmt: skip
    t0 = time.perf_counter()
    try:
        ev = req.evaluation
        spec = prepare(req.agent, req.task, req.steps, req.seed, req.params,
                       evaluate_at=None if ev is None else list(ev.at),
                       evaluate_episodes=10 if ev is None else ev.episodes,
                       evaluate_swaps=() if ev is None else ev.swaps,
                       evaluate_swaps_at=() if ev is None else ev.swaps_at,
                       evaluate_swaps_episodes=0 if ev is None else ev.swaps_episodes)  # fmt: skip
        result = run(spec, checkpointing=control.for_run(req.run_id) if control else None)
    except checkpoint.RunInterrupted as exc:
        meta.update(status="interrupted", step=exc.step, checkpoint=str(exc.path),
                    wall_seconds=time.perf_counter() - t0)  # fmt: skip
        return meta, empty_episodes()
    except Exception as exc:  # a failed run is recorded, not fatal
        meta.update(status="failed", error=f"{type(exc).__name__}: {exc}",
                    traceback=traceback.format_exc(), wall_seconds=time.perf_counter() - t0,
                    episodes=0, created=time.strftime("%Y-%m-%dT%H:%M:%S%z"))  # fmt: skip
        return meta, empty_episodes()
    if result.evaluations is not None:
        meta["evaluations"] = result.evaluations.to_dict("records")
    if result.swaps is not None:
        meta["swaps"] = result.swaps.to_dict("records")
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
    """Runs not started (the deadline, or a stop request, came first)."""
    elsewhere: list[str] = field(default_factory=list)
    """Runs skipped because another sweep on the same store was computing them."""
    interrupted: dict[str, int] = field(default_factory=dict)
    """Runs stopped at the deadline or on request, with the step of their checkpoint."""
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
        for run_id, step in self.interrupted.items():
            lines.append(f"  in progress (checkpointed at step {step}; continues next time): "
                         f"{run_id}")  # fmt: skip
        if self.elsewhere:
            lines.append(f"  being computed by another sweep on this store: "
                         f"{len(self.elsewhere)} runs")  # fmt: skip
        if self.left:
            lines.append(f"  left for later (not started before the deadline or stop): "
                         f"{len(self.left)} runs")  # fmt: skip
        for s in c.skipped:
            lines.append(f"  skipped (incompatible): {s}")
        for run_id, err in self.failed.items():
            lines.append(f"  FAILED {run_id}: {err}")
        return "\n".join(lines)


class _Stop:
    """A sweep's stop request: set by SIGTERM (in the sweep or its workers) through a file that
    every run polls, so that running runs checkpoint and stop."""

    def __init__(self, path: Path | None):
        self.path = path
        self.requested = False

    def request(self, *_: Any) -> None:
        self.requested = True
        checkpoint.STOP_REQUESTED = True
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.path.touch()

    def __enter__(self) -> _Stop:
        self._old = None
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGTERM, self.request)
        return self

    def __exit__(self, *_: Any) -> None:
        if self._old is not None:
            signal.signal(signal.SIGTERM, self._old)
        if self.path is not None:
            self.path.unlink(missing_ok=True)
        checkpoint.STOP_REQUESTED = False


def run_order(started: bool, seconds_left: float) -> tuple[bool, float]:
    """The sort key of a run in a sweep's queue: the runs with a checkpoint first, the nearest to
    its end first (what was started is finished, and stored, before anything else: a run a few
    steps and its last evaluation from the end does not wait behind a long one), then the others
    longest first (the shortest makespan on several workers). Stable: file order among equals."""
    return (not started, seconds_left if started else -seconds_left)


def pick_next(
    queue: list[tuple[RunRequest, float]], now: float, deadline: float | None, partial: bool
) -> int | None:
    """The index in ``queue`` (``(request, estimated seconds left)``, in :func:`run_order`) of
    the next run to start at ``now``: the first whose estimate ends by the ``deadline`` (any run while the
    deadline is ahead, with ``partial``); None when none may start."""
    if deadline is not None and now >= deadline:
        return None
    for i, (_req, secs) in enumerate(queue):
        if deadline is None or partial or now + secs <= deadline:
            return i
    return None


def _worker_init(stop_file: str | None) -> None:
    """In each worker: SIGTERM (e.g. sent to the whole process group) requests the stop too."""
    stop = _Stop(Path(stop_file) if stop_file else None)
    signal.signal(signal.SIGTERM, stop.request)


def _local(
    todo: list[tuple[RunRequest, float]], n_jobs: int, deadline: float | None, left: list,
    control: RunControl, stop: _Stop, partial: bool = False, claim: Any = None,
) -> Iterator[tuple[RunRequest, tuple]]:  # fmt: skip
    """Run ``(request, estimated seconds left)`` pairs in their order (:func:`run_order`),
    ``n_jobs`` at a time; with a ``deadline`` (a ``time.time()``), start only runs whose estimate
    ends before it (any run, with ``partial``: it checkpoints at the deadline), and put the
    others in ``left``.
    ``claim(request)``: False skips the request (another sweep has it)."""
    queue = list(todo)

    def next_fitting() -> RunRequest | None:
        while True:
            i = None if stop.requested else pick_next(queue, time.time(), deadline, partial)
            if i is None:
                return None
            req = queue.pop(i)[0]
            if claim is None or claim(req):
                return req

    if n_jobs == 1:
        while (req := next_fitting()) is not None:
            yield req, execute(req, control)
        left.extend(r for r, _ in queue)
        return
    # spawn: no fork of numba/torch thread pools; runs are submitted one by one as workers free up
    stop_file = str(control.stop_file) if control.stop_file else None
    with ProcessPoolExecutor(max_workers=n_jobs, mp_context=mp.get_context("spawn"),
                             initializer=_worker_init, initargs=(stop_file,)) as pool:  # fmt: skip
        running: dict[Any, RunRequest] = {}
        while True:
            while len(running) < n_jobs and (req := next_fitting()) is not None:
                running[pool.submit(execute, req, control)] = req
            if not running:
                break
            done, _ = wait(running, return_when=FIRST_COMPLETED, timeout=5.0)
            for fut in done:
                yield running.pop(fut), fut.result()
    left.extend(r for r, _ in queue)


def _dask(
    todo: list[RunRequest], address: str, control: RunControl
) -> Iterator[tuple[RunRequest, tuple]]:
    from distributed import Client
    from distributed import as_completed as dask_completed

    with Client(address) as client:
        futures = client.map(execute, todo, control=control, pure=False)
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
    checkpoint_every: tuple[int | None, float] | None = None,
    partial: bool = False,
    agents: Sequence[str] | None = None,
    tasks: Sequence[str] | None = None,
) -> SweepReport:
    """Run (or resume) the sweep in ``source``; arguments given here win over the file's.

    Runs with a checkpoint continue first, the nearest to its end first, then the others start
    longest first (:func:`run_order`; by :func:`fml.experiment.cost.estimate`, times
    :func:`fml.experiment.cost.work_left` of a run's checkpoint: the training steps and the
    evaluations still ahead of it). With a ``deadline`` (seconds since the epoch) no run starts
    whose estimate would end after it (``partial``: any run starts until the deadline) and the
    runs still going at the deadline checkpoint and stop (local runs only); not started ones are
    in ``report.left``, stopped ones in ``report.interrupted``. SIGTERM stops the same way, at once.
    ``checkpoint_every``: ``(steps, seconds)`` as ``train --checkpoint-every`` parses it;
    ``(0, 0)`` turns checkpoints off; None: the file's ``checkpoint_every``, else every 5 min.
    ``agents``, ``tasks``: run only these agents' (tasks') runs of the sweep (the same run ids;
    e.g. one process per group of agents on a shared store).
    """
    import fml

    if not fml.CPU_PINNED:
        raise RuntimeError("FML_CPU_PIN=off: runs would not match stored runs; sweeps refuse it")
    cfg = only_agents(load_sweep(source, store=str(store) if store else None, n_jobs=n_jobs,
                                 scheduler=scheduler), agents, tasks)  # fmt: skip
    st = ResultsStore(cfg.store)
    st.clean_partial()
    report = SweepReport(cfg)
    stored = store_index([cfg.store])

    def claim(req: RunRequest) -> bool:
        """Claim a run just before it starts; skip it if another sweep has it or has stored it."""
        if not st.claim(req.run_id):
            report.elsewhere.append(req.run_id)
            return False
        if st.status(req.run_id) == "ok":  # finished by another sweep meanwhile
            st.release(req.run_id)
            report.reused.append(req.run_id)
            return False
        return True

    ck_root = Path(cfg.store) / ".checkpoints"
    if checkpoint_every is None:
        checkpoint_every = checkpoint.parse_every(cfg.checkpoint_every)
    every_steps, every_seconds = checkpoint_every
    control = RunControl(
        checkpoints=None if every_steps == 0 else ck_root,
        every_steps=every_steps or None, every_seconds=every_seconds or 300.0,
        stop_at=deadline, stop_file=ck_root / f"STOP-{os.getpid()}",
    )  # fmt: skip
    todo, started = [], set()
    for req in cfg.runs:
        if st.status(req.run_id) == "ok":
            report.reused.append(req.run_id)
        else:
            secs = estimate(req.task, req.agent, req.steps, stored, req.config_hash,
                            req.config, req.evaluation).seconds  # fmt: skip
            done = checkpoint.latest_step(ck_root / req.run_id)
            if done:
                started.add(req.run_id)
            frac = work_left(req.task, req.agent, done, req.steps, req.config, req.evaluation)
            todo.append((req, secs * frac))
    todo.sort(key=lambda pair: run_order(pair[0].run_id in started, pair[1]))
    t0 = time.perf_counter()
    bar = tqdm(total=len(todo), desc=f"sweep {cfg.name}", unit="run", disable=not progress)
    left: list[RunRequest] = []
    with _Stop(control.stop_file) as stop:
        if cfg.scheduler:
            results = _dask([r for r, _ in todo if claim(r)], cfg.scheduler, control)
        else:
            results = _local(todo, cfg.n_jobs or os.cpu_count() or 1, deadline, left, control,
                             stop, partial, claim)  # fmt: skip
        try:
            for req, (meta, episodes) in results:
                if meta["status"] == "interrupted":
                    report.interrupted[req.run_id] = int(meta["step"])
                else:
                    st.write(req.run_id, episodes, meta)
                    report.ran.append(req.run_id)
                    if meta["status"] != "ok":
                        report.failed[req.run_id] = meta["error"]
                st.release(req.run_id)
                bar.update(1)
                bar.set_postfix(failed=len(report.failed), refresh=False)
        finally:
            for req, _ in todo:
                st.release(req.run_id)  # only this process's claims
    bar.close()
    report.left = [r.run_id for r in left]
    report.wall_seconds = time.perf_counter() - t0
    return report


def only_agents(
    cfg: SweepConfig, agents: Sequence[str] | None, tasks: Sequence[str] | None = None
) -> SweepConfig:
    """``cfg`` with only the runs of ``agents`` and ``tasks`` (None: all); an agent or task the
    sweep lacks is an error naming it. The runs keep their ids: a subset run now and the rest
    run later fill the same store."""
    for flag, wanted, have in (
        ("--agents", agents, sorted({r.agent for r in cfg.runs})),
        ("--tasks", tasks, sorted({r.task for r in cfg.runs})),
    ):
        for name in wanted or ():
            if name not in have:
                close = difflib.get_close_matches(name, have, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ConfigError(f"{flag}: {name!r} is not in sweep {cfg.name!r}"
                                  f"{hint}; its {flag[2:]}: {', '.join(have)}")  # fmt: skip
    runs = tuple(r for r in cfg.runs if (not agents or r.agent in set(agents))
                 and (not tasks or r.task in set(tasks)))  # fmt: skip
    return cfg if len(runs) == len(cfg.runs) else replace(cfg, runs=runs)


def estimate_sweep(
    source: str | Path | Mapping[str, Any], store: str | Path | None = None,
    n_jobs: int | None = None, agents: Sequence[str] | None = None,
    tasks: Sequence[str] | None = None,
) -> str:  # fmt: skip
    """A printable estimate of a sweep's cost: per cell, the runs still to do, hours per run and
    core-hours, where each estimate comes from; the totals and the wall time on the workers."""
    from fml.experiment.cost import estimate_table, makespan

    cfg = only_agents(load_sweep(source, store=str(store) if store else None, n_jobs=n_jobs),
                      agents, tasks)  # fmt: skip
    st = ResultsStore(cfg.store)
    stored = store_index([cfg.store])
    todo = [r for r in cfg.runs if st.status(r.run_id) != "ok"]
    workers = cfg.n_jobs or os.cpu_count() or 1
    ck_root = Path(cfg.store) / ".checkpoints"
    done = {r.run_id: checkpoint.latest_step(ck_root / r.run_id) for r in todo}
    left = {r.run_id: work_left(r.task, r.agent, done[r.run_id], r.steps, r.config, r.evaluation)
            for r in todo}  # fmt: skip
    table = estimate_table(todo, stored, left=left)
    secs = [estimate(r.task, r.agent, r.steps, stored, r.config_hash, r.config,
                     r.evaluation).seconds
            * left[r.run_id] for r in todo]  # fmt: skip
    started = [f"{rid} at step {s}" for rid, s in done.items() if s]
    with pd.option_context("display.width", 160, "display.max_columns", 20):
        body = table.to_string(index=False, float_format=lambda v: f"{v:.2f}") if len(table) else ""
    return (
        f"sweep {cfg.name!r}: {len(cfg.runs)} runs, {len(cfg.runs) - len(todo)} stored, "
        f"{len(todo)} to run\n{body}\n"
        + "".join(f"in progress (checkpointed): {line}\n" for line in started)
        + f"total {sum(secs) / 3600:.1f} core-hours; about {makespan(secs, workers) / 3600:.1f} h "
        f"wall on {workers} workers (longest first). Sources: stored = median of stored runs of "
        "the cell at this budget (variant: of these settings); scaled = stored runs at other "
        "budgets scaled by the cost law; prior = measured one-core times "
        "(fml.experiment.cost.PRIORS), x the settings' measured cost (settings_factor)"
    )
