"""What a run costs before it runs: wall-time estimates from stored runs, or measured priors.

A run's estimate comes from the stored runs of the same task and agent (any store passed in):
the median wall time of those with the same step budget, else their seconds per step scaled to
the budget by the agent's cost law. Without stored runs it comes from :data:`PRIORS`, measured
on one core of the development machine (2.0 GHz Xeon, one run per core). The cost law of a DFM run is
superlinear in its steps (every refit grows trees on all rows so far: about ``N**1.6`` over
5k-100k steps); a baseline's is linear. Estimates are one-core wall seconds.

A variant of an agent (a sweep entry with its own settings, e.g. an ensemble) is first priced by
its own stored runs (same config hash); without any, by the faithful agent's prior times
:func:`settings_factor`, the measured cost of its settings; only if neither exists, by the
cell's stored runs whatever their settings.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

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


ENSEMBLE_MEMBER_COST = 0.75
"""Extra wall time per extra ensemble member, as a fraction of the faithful run's, when plans are
rolled through the members' mean (measured at 2-10k steps on CartPole and Pendulum: 5 members
~4x, 10 members 7-9x; docs/beyond-the-paper.md)."""
VALUE_COST = 1.4
"""Wall time of a run with the fitted value over the faithful run's, evaluation episodes aside
(CartPole 10k, value refit every 250 steps, the value predicted through the compiled kernels:
31.2 against 22.1 s of planning and fitting; 2x while the value predicted through sklearn,
benchmarks/value_predict.py)."""
FIT_SHARE = 0.8
"""Share of a long DFM run's time spent refitting its model (the paper's faithful 100k runs and
benchmarks/piece_cost.py's projection: 75-93%); what a growing refit schedule scales."""
PLAN_SHARE = 0.5
"""Share of a faithful run's time that scales with the planner's model steps per decision (iCEM
4x50 walks 2x RHEA's model steps and measured 1.4-2x)."""


def refit_rows(steps: int, growth: float = 0.0, interval: int = 100) -> np.ndarray:
    """The rows at which a ``steps``-step DFM run refits: every ``interval`` steps, or with
    ``growth`` > 0 once the new rows reach ``growth`` of all rows, at least ``interval`` apart
    (``refit=growing``); episode ends aside."""
    out, n = [], interval
    while n <= steps:
        out.append(n)
        n += max(interval, int(growth * n))
    return np.asarray(out, dtype=float)


def refit_work(steps: int, growth: float = 0.0, interval: int = 100) -> float:
    """Rows regrown over a ``steps``-step run's refits (:func:`refit_rows`; each refit regrows
    the trees on all rows so far, whatever the rows since the last)."""
    return float(refit_rows(steps, growth, interval).sum())


def settings_factor(config: dict | None, steps: int = 100_000) -> float:
    """A DFM variant's cost over the faithful agent's, from its full config (a sweep request's
    ``config``): ensemble members rolled through their mean, a fitted value, the planner's model
    steps per decision, a growing refit schedule (its share :data:`FIT_SHARE` scaled by the rows
    it regrows over a ``steps``-step run, :func:`refit_work`). 1.0 for the faithful agent and for
    any other agent. Approximate (measured on the small tasks at 2-10k steps); a variant's own
    stored runs replace it."""
    if not config or "planner_config" not in config:
        return 1.0
    factor = 1.0
    if config.get("refit") == "growing":
        interval = int(config.get("refit_interval", 100))
        share = refit_work(steps, float(config.get("refit_growth", 0.1)), interval) / max(
            refit_work(steps, 0.0, interval), 1.0)  # fmt: skip
        factor *= 1.0 - FIT_SHARE + FIT_SHARE * share
    model = config.get("model") or {}
    if model.get("regressor", "tree") != "tree" and model.get("ensemble_rollout", "mean") == "mean":
        members = int((model.get("regressor_params") or {}).get("n_estimators", 100))
        factor *= 1.0 + ENSEMBLE_MEMBER_COST * (members - 1)
    if config.get("value", "none") != "none":
        factor *= VALUE_COST
    pc = config.get("planner_config") or {}
    steps = _model_steps(config.get("planner", "rhea"), pc)
    if steps:
        factor *= 1.0 - PLAN_SHARE + PLAN_SHARE * steps / FAITHFUL_MODEL_STEPS
    return factor


FAITHFUL_MODEL_STEPS = 100 * 40
"""Model steps per decision of the faithful agent's RHEA (population 100, horizon 40, 1 generation)."""


def _model_steps(planner: str, pc: dict) -> int:
    """Model steps one decision walks (:func:`fml.planners.model_steps_per_decision` on the
    planner's config rebuilt from ``pc``; 0 when ``pc`` is not a whole config of ``planner``)."""
    from fml.planners import PLANNERS, model_steps_per_decision

    try:
        return model_steps_per_decision(PLANNERS.get(planner).config_cls(**pc))
    except (KeyError, TypeError, ValueError):
        return 0


def exponent(agent: str) -> float:
    """Exponent of the cost law ``wall ~ steps**p`` of ``agent``."""
    return 1.6 if agent.startswith("dfm") else 1.0


def fraction_left(agent: str, done_steps: int, steps: int) -> float:
    """The fraction of a run's cost still ahead after ``done_steps`` of ``steps`` (by the agent's
    cost law: a DFM run's later steps cost more than its first)."""
    if steps <= 0:
        return 0.0
    return max(0.0, 1.0 - (min(done_steps, steps) / steps) ** exponent(agent))


def work_left(
    task: str, agent: str, done_steps: int, steps: int, config: dict | None = None,
    evaluation: Any = None,
) -> float:  # fmt: skip
    """The fraction of a run's cost still ahead after ``done_steps`` of ``steps``, its evaluation
    priced apart: the training steps by :func:`fraction_left`, and the evaluation points still
    ahead (those after ``done_steps``) at their share of the run's cost as :func:`prior_parts`
    prices it. A run near its last step with its last evaluation still to come thus keeps that
    evaluation's cost (on the Swimmer at 100k about half an hour of one core), where
    :func:`fraction_left` alone would call it nearly done. Without a prior or an evaluation, the
    same as :func:`fraction_left`."""
    train = fraction_left(agent, done_steps, steps)
    parts = prior_parts(task, agent, steps, config, evaluation)
    if parts is None or parts[1] <= 0.0:
        return train
    train_s, eval_s = parts
    ahead = evaluation_decisions(task, evaluation, config, after=done_steps)
    eval_left = eval_s * ahead / evaluation_decisions(task, evaluation, config)
    return (train_s * train + eval_left) / (train_s + eval_s)


@dataclass(frozen=True)
class Estimate:
    """One run's estimated one-core wall time and where it came from."""

    seconds: float
    source: str
    """``stored (n)`` (n runs of the cell at this budget), ``scaled (n)`` (other budgets),
    ``prior`` or ``guess``."""


def _from_runs(runs: pd.DataFrame, steps: int, p: float, tag: str = "",
               note: str = "") -> Estimate | None:  # fmt: skip
    """The median of ``runs`` at this budget, else their wall times scaled to it by the cost law
    ``steps**p``; None without runs."""
    same = runs[runs["steps"] == steps]
    if len(same):
        return Estimate(float(same["wall_s"].median()), f"{tag}stored ({len(same)}{note})")
    if len(runs):
        scaled = runs["wall_s"] * (steps / runs["steps"]) ** p
        return Estimate(float(scaled.median()), f"{tag}scaled ({len(runs)}{note})")
    return None


SWAP_PLANS = {"true simulator": 1.0, "planner x4": 4.0, "true simulator + planner x4": 4.0,
              "without the value": 1.0}  # fmt: skip
"""Decisions of one evaluation episode under each swap (:mod:`fml.experiment.shortfall`), in
the agent's own decisions: four times the plans cost about four times as much (the true
simulator priced as the model: a guess)."""


def episode_limit(task: str) -> int:
    """The task's episode length limit (1,000 where it has none)."""
    import gymnasium as gym

    import fml.envs  # noqa: F401 (registers fml/ tasks)

    try:
        return int(gym.spec(task).max_episode_steps or 1000)
    except Exception:  # noqa: BLE001 (an unknown id: the sweep's checks name it elsewhere)
        return 1000


def evaluation_decisions(
    task: str, evaluation: Any, config: dict | None = None, after: int | None = None
) -> float:
    """Decisions a run's evaluation episodes take at most (every episode to the task's limit):
    ``evaluation.episodes`` at each of ``evaluation.at``, and the swaps at ``swaps_at`` priced
    by :data:`SWAP_PLANS`, ``swaps_episodes`` each (those that do not apply left out: no value,
    no simulator); with ``after``, only the points after that training step (those still ahead
    of a run checkpointed there)."""
    if evaluation is None:
        return 0.0
    from fml.models.simulator import SETTERS

    limit = float(episode_limit(task))
    ahead = [a for a in evaluation.at if after is None or a > after]
    n = evaluation.episodes * limit * len(ahead)
    if evaluation.swaps:
        per_point = limit * (evaluation.swaps_episodes or evaluation.episodes)
        has_value = (config or {}).get("value", "none") != "none"
        swaps = [c for c in evaluation.swaps
                 if not ("simulator" in c and task not in SETTERS)
                 and not (c == "without the value" and not has_value)]  # fmt: skip
        points = sum(1 for a in evaluation.swaps_at or evaluation.at if after is None or a > after)
        n += per_point * points * sum(SWAP_PLANS.get(c, 1.0) for c in swaps)
    return n


def prior_parts(
    task: str, agent: str, steps: int, config: dict | None = None, evaluation: Any = None
) -> tuple[float, float] | None:
    """A run's one-core seconds by :data:`PRIORS`, in two parts: ``(training, evaluation)``;
    None where the task has no prior for the agent (a DFM variant uses the faithful agent's,
    times :func:`settings_factor`). The evaluation's decisions (:func:`evaluation_decisions`,
    DFM agents only) are priced at the planning share of a training step's cost (the priors' runs
    had no evaluation episodes)."""
    base = "dfm" if agent.startswith("dfm") else agent  # dfm_plus: the faithful agent's prior
    if (task, base) not in PRIORS:
        return None
    p = exponent(agent)
    prior = PRIORS[task, base]
    training = settings_factor(config, steps) * prior * (steps / PRIOR_STEPS) ** p
    n_eval = evaluation_decisions(task, evaluation, config) if agent.startswith("dfm") else 0
    if not n_eval:
        return training, 0.0
    fixed = {**(config or {}), "refit": "fixed"}  # a decision's cost, not the refits'
    per_decision = ((1.0 - FIT_SHARE) * settings_factor(fixed, steps) * prior / PRIOR_STEPS
                    * (steps / PRIOR_STEPS) ** (p - 1.0))  # fmt: skip
    return training, n_eval * per_decision


def estimate(
    task: str, agent: str, steps: int, stored: pd.DataFrame | None = None,
    config_hash: str | None = None, config: dict | None = None, evaluation: Any = None,
) -> Estimate:  # fmt: skip
    """Estimated one-core wall seconds of one run; ``stored`` is a store index
    (:meth:`~fml.experiment.store.ResultsStore.index`) of ok runs; ``config_hash`` and ``config``
    (a request's) price a variant by its own stored runs, else by :func:`settings_factor`.
    A DFM run priced by a prior (no stored runs) also pays for its ``evaluation`` (a sweep
    request's, :class:`~fml.experiment.evaluation.Evaluation`): its decisions
    (:func:`evaluation_decisions`) at the planning share of a training step's cost (the
    priors' runs had no evaluation episodes; stored runs' wall times include theirs)."""
    p = exponent(agent)
    factor = settings_factor(config, steps)
    cell = pd.DataFrame(columns=["steps", "wall_s"])
    if stored is not None and len(stored):
        cell = stored[(stored["task"] == task) & (stored["agent"] == agent)]
        cell = cell[cell["status"] == "ok"].dropna(subset=["wall_s"])
        if config_hash and "config_hash" in cell:
            own = _from_runs(cell[cell["config_hash"] == config_hash], steps, p, "variant ")
            if own:
                return own
        if factor == 1.0:  # the faithful agent, a baseline: the cell's runs of the same cost
            same = cell
            if "config" in cell:  # not the costlier variants beside it (ensembles: 5x)
                same = cell[[settings_factor(c, steps) == 1.0 for c in cell["config"]]]
            if e := _from_runs(same, steps, p):
                return e
    tag = "" if factor == 1.0 else f" x {factor:.1f}"
    if (parts := prior_parts(task, agent, steps, config, evaluation)) is not None:
        if parts[1]:
            n_eval = evaluation_decisions(task, evaluation, config)
            tag += f" + {n_eval / 1000:.0f}k evaluation decisions"
        return Estimate(sum(parts), f"prior{tag}")
    # a variant with neither runs of its own nor a prior: the cell's runs, whatever their settings
    return _from_runs(cell, steps, p, note=", any settings") or Estimate(
        factor * DEFAULT_PER_STEP * steps, f"guess{tag}"
    )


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
        e = estimate(
            r.task,
            r.agent,
            r.steps,
            stored,
            r.config_hash,
            r.config,
            getattr(r, "evaluation", None),
        )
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


# --- the measured cost of each piece (benchmarks/piece_cost.py), projected to a long run --------

PIECE_COST_TABLE = "results/beyond/piece_cost.csv"
"""The table ``benchmarks/piece_cost.py --csv`` wrote on 2026-12-19 (AMD EPYC, 2 cores, beside a
sweep on the other core; its ``.json`` says how): per task, kind and rows of random play, ms per
decision, seconds per model refit and per value fit."""

PIECE_COST_TABLES: tuple[str, ...] = (PIECE_COST_TABLE, "results/beyond/piece_cost_ends.csv")
"""Every kept table of :data:`PIECE_KINDS`' costs, first the 2026-12-19 table; then the
2026-12-21 one (``--tasks CartPole-v1 fml/AcrobotHeight-v1 LunarLander-v3 --kinds
"faithful;+ pessimism;+ pessimism + learned ends"``, beside two sweeps): the kind with learned
episode ends, measured with the faithful agent and ``+ pessimism`` in the same run (its ratio is
over that run's faithful agent). Where two tables price a kind on a task, the first serves."""

_ET5 = {"regressor": "extra_trees", "regressor_params": {"n_estimators": 5}}
PIECE_KINDS: dict[str, tuple[str, dict]] = {
    "faithful": ("dfm", {}),
    "ensemble": ("dfm", _ET5),
    "ensemble K=3": ("dfm", {**_ET5, "regressor_params": {"n_estimators": 3}}),
    "+ pessimism": ("dfm", {**_ET5, "pessimism": 1.0}),
    "+ adaptive horizon": ("dfm", {**_ET5, "max_disagreement": 2.0}),
    "+ value": ("dfm", {"value": "fitted", "value_interval": 500}),
    "+ exploration": ("dfm", {**_ET5, "optimism": 1.0}),
    "ensemble + value": ("dfm", {**_ET5, "value": "fitted", "value_interval": 250}),
    "preset v1": ("dfm_plus", {"preset": 1}),
    "+ pessimism + learned ends": ("dfm", {**_ET5, "pessimism": 1.0, "termination": "learned"}),
}
"""The kinds ``benchmarks/piece_cost.py`` measures: label -> (agent, parameters). The preset is
pinned to version 1, the one measured in :data:`PIECE_COST_TABLE` (labelled ``preset
(dfm_plus)`` there until version 2 existed); version 2's discrete half is ``+ pessimism`` and its
box half version 1's."""


def value_interval(agent: str, params: dict) -> int:
    """Steps between a kind's value fits (0: it has no value; ``dfm_plus`` version 1 refits its
    value every 250 steps where it has one)."""
    if agent == "dfm_plus":
        return int(params.get("value_interval", 250))
    return int(params.get("value_interval", 500)) if params.get("value", "none") != "none" else 0


def projected_seconds(
    table: pd.DataFrame, steps: int, intervals: dict[str, int] | None = None,
    growth: float = 0.0, interval: int = 100,
) -> pd.Series:  # fmt: skip
    """One-core seconds of planning and fitting of a ``steps``-step run per kind of ``table``
    (one task's rows of a :data:`PIECE_COST_TABLE`-like table: ``kind``, ``rows``,
    ``ms_per_decision``, ``fit_s``, ``value_fit_s``): a decision every step and a refit at
    :func:`refit_rows` (``growth`` > 0: the growing schedule), each priced by interpolating the
    measurements in the rows the run had then (flat outside them); a value fit every
    ``intervals[kind]`` steps (missing or 0: none). Evaluation episodes aside."""
    out = {}
    grid = np.arange(interval, steps + 1, interval)
    fits = refit_rows(steps, growth, interval)
    for kind, g in table.groupby("kind", sort=False):
        g = g.sort_values("rows")
        rows = g["rows"].to_numpy(float)
        plan = np.interp(grid, rows, g["ms_per_decision"].to_numpy()) * interval / 1e3
        fit = np.interp(fits, rows, g["fit_s"].to_numpy())
        every = int((intervals or {}).get(str(kind), 0))
        vgrid = np.arange(every, steps + 1, every) if every > 0 else np.empty(0)
        vfit = np.interp(vgrid, rows, g["value_fit_s"].to_numpy()).sum() if len(vgrid) else 0.0
        out[kind] = float(plan.sum() + fit.sum() + vfit)
    return pd.Series(out, dtype=float)


def projected_ratios(
    table: pd.DataFrame | str | Sequence[pd.DataFrame | str] = PIECE_COST_TABLE,
    steps: int = 100_000, growth: float = 0.0, baseline: str = "faithful",
) -> pd.DataFrame:  # fmt: skip
    """Each kind's projected ``steps``-step run (:func:`projected_seconds`, refits under
    ``growth``) over the ``baseline`` kind's on the fixed schedule, per task: columns ``task``,
    ``kind``, ``ratio``, ``hours`` (the kind's projected one-core hours). Value intervals come
    from :data:`PIECE_KINDS` (a kind not there: no value). A relative path is the project's.
    Several tables (e.g. :data:`PIECE_COST_TABLES`): each kind's ratio over its own table's
    baseline (measured side by side), a task and kind from the first table that has them."""
    if not isinstance(table, (str, pd.DataFrame)):
        parts = [projected_ratios(t, steps, growth, baseline) for t in table]
        if not parts:
            raise ValueError("projected_ratios: no cost tables")
        out = pd.concat(parts, ignore_index=True)
        return out.drop_duplicates(["task", "kind"], keep="first").reset_index(drop=True)
    if isinstance(table, str):
        from fml.paths import PROJECT_ROOT

        path = Path(table)
        table = pd.read_csv(path if path.is_absolute() else PROJECT_ROOT / path)
    intervals = {k: value_interval(a, p) for k, (a, p) in PIECE_KINDS.items()}
    rows = []
    for task, g in table.groupby("task", sort=False):
        base = projected_seconds(g, steps, intervals).get(baseline, np.nan)
        for kind, sec in projected_seconds(g, steps, intervals, growth).items():
            rows.append({"task": task, "kind": kind, "ratio": sec / base, "hours": sec / 3600})
    return pd.DataFrame(rows, columns=["task", "kind", "ratio", "hours"])
