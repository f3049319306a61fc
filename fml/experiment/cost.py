"""What a run costs before it runs: wall-time estimates from stored runs, or measured priors.

A run's estimate comes from the stored runs of the same task and agent (any store passed in):
the median wall time of those with the same step budget, else their seconds per step scaled to
the budget by the agent's cost law. Without stored runs it comes from :data:`PRIORS`, measured
on one core of the development machine (2.0 GHz Xeon, one run per core). The cost law of a DFM run is
superlinear in its steps (every refit grows trees on all rows so far: about ``N**1.6`` over
5k-100k steps); a baseline's is linear. Estimates are one-core wall seconds.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pandas as pd

PRIORS: dict[tuple[str, str], float] = {
    ("CartPole-v1", "dfm"): 825.0,
    ("fml/AcrobotHeight-v1", "dfm"): 2600.0,
    ("LunarLander-v3", "dfm"): 9000.0,
    ("Pendulum-v1", "dfm"): 1300.0,
    ("Swimmer-v5", "dfm"): 9000.0,
    ("CartPole-v1", "dqn"): 380.0,
    ("fml/AcrobotHeight-v1", "dqn"): 430.0,
    ("LunarLander-v3", "dqn"): 430.0,
    ("CartPole-v1", "sarsa"): 1200.0,
    ("fml/AcrobotHeight-v1", "sarsa"): 1200.0,
    ("LunarLander-v3", "sarsa"): 1200.0,
    ("CartPole-v1", "cem"): 170.0,
    ("fml/AcrobotHeight-v1", "cem"): 160.0,
    ("LunarLander-v3", "cem"): 120.0,
    ("Pendulum-v1", "naf"): 560.0,
    ("Swimmer-v5", "naf"): 580.0,
    ("CartPole-v1", "ppo"): 290.0,
    ("fml/AcrobotHeight-v1", "ppo"): 290.0,
    ("LunarLander-v3", "ppo"): 320.0,
    ("Pendulum-v1", "ppo"): 310.0,
    ("Swimmer-v5", "ppo"): 340.0,
    ("Pendulum-v1", "sac"): 5800.0,
    ("Swimmer-v5", "sac"): 5800.0,
}
"""One-core wall seconds of a 100,000-step run per (task, agent), from the runs measured so far
(docs/baselines.md and docs/dfm-agent.md, round 1; corrected in round 2 by the first paper-scale runs: sarsa CartPole 1,175 s,
ppo 300-360 s, and a DFM LunarLander run still unfinished after 7,860 s; SAC doubled on 2026-12-17
for MKL's portable COMPATIBLE branch, measured 1.95x on a 400-step run); used until the store
holds runs of that cell."""

PRIOR_STEPS = 100_000
DEFAULT_PER_STEP = 0.01
"""Seconds per step for a cell with neither stored runs nor a prior (a guess, flagged as such)."""


def exponent(agent: str) -> float:
    """Exponent of the cost law ``wall ~ steps**p`` of ``agent``."""
    return 1.6 if agent.startswith("dfm") else 1.0


def fraction_left(agent: str, done_steps: int, steps: int) -> float:
    """The fraction of a run's cost still ahead after ``done_steps`` of ``steps`` (by the agent's
    cost law: a DFM run's later steps cost more than its first)."""
    if steps <= 0:
        return 0.0
    return max(0.0, 1.0 - (min(done_steps, steps) / steps) ** exponent(agent))


@dataclass(frozen=True)
class Estimate:
    """One run's estimated one-core wall time and where it came from."""

    seconds: float
    source: str
    """``stored (n)`` (n runs of the cell at this budget), ``scaled (n)`` (other budgets),
    ``prior`` or ``guess``."""


def estimate(task: str, agent: str, steps: int, stored: pd.DataFrame | None = None) -> Estimate:
    """Estimated one-core wall seconds of one run; ``stored`` is a store index
    (:meth:`~fml.experiment.store.ResultsStore.index`) of ok runs."""
    p = exponent(agent)
    if stored is not None and len(stored):
        cell = stored[(stored["task"] == task) & (stored["agent"] == agent)]
        cell = cell[cell["status"] == "ok"].dropna(subset=["wall_s"])
        same = cell[cell["steps"] == steps]
        if len(same):
            return Estimate(float(same["wall_s"].median()), f"stored ({len(same)})")
        if len(cell):
            scaled = cell["wall_s"] * (steps / cell["steps"]) ** p
            return Estimate(float(scaled.median()), f"scaled ({len(cell)})")
    if (task, agent) in PRIORS:
        return Estimate(PRIORS[task, agent] * (steps / PRIOR_STEPS) ** p, "prior")
    return Estimate(DEFAULT_PER_STEP * steps, "guess")


def store_index(stores: Iterable) -> pd.DataFrame:
    """The ok runs of several stores, as one index."""
    from fml.experiment.store import ResultsStore

    frames = [ResultsStore(s).index() for s in stores]
    frames = [f for f in frames if len(f)]
    if not frames:
        return pd.DataFrame(columns=["task", "agent", "steps", "status", "wall_s"])
    df = pd.concat(frames, ignore_index=True)
    return df[df["status"] == "ok"]


def estimate_table(
    runs, stored: pd.DataFrame | None, workers: int = 1, left: dict[str, float] | None = None
) -> pd.DataFrame:
    """Per cell (task, agent, steps): runs, estimated hours per run, core-hours still to spend
    (``left``: the fraction of each run id still to do, from its checkpoint; default all), the
    source."""
    rows = []
    for r in runs:
        e = estimate(r.task, r.agent, r.steps, stored)
        frac = 1.0 if left is None else left.get(r.run_id, 1.0)
        rows.append({"task": r.task, "agent": r.agent, "steps": r.steps, "seconds": e.seconds,
                     "todo": e.seconds * frac, "source": e.source})  # fmt: skip
    if not rows:
        return pd.DataFrame(columns=["task", "agent", "steps", "runs", "h_per_run", "core_h",
                                     "source"])  # fmt: skip
    df = pd.DataFrame(rows)
    out = df.groupby(["task", "agent", "steps"], sort=False).agg(
        runs=("seconds", "size"), h_per_run=("seconds", "mean"), core_h=("todo", "sum"),
        source=("source", "first"),
    )  # fmt: skip
    out["h_per_run"] /= 3600
    out["core_h"] /= 3600
    return out.reset_index()[["task", "agent", "steps", "runs", "h_per_run", "core_h", "source"]]


def makespan(seconds: Iterable[float], workers: int) -> float:
    """Wall seconds of running jobs longest first on ``workers`` workers (greedy list schedule)."""
    loads = np.zeros(max(int(workers), 1))
    for s in sorted(seconds, reverse=True):
        loads[np.argmin(loads)] += s
    return float(loads.max()) if len(loads) else 0.0
