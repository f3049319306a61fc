"""Why a trained DFM agent falls short of a goal: its evaluation with one part made better.

A goal missed by an agent that plans on a learned model can be missed by the model (its
predictions are wrong where the plans go), by the planner (too few or too short plans find
the good ones too rarely), or by the value at the horizon's end. Each is measured by
evaluating the *same* trained agent (the same data, model, value and evaluation episodes)
with one part swapped (:data:`CONDITIONS`):

- ``as trained``: the agent as it is (the same returns as the run's own evaluation there);
- ``true simulator``: its planner plans on the task itself (:class:`SimulatorModel`) instead
  of the learned model; the learned value, if any, still scores the horizon's end; the
  disagreement shaping (pessimism, adaptive horizon) is dropped, a simulator has no ensemble;
- ``planner x4``: the learned model, with four times the planner's population (the same
  horizon and iterations: four times the model steps per decision);
- ``true simulator + planner x4``: both (what the planner's search leaves on the true dynamics);
- ``without the value``: the learned model without the value (agents that have one).

The gap from ``as trained`` to ``true simulator`` is what the model costs, to ``planner x4``
what more search would buy on the model, and ``true simulator + planner x4`` how far the planner
is from the task's best on the true dynamics. Tasks whose state cannot be set from an observation (LunarLander)
have no ``true simulator`` row.

There the model's part is measured directly instead (:func:`model_error`, ``python -m fml
model-error CHECKPOINT``): the agent of a run's checkpoint plays some of the run's evaluation
episodes, and its model is rolled open-loop along them with the actions it took, against what
the task did, the states and the reward at each depth of the planner's horizon.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fml.settings import ConfigError, digest

CONDITIONS = (
    "as trained", "true simulator", "planner x4", "true simulator + planner x4",
    "without the value",
)  # fmt: skip
"""The swaps, in the order reported (module docstring)."""

COLUMNS = ["task", "agent", "seed", "step", "condition", "episode", "return", "length"]
"""Columns of :func:`shortfall_runs`' table: one row per evaluation episode."""


def check_conditions(conditions: Any, key: str = "conditions", swaps_only: bool = False
                     ) -> tuple[str, ...]:  # fmt: skip
    """``conditions`` as a tuple of distinct names of :data:`CONDITIONS` (``swaps_only``: without
    ``as trained``, which a run's own evaluation already is), or a :class:`ConfigError` naming
    ``key`` and the known names."""
    known = [c for c in CONDITIONS if not (swaps_only and c == "as trained")]
    if isinstance(conditions, str) or not isinstance(conditions, Iterable):
        raise ConfigError(f"{key} must be a list of conditions out of {known}, got {conditions!r}")
    out = tuple(conditions)
    bad = [c for c in out if c not in known]
    if bad or len(set(out)) != len(out):
        raise ConfigError(f"{key}: {bad or list(out)} — expected distinct conditions out of "
                          f"{known}")  # fmt: skip
    return out


def swapped(agent: Any, condition: str, task: str) -> Any | None:
    """A shallow copy of the trained DFM ``agent`` with one part swapped (module docstring),
    or None where the condition does not apply (no value; a task without a simulator). The
    copy shares the agent's model and value, which evaluation only reads."""
    from fml.models.shaped import ShapedModel, Shaping
    from fml.models.simulator import SETTERS, SimulatorModel
    from fml.planners import PLANNERS

    if condition not in CONDITIONS:
        raise ConfigError(f"unknown condition {condition!r}; known: {list(CONDITIONS)}")
    c = agent.config
    a = copy.copy(agent)
    discount = float(c.planner_config.discount)
    if condition in ("true simulator", "true simulator + planner x4"):
        if task not in SETTERS:
            return None
        sim = SimulatorModel(task)
        a.eval_world = sim if agent.value is None else ShapedModel(
            sim, Shaping(), None, agent.value, discount)  # fmt: skip
    if condition in ("planner x4", "true simulator + planner x4"):
        pc = c.planner_config
        bigger = dataclasses.replace(pc, population=4 * int(pc.population))
        entry = PLANNERS.get(c.planner)
        a.new_extra = lambda: entry.factory(agent.spec, bigger)
    if condition == "without the value":
        if agent.value is None:
            return None
        shaping = c.shaping(False)
        a.eval_world = agent.model if not shaping.active else ShapedModel(
            agent.model, shaping, None, None, discount, agent.model.reward_scale)  # fmt: skip
    return a


def shortfall(
    agent: Any, task: str, episodes: int, seed: int,
    conditions: Sequence[str] = CONDITIONS,
) -> pd.DataFrame:  # fmt: skip
    """:func:`~fml.experiment.saved.evaluate` the trained ``agent`` under each condition that
    applies, on the same ``episodes`` evaluation episodes (the first reset seeded ``seed``).
    Returns ``condition, episode, return, length`` rows."""
    from fml.experiment.saved import evaluate

    frames = []
    for cond in conditions:
        a = swapped(agent, cond, task)
        if a is None:
            continue
        df = evaluate(a, task, episodes, seed)
        df.insert(0, "condition", cond)
        frames.append(df)
    if not frames:
        return pd.DataFrame(columns=["condition", "episode", "return", "length"])
    return pd.concat(frames, ignore_index=True)


def shortfall_runs(
    task: str, agent: str, params: Mapping[str, Any], seeds: Sequence[int], steps: int,
    episodes: int = 10, conditions: Sequence[str] = CONDITIONS, progress: bool = False,
) -> pd.DataFrame:  # fmt: skip
    """Train ``agent`` with ``params`` on ``task`` for ``steps`` steps on each seed (a DFM run
    does not depend on its budget, so this is the agent a longer run had at ``steps``), then
    :func:`shortfall` on the evaluation episodes of the run's own evaluations (seed + the
    evaluator's offset): one row per condition and episode (:data:`COLUMNS`). Bad input raises
    before any training."""
    from fml.experiment.evaluation import SEED_OFFSET
    from fml.experiment.train import check_steps, prepare, run

    conditions = check_conditions(conditions)
    check_steps(episodes, "episodes")
    specs = [prepare(agent, task, steps, s, params) for s in seeds]
    if not hasattr(specs[0].config, "planner_config"):
        raise ConfigError(f"{agent}: not a forward-model agent (no planner to swap)")
    frames = []
    for spec in specs:
        trained = run(spec, progress=progress).agent
        df = shortfall(trained, spec.task, episodes, spec.seed + SEED_OFFSET, conditions)
        df.insert(0, "step", spec.steps)
        df.insert(0, "seed", spec.seed)
        df.insert(0, "agent", agent)
        df.insert(0, "task", spec.task)
        frames.append(df)
    out = pd.concat(frames, ignore_index=True)
    return out.astype({"seed": "int64", "step": "int64", "episode": "int64", "length": "int64",
                       "return": float})[COLUMNS]  # fmt: skip


def shortfall_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Per task, step and condition: the mean evaluation return over seeds (each seed's mean
    over its episodes), its gain over ``as trained`` (paired by seed) and the seeds it helps."""
    per_seed = runs.groupby(["task", "step", "condition", "seed"], sort=False)["return"].mean()
    rows = []
    for (task, step), s in per_seed.groupby(level=["task", "step"], sort=False):
        s = s.droplevel(["task", "step"])
        base = s.xs("as trained", level="condition")
        for cond in [c for c in CONDITIONS if c in s.index.get_level_values("condition")]:
            v = s.xs(cond, level="condition")
            gain = (v - base).dropna()
            rows.append({"task": task, "step": int(step), "condition": cond,
                         "seeds": len(v), "mean": float(v.mean()),
                         "gain": float(gain.mean()) if len(gain) else np.nan,
                         "seeds_better": f"{int((gain > 0).sum())} of {len(gain)}"})  # fmt: skip
    return pd.DataFrame(rows, columns=["task", "step", "condition", "seeds", "mean", "gain",
                                       "seeds_better"])  # fmt: skip


def shortfall_study(
    agent: str, params: Mapping[str, Any], tasks: Mapping[str, int], seeds: Sequence[int],
    episodes: int = 10, conditions: Sequence[str] = CONDITIONS,
    folder: str = "results/beyond/shortfall", compute: bool = True, progress: bool = False,
) -> tuple[pd.DataFrame, str]:  # fmt: skip
    """:func:`shortfall_runs` of ``agent`` on each task after its number of steps (``tasks``:
    task -> steps), kept in ``folder`` (one ``<task>__<agent>__<steps>.csv`` each, with the
    facts it was computed from beside it: a table of other settings is computed again).
    ``compute=False`` reads the kept tables only and names the missing ones (``python -m fml
    shortfall`` computes them). Returns the runs of every task (:data:`COLUMNS`) and a
    summary line per task."""
    from fml.analysis.tables import load_frame, save_frame
    from fml.experiment.identity import run_hash, run_identity
    from fml.experiment.train import prepare

    conditions = check_conditions(conditions)
    # every task's settings fail before any training; the resolved config's hash keeps a table
    # of another config (e.g. a newer version of a preset under the same parameters) from
    # being read as this one's
    configs = {}
    for task, steps in tasks.items():
        spec = prepare(agent, task, steps, 0, params)
        configs[task] = run_hash(run_identity(spec.task, agent, spec.config, spec.steps))
    frames, lines = [], []
    for task, steps in tasks.items():
        name = f"{task.replace('/', '-')}__{agent}__{int(steps)}"
        facts = {"agent": agent, "params": dict(params), "config": configs[task], "task": task,
                 "steps": int(steps), "seeds": [int(s) for s in seeds],
                 "episodes": int(episodes), "conditions": list(conditions)}  # fmt: skip
        df = load_frame(name, folder, facts)
        if df is not None:
            lines.append(f"{task} after {steps:,} steps: kept ({len(seeds)} seeds, {folder})")
        elif compute:
            df = shortfall_runs(task, agent, params, seeds, steps, episodes, conditions,
                                progress=progress)  # fmt: skip
            save_frame(df, name, folder, facts=facts)
            lines.append(f"{task} after {steps:,} steps: computed ({len(seeds)} seeds)")
        else:
            lines.append(f"{task} after {steps:,} steps: not kept in {folder} (python -m fml "
                         f"shortfall --agent {agent} --env {task} --steps {steps} --seeds "
                         f"{','.join(map(str, seeds))})")  # fmt: skip
            continue
        frames.append(df)
    out = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=COLUMNS)
    return out, "\n".join(lines)


def model_error(
    agent: Any, task: str, episodes: int = 3, seed: int = 0, horizon: int | None = None,
    max_starts: int = 200, refits: Mapping[str, Mapping[str, Any]] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:  # fmt: skip
    """How far a trained forward-model agent's own model is from the task along the agent's
    own path: play ``episodes`` deterministic evaluation episodes (the first reset seeded
    ``seed``; the model learns nothing from them), then roll the model open-loop with the
    recorded actions from up to ``max_starts`` of their steps, ``1..horizon`` deep (default:
    its planner's horizon), against what the task did
    (:func:`fml.models.evaluation.open_loop_error`). Where the simulator cannot stand in for
    the model (LunarLander), this is the model's part of a shortfall, measured directly.

    ``refits`` (label -> :class:`~fml.models.decomposed.ModelConfig` fields, e.g.
    ``{"reward_from=transition": {"reward_from": "transition"}}``): other models fitted on
    the agent's same rows with the same seeds, measured along the same path (would another
    model of the same data have predicted better where the agent went?).

    Returns ``(errors, played)``: ``errors`` as ``open_loop_error`` gives it (``depth``,
    ``target`` ``s0..``/``state``/``reward``, ``error``, ``normalised``) with a ``model``
    column (``as trained``, then the ``refits`` labels), each state dimension normalised by
    its standard deviation over the agent's own training states (what the model was fitted
    on), ``state`` the mean over dimensions, the reward by the played rewards' std;
    ``played``: ``episode, return, length`` of the episodes played."""
    from fml.envs import make_env
    from fml.experiment.recorder import TrajectoryRecorder
    from fml.experiment.saved import evaluate
    from fml.models.evaluation import open_loop_error
    from fml.settings import apply_overrides

    model = getattr(agent, "model", None)
    if model is None or not hasattr(model, "rollout"):
        raise ConfigError(f"{type(agent).__name__}: not a forward-model agent (no model)")
    horizon = int(agent.config.planner_config.horizon if horizon is None else horizon)
    if horizon < 1:
        raise ConfigError(f"horizon must be >= 1, got {horizon}")
    configs = {
        label: apply_overrides(model.config, dict(fields), where=f"refit {label!r}")
        for label, fields in (refits or {}).items()
    }  # bad fields fail before any play
    env = TrajectoryRecorder(make_env(task, seed=seed))
    try:
        played = evaluate(agent, task, episodes, seed, env=env)
    finally:
        env.close()
    long = [tr for tr in env.trajectories if tr.length >= horizon]
    if not long:
        raise ValueError(f"no played episode is {horizon} steps long "
                         f"(lengths {[tr.length for tr in env.trajectories]})")  # fmt: skip
    D, m = model.obs_dim, model.memory
    scale = model.X[:, (m - 1) * D : m * D].std(axis=0)  # the current state of each row
    models = {"as trained": model}
    models.update({label: model.refitted(c) for label, c in configs.items()})
    frames = []
    for label, mod in models.items():
        e = open_loop_error(mod, long, horizon, scale=scale, max_starts=max_starts,
                            rng=np.random.default_rng(seed))  # fmt: skip
        e.insert(0, "model", label)
        frames.append(e)
    return pd.concat(frames, ignore_index=True), played


def sweep_params(sweep_file: str, run_id: str) -> dict[str, Any]:
    """The agent parameters that ``sweep_file`` gives run ``run_id`` (a :class:`ConfigError`
    naming the file if it has no such run)."""
    from fml.experiment.config import load_sweep

    for req in load_sweep(sweep_file).runs:
        if req.run_id == run_id:
            return dict(req.params)
    raise ConfigError(f"{sweep_file}: no run {run_id} in this sweep (give the sweep file that "
                      "made it, or its parameters with --set)")  # fmt: skip


MODEL_ERROR_DEPTHS = (1, 10, 40)
"""The depths :func:`model_error_summary` reports (the faithful agent's horizon is 40)."""


def model_error_study(
    checkpoint_path: str, params: Mapping[str, Any] | None = None, episodes: int = 3,
    horizon: int | None = None, max_starts: int = 200,
    folder: str = "results/beyond/shortfall", compute: bool = True,
    refits: Mapping[str, Mapping[str, Any]] | None = None,
) -> tuple[pd.DataFrame, str]:  # fmt: skip
    """:func:`model_error` of the agent in a run's checkpoint
    (:func:`fml.experiment.saved.load_checkpoint`, with the run's ``params``) on the first
    ``episodes`` start states of the run's own evaluations, kept in ``folder`` as
    ``<run_id>__model_error__<step>.csv`` with the facts it was computed from beside it (read
    back, not computed again, when they match; ``refits``, as :func:`model_error` takes them,
    are in the facts and, when given, the name). Returns the errors with ``task, run_id, seed,
    step`` columns, and a line saying what was measured."""
    from fml.analysis.tables import load_frame, save_frame
    from fml.experiment.checkpoint import read
    from fml.experiment.evaluation import SEED_OFFSET
    from fml.experiment.saved import load_checkpoint
    from fml.experiment.train import check_steps

    check_steps(episodes, "episodes")
    head, _ = read(Path(checkpoint_path))
    refits = {str(k): dict(v) for k, v in (refits or {}).items()}
    name = f"{head['run_id']}__model_error__{int(head['step'])}"
    if refits:
        name += f"__{digest(refits, 8)}"
    facts = {"run_id": head["run_id"], "step": int(head["step"]), "episodes": int(episodes),
             "horizon": horizon, "max_starts": int(max_starts), "refits": refits}  # fmt: skip
    kept = load_frame(name, folder, facts)
    if kept is None:
        if not compute:
            return pd.DataFrame(), f"{name}: not computed yet (python -m fml model-error)"
        agent, info = load_checkpoint(checkpoint_path, dict(params or {}))
        errors, played = model_error(agent, info["task"], episodes, info["seed"] + SEED_OFFSET,
                                     horizon, max_starts, refits)  # fmt: skip
        for k in ("step", "seed", "run_id", "task"):
            errors.insert(0, k, info[k])
        returns = [round(float(r), 1) for r in played["return"]]
        save_frame(errors, name, folder, "", {**facts, "returns": returns})
        kept = errors
    depth = int(kept["depth"].max())
    lines = []
    for label, e in kept.groupby("model", sort=False):
        st = e[(e["target"] == "state") & (e["depth"] == depth)]["normalised"].iloc[0]
        r = e[(e["target"] == "reward") & (e["depth"] == 1)]["normalised"].iloc[0]
        lines.append(f"{name} ({label}): normalised open-loop error {st:.3f} (state, depth "
                     f"{depth}), {r:.3f} (reward, depth 1)")  # fmt: skip
    return kept, "\n".join(lines)


def model_error_summary(errors: pd.DataFrame, depths: Sequence[int] = MODEL_ERROR_DEPTHS
                        ) -> pd.DataFrame:  # fmt: skip
    """One row per run of :func:`model_error_study`'s tables: the normalised open-loop error of
    the state (mean over dimensions) and of the reward at ``depths``, and the supported horizon
    (the deepest step whose state error stays below 0.5 of a standard deviation)."""
    from fml.analysis.model_error import supported_horizon

    cols = ["task", "run_id", "seed", "step", "model"]
    names = [f"{t} at {d}" for t in ("state", "reward") for d in depths]
    rows = []
    if len(errors) and "model" not in errors:
        errors = errors.assign(model="as trained")
    for key, e in errors.groupby(cols, sort=False) if len(errors) else []:
        row = dict(zip(cols, key, strict=True))
        for t in ("state", "reward"):
            for d in depths:
                v = e[(e["target"] == t) & (e["depth"] == d)]["normalised"]
                row[f"{t} at {d}"] = float(v.iloc[0]) if len(v) else np.nan
        row["supported_horizon"] = supported_horizon(e)
        rows.append(row)
    return pd.DataFrame(rows, columns=[*cols, *names, "supported_horizon"])


def kept_model_errors(folder: str = "results/beyond/shortfall") -> pd.DataFrame:
    """Every table :func:`model_error_study` kept in ``folder``, concatenated (empty if none, or
    if ``folder`` is empty)."""
    from fml.analysis.tables import resolve_folder

    paths = sorted(resolve_folder(folder).glob("*__model_error__*.csv")) if folder else []
    if not paths:
        return pd.DataFrame(columns=["task", "run_id", "seed", "step", "model", "depth",
                                     "target", "error", "normalised"])  # fmt: skip
    return pd.concat([pd.read_csv(p) for p in paths], ignore_index=True)
