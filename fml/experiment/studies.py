"""The computations behind the notebooks, one function per study; each returns tidy tables.

Notebooks only call these and the plots in :mod:`fml.analysis.plots`, so everything a notebook
shows is reachable from tests.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from fml.agents import space_kind
from fml.analysis.model_error import supported_horizon
from fml.envs import make_env, resolve
from fml.experiment.cost import PIECE_COST_TABLES, projected_ratios
from fml.experiment.planning import evaluate_planner
from fml.experiment.train import RunResult, prepare, run
from fml.models import ModelConfig
from fml.models.evaluation import fit_model, history_at, open_loop_error
from fml.planners import PLANNERS
from fml.settings import ConfigError, digest
from fml.types import Trajectory

# -- tables computed inside notebooks, saved (and reused) beside their figures ----------------------


def cached_frames(
    names: Sequence[str], folder: str | None, facts: Mapping[str, Any],
    compute: Callable[[], Any], stamp: str = "", reuse: bool = False,
) -> Any:  # fmt: skip
    """The tables a notebook computes, saved as ``<folder>/<name>.csv`` (with a ``.json`` of the
    ``facts`` they came from). With ``reuse``, tables saved from exactly these ``facts`` are read
    instead of computed, so that a scale's figures regenerate without computing. ``compute``
    returns one frame or a tuple of ``len(names)`` frames; so does this function."""
    from fml.analysis.tables import load_frame, save_frame

    facts = dict(facts)
    if reuse:
        found = [load_frame(n, folder, facts) for n in names]
        if all(f is not None for f in found):
            return found[0] if len(names) == 1 else tuple(found)
    out = compute()
    frames = (out,) if len(names) == 1 else tuple(out)
    for name, frame in zip(names, frames, strict=True):
        save_frame(frame, name, folder, stamp, facts)
    return out


# -- 03 benchmark -----------------------------------------------------------------------------------


def benchmark_runs(
    sweeps: Sequence[str | Mapping[str, Any]], compute: bool = True, n_jobs: int | None = None,
) -> tuple[pd.DataFrame, str]:  # fmt: skip
    """The episodes of every run of ``sweeps`` (files or mappings) and a summary.

    ``compute=True`` runs what the store lacks (resumable). ``compute=False`` computes nothing:
    the stored runs are read, and the missing ones are listed with their estimated cost (the
    paper-scale reproduction from committed runs)."""
    from fml.experiment.config import load_sweep
    from fml.experiment.store import ResultsStore
    from fml.experiment.sweep import estimate_sweep, sweep

    frames, texts = [], []
    for src in sweeps:
        if compute:
            report = sweep(src, n_jobs=n_jobs)
            frames.append(report.episodes())
            texts.append(report.summary())
            continue
        cfg = load_sweep(src)
        frames.append(ResultsStore(cfg.store).load([r.run_id for r in cfg.runs]))
        texts.append(estimate_sweep(src, n_jobs=n_jobs))
    episodes = pd.concat(frames, ignore_index=True).drop_duplicates(["run_id", "episode"])
    return episodes, "\n".join(texts)


# -- 00 quickstart ----------------------------------------------------------------------------------


def quickstart_run(task: str = "CartPole-v1", steps: int = 3000, seed: int = 0,
                   params: Mapping[str, Any] | None = None) -> RunResult:  # fmt: skip
    """Train the faithful DFM agent and keep it (for a look at its last plan and trees)."""
    return run(prepare("dfm", task, steps, seed, params), progress=True, keep_agent=True)


def feature_names(obs_dim: int, act_dim: int, memory: int) -> list[str]:
    """Names of the model's input columns: ``s(t-1)[0] .. s(t)[D-1], a(t-1)[0] .. a(t)[A-1]``."""

    def lag(k):
        return "t" if k == 0 else f"t-{k}"

    names = [f"s({lag(memory - 1 - i)})[{d}]" for i in range(memory) for d in range(obs_dim)]
    names += [f"a({lag(memory - 1 - i)})[{k}]" for i in range(memory) for k in range(act_dim)]
    return names


def decision_snapshot(agent, task: str) -> dict[str, np.ndarray]:
    """The agent's last decision: candidate plans' predicted states, the chosen plan's predicted
    states and rewards, and what the true simulator gives for the chosen actions from the same
    state (``true_states``, ``true_rewards``)."""
    from fml.models.simulator import SimulatorModel

    plan, hist = agent.last_plan, agent.last_history
    if plan is None:
        raise ValueError("the agent has not planned yet")
    pop_roll = agent.model.rollout(hist, plan.population)
    chosen = agent.model.rollout(hist, plan.actions[None])
    true = SimulatorModel(task).rollout(hist, plan.actions[None])
    return {
        "population_states": pop_roll.states, "population_scores": plan.scores,
        "states": chosen.states[0], "rewards": chosen.rewards[0],
        "true_states": true.states[0], "true_rewards": true.rewards[0],
        "start": hist.obs[0, -1],
    }  # fmt: skip


def compare_runs(runs: Mapping[str, RunResult], n: int = 10) -> pd.DataFrame:
    """One row per labelled run: its episodes, the mean return of its last ``n`` finished
    episodes (Table II's metric), its best episode, the step its best episode ended at, and its
    wall-clock seconds (a rough guide: timings depend on the machine and its load)."""
    rows = []
    for label, res in runs.items():
        ep = res.episodes
        done = ep[~ep["cut"].astype(bool)] if "cut" in ep.columns else ep
        if done.empty:
            done = ep
        best = done.loc[done["return"].idxmax()]
        rows.append({"run": label, "episodes": len(done),
                     f"last{n}_mean": round(float(done["return"].tail(n).mean()), 1),
                     "best": float(best["return"]), "best_at_step": int(best["step"]),
                     "seconds": round(float(res.wall_seconds), 1)})  # fmt: skip
    return pd.DataFrame(rows).set_index("run")


def snapshot_gap(
    snap: Mapping[str, np.ndarray], names: Sequence[str], at: Sequence[int] = (1, 10, 20, 40)
) -> pd.DataFrame:
    """How far the learned model's prediction of the chosen plan lies from the true simulator's,
    ``|model - true|`` per state dimension (rows, ``names``) at ``at`` steps ahead (columns;
    those beyond the plan are left out). From :func:`decision_snapshot`."""
    model, true = np.asarray(snap["states"]), np.asarray(snap["true_states"])
    steps = [k for k in at if 1 <= k <= len(model)]
    gap = np.abs(model - true)  # (horizon, obs_dim)
    return pd.DataFrame(
        {f"{k} ahead": gap[k - 1] for k in steps}, index=list(names)[: gap.shape[1]]
    )


def tree_summary(model, names: Sequence[str], target: int = 0, top: int = 8) -> dict[str, Any]:
    """Depth, size and most important splits of one of the model's trees (``target`` index)."""
    est = model.estimators[target]
    imp = pd.Series(est.feature_importances_, index=list(names)).sort_values(ascending=False)
    t = est.tree_
    root = f"{names[t.feature[0]]} <= {t.threshold[0]:.4g}" if t.node_count > 1 else "(leaf)"
    return {"depth": int(est.get_depth()), "leaves": int(est.get_n_leaves()),
            "nodes": int(t.node_count), "rows": int(t.n_node_samples[0]), "root_split": root,
            "importance": imp.head(top)}  # fmt: skip


# -- 01 model accuracy -------------------------------------------------------------------------------

REGRESSOR_SETUPS: dict[str, dict[str, Any]] = {
    "tree_delta": {"regressor": "tree", "target": "delta"},
    "tree_absolute": {"regressor": "tree", "target": "absolute"},
    "forest": {"regressor": "forest", "target": "delta"},
    "extra_trees": {"regressor": "extra_trees", "target": "delta"},
    "knn": {"regressor": "knn", "target": "delta"},
    "ridge": {"regressor": "ridge", "target": "delta"},
    "mlp": {"regressor": "mlp", "target": "delta"},
}
"""Named model setups compared in the model-accuracy study."""


def collect(task: str, source: str, steps: int, seed: int, params=None) -> list[Trajectory]:
    """Finished episodes of ``source`` (an agent name, e.g. random or dfm) on ``task``."""
    return run(prepare(source, task, steps, seed, params), keep_agent=True).trajectories


def model_accuracy(
    tasks: Sequence[str], sources: Sequence[str], setups: Sequence[str], steps: int,
    seeds: Sequence[int], horizon: int, max_starts: int = 100,
    source_params: Mapping[str, Mapping[str, Any]] | None = None,
    parts_dir: str = "", compute: bool = True,
) -> tuple[pd.DataFrame, pd.DataFrame]:  # fmt: skip
    """Open-loop error over depth 1..horizon for every task x data source x model setup x seed.

    Episodes alternate between fitting and testing. Returns ``(errors, timings)``: errors as
    :func:`~fml.analysis.model_error.open_loop_error` plus task/source/setup/seed; timings with
    fit seconds, predict microseconds per (plan x step) and the supported horizon.

    ``parts_dir`` (paper scale: ``results/paper-accuracy``): each dataset's (task x source x
    seed) tables are kept there as they are computed (with the settings they came from, so other
    settings never read them), so that a long computation can stop and go on later;
    ``compute=False`` then reads what is there and lists what is missing.
    """
    unknown = [s for s in setups if s not in REGRESSOR_SETUPS]
    if unknown:
        raise ValueError(f"unknown model setup {unknown[0]!r}; accepted: {list(REGRESSOR_SETUPS)}")
    errors, timings, missing = [], [], []
    jobs = [(t, s, seed) for t in tasks for s in sources for seed in seeds]
    for task, source, seed in tqdm(jobs, desc="model accuracy", unit="dataset"):
        params = (source_params or {}).get(source)
        if not parts_dir:
            e, t = _accuracy_dataset(task, source, seed, setups, steps, horizon, max_starts, params)
        else:
            from fml.analysis.tables import load_frame, save_frame

            facts = {"task": resolve(task), "source": source, "seed": seed, "setups": list(setups),
                     "steps": steps, "horizon": horizon, "max_starts": max_starts,
                     "source_params": dict(params or {})}  # fmt: skip
            # the settings' digest in the name: other settings of the same dataset (notebook
            # 01's "try this" cells) keep their own tables beside it, never over it
            name = f"{resolve(task).replace('/', '-')}__{source}__s{seed}__{digest(facts, 8)}"
            e, t = (load_frame(f"{name}.{k}", parts_dir, facts) for k in ("errors", "timings"))
            if e is None or t is None:
                if not compute:
                    missing.append(name)
                    continue
                e, t = _accuracy_dataset(task, source, seed, setups, steps, horizon, max_starts,
                                         params)  # fmt: skip
                save_frame(t, f"{name}.timings", parts_dir, "", facts)
                save_frame(e, f"{name}.errors", parts_dir, "", facts)
        if not e.empty:  # a dataset without a long enough test episode adds nothing
            errors.append(e)
            timings.append(t)
    if missing:
        print(f"{len(missing)} of {len(jobs)} datasets not computed yet (compute=True computes "
              f"them, into {parts_dir}): {', '.join(missing)}")  # fmt: skip
    if not errors:
        return pd.DataFrame(columns=_ERROR_COLUMNS), pd.DataFrame(columns=_TIMING_COLUMNS)
    return pd.concat(errors, ignore_index=True), pd.concat(timings, ignore_index=True)


_TIMING_COLUMNS = ["task", "source", "setup", "seed", "rows", "fit_s", "predict_us_per_step",
                   "supported_horizon"]  # fmt: skip
_ERROR_COLUMNS = ["task", "source", "setup", "seed", "depth", "target", "error", "normalised"]


def _accuracy_dataset(
    task: str, source: str, seed: int, setups: Sequence[str], steps: int, horizon: int,
    max_starts: int, params: Mapping[str, Any] | None,
) -> tuple[pd.DataFrame, pd.DataFrame]:  # fmt: skip
    """:func:`model_accuracy` of one dataset: its errors and timings (empty where the run has
    no test episode of ``horizon`` steps)."""
    trajs = collect(task, source, steps, seed, params)
    fit_set, test_set = trajs[0::2], [tr for tr in trajs[1::2] if tr.length >= horizon]
    if not fit_set or not test_set:
        return pd.DataFrame(columns=_ERROR_COLUMNS), pd.DataFrame(columns=_TIMING_COLUMNS)
    scale = np.concatenate([tr.obs for tr in fit_set]).std(axis=0)
    errors, timings = [], []
    for name in setups:
        cfg = ModelConfig(**REGRESSOR_SETUPS[name])
        t0 = time.perf_counter()
        model = fit_model(fit_set, cfg, seed=seed)
        fit_s = time.perf_counter() - t0
        err = open_loop_error(model, test_set, horizon, scale=scale, max_starts=max_starts,
                              rng=np.random.default_rng(seed))  # fmt: skip
        tr = test_set[0]
        plans = np.repeat(tr.actions[None, :horizon], 100, axis=0)
        h = history_at(tr, 0, cfg.memory)
        t0 = time.perf_counter()
        model.rollout(h, plans)
        pred_us = 1e6 * (time.perf_counter() - t0) / (100 * horizon)
        err.insert(0, "seed", seed)
        err.insert(0, "setup", name)
        err.insert(0, "source", source)
        err.insert(0, "task", resolve(task))
        errors.append(err)
        timings.append({"task": resolve(task), "source": source, "setup": name, "seed": seed,
                        "rows": model.n, "fit_s": fit_s, "predict_us_per_step": pred_us,
                        "supported_horizon": supported_horizon(err)})  # fmt: skip
    return pd.concat(errors, ignore_index=True), pd.DataFrame(timings)


def error_at(
    errors: pd.DataFrame, depths: Sequence[int] = (1, 10, 40), target: str = "state"
) -> pd.DataFrame:
    """The mean normalised open-loop error (over seeds) at ``depths`` steps: one row per task,
    data source and model setup, one column per depth (those beyond the rollouts left out). From
    :func:`model_accuracy`'s ``errors``."""
    e = errors[(errors["target"] == target) & errors["depth"].isin(list(depths))]
    table = e.pivot_table(
        index=["task", "source", "setup"], columns="depth", values="normalised", aggfunc="mean"
    )
    table.columns = [f"depth {d}" for d in table.columns]
    return table


# -- 02 planner comparison ---------------------------------------------------------------------------


def planners_for(task: str) -> list[str]:
    """Registered planners that can act in ``task``'s action space."""
    env = make_env(task)
    kind = space_kind(env.action_space)
    env.close()
    return [e.name for e in PLANNERS if kind in e.meta["spaces"]]


def planner_comparison(
    tasks: Sequence[str], budgets: Sequence[int], episodes: int, learned_steps: int,
    seeds: Sequence[int], horizon: int = 40, planners: Sequence[str] | None = None,
    sweep_file: str = "", compute: bool = True,
) -> pd.DataFrame:  # fmt: skip
    """Every planner (or ``planners``) at equal model-step budgets, on the true simulator and on
    the learned model.

    ``world="simulator"``: mean return over ``episodes`` full episodes. ``world="learned"``: the
    DFM agent trained ``learned_steps`` steps with that planner; mean return of its last 5
    episodes. Columns: task, world, planner, budget, seed, mean_return, ms_per_decision.

    ``sweep_file`` (e.g. ``params/sweeps/paper-planners.yaml``): the learned runs are that sweep's,
    kept in its store (resumable, run in the background by ``python -m fml sweep``), and each
    simulator evaluation is kept beside them (``<store>/simulator/``); the file must hold a run
    for every task, planner, budget and seed asked for. ``compute=False`` then computes nothing:
    what is stored is read, and what is missing is listed with the learned runs' estimated cost.
    """
    from fml.models.simulator import supports

    for t in tasks:
        unknown = [p for p in planners or () if p not in planners_for(t)]
        if unknown:
            raise ValueError(
                f"planner {unknown[0]!r} cannot act in {t}; accepted: {planners_for(t)}"
            )
    jobs = [(t, p, b, s) for t in tasks for p in planners_for(t) if not planners or p in planners
            for b in budgets for s in seeds]  # fmt: skip
    if sweep_file:
        return _stored_planner_comparison(jobs, episodes, learned_steps, horizon, sweep_file,
                                          compute)  # fmt: skip
    rows = []
    for task, planner, budget, seed in tqdm(jobs, desc="planners", unit="setting"):
        if supports(task):
            rows.append(_simulator_row(task, planner, budget, seed, episodes, horizon))
        res = run(
            prepare("dfm", task, learned_steps, seed, _planner_params(planner, budget, horizon))
        )
        rows.append(_learned_row(task, planner, budget, seed, res.episodes, res.timings))
    return pd.DataFrame(rows)


def _planner_params(planner: str, budget: int, horizon: int) -> dict[str, Any]:
    """The DFM parameters of one planner comparison setting (MCTS takes no horizon)."""
    extra = {} if planner == "mcts" else {"horizon": horizon}
    return {"planner": planner, "budget": budget, **extra}


def _simulator_row(task: str, planner: str, budget: int, seed: int, episodes: int,
                   horizon: int) -> dict[str, Any]:  # fmt: skip
    setting = _planner_params(planner, budget, horizon)
    extra = {k: v for k, v in setting.items() if k not in ("planner", "budget")}
    r = evaluate_planner(task, planner, budget, episodes, seed, extra)
    return {"task": resolve(task), "world": "simulator", "planner": planner, "budget": budget,
            "seed": seed, "mean_return": r["mean_return"],
            "ms_per_decision": r["ms_per_decision"]}  # fmt: skip


def _learned_row(task: str, planner: str, budget: int, seed: int, episodes: pd.DataFrame,
                 timings: Mapping[str, float]) -> dict[str, Any]:  # fmt: skip
    ep = episodes[~episodes["cut"]]
    ms = 1000 * timings.get("plan", 0.0) / max(timings.get("decisions", 1), 1)
    return {"task": resolve(task), "world": "learned", "planner": planner, "budget": budget,
            "seed": seed, "mean_return": ep["return"].tail(5).mean(),
            "ms_per_decision": ms}  # fmt: skip


def simulator_parts(
    jobs: Sequence[tuple[str, str, int, int]], episodes: int, horizon: int, folder: Path,
    compute: bool = True,
) -> tuple[list[dict[str, Any]], list[str]]:  # fmt: skip
    """The true-simulator rows of the planner comparison's ``jobs`` (task, planner, budget,
    seed), each kept in ``folder`` as one JSON file: read where kept, else computed and kept
    (``compute``) or listed as missing. Returns ``(rows, missing)``; tasks whose simulator
    cannot be set to a state have no row."""
    import json

    from fml.models.simulator import supports

    rows, missing = [], []
    for t, p, b, s in jobs:
        if not supports(t):
            continue
        key = f"{resolve(t).replace('/', '-')}__{p}__b{b}__h{horizon}__e{episodes}__s{s}.json"
        path = folder / key
        if path.exists():
            rows.append(json.loads(path.read_text()))
        elif compute:
            row = _simulator_row(t, p, b, s, episodes, horizon)
            folder.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(".tmp")  # whole or absent, should the process stop here
            tmp.write_text(json.dumps(row, indent=1) + "\n")
            tmp.replace(path)
            rows.append(row)
        else:
            missing.append(f"simulator {key}")
    return rows, missing


def _stored_planner_comparison(
    jobs: Sequence[tuple[str, str, int, int]], episodes: int, learned_steps: int, horizon: int,
    sweep_file: str, compute: bool,
) -> pd.DataFrame:  # fmt: skip
    """:func:`planner_comparison` from a sweep file's store (its docstring)."""
    from fml.experiment.config import load_sweep
    from fml.experiment.store import ResultsStore
    from fml.experiment.sweep import estimate_sweep, sweep

    cfg = load_sweep(sweep_file)
    run_ids = {(t, p, b, s): _run_in(cfg, t, _planner_params(p, b, horizon), s, learned_steps)
               for t, p, b, s in jobs}  # fmt: skip
    # the simulator first: minutes where the learned runs take hours
    rows, missing = simulator_parts(jobs, episodes, horizon, cfg.store / "simulator", compute)
    print(sweep(sweep_file).summary() if compute else estimate_sweep(sweep_file))
    store = ResultsStore(cfg.store)
    for t, p, b, s in jobs:
        path = store.file(run_ids[t, p, b, s])
        meta = store.read_meta(path) if path.exists() else {}
        if meta.get("status") == "ok":
            eps = store.load([run_ids[t, p, b, s]])
            rows.append(_learned_row(t, p, b, s, eps, meta.get("timings", {})))
    if missing:
        print(f"{len(missing)} simulator evaluations not stored (compute=True computes them):")
        print("\n".join("  " + m for m in missing))
    return pd.DataFrame(rows, columns=["task", "world", "planner", "budget", "seed",
                                       "mean_return", "ms_per_decision"])  # fmt: skip


def param_sweep(
    task: str, key: str, values: Sequence[Any], steps: int, seeds: Sequence[int],
    params: Mapping[str, Any] | None = None, sweep_file: str = "", compute: bool = True,
) -> pd.DataFrame:  # fmt: skip
    """The faithful DFM agent with one parameter ``key`` (e.g. ``horizon``, ``mutation_rate``)
    set to each of ``values``, the rest faithful or ``params``. Columns: task, ``key``, seed,
    last10_mean (the mean return of the run's last 10 finished episodes).

    ``sweep_file``: the runs are that sweep's, read from its store (it must hold every value and
    seed at ``steps``); ``compute=False`` then reads what is stored and lists what is missing
    with its estimated cost."""
    jobs = [(v, seed) for v in values for seed in seeds]
    if not sweep_file:
        rows = []
        for v, seed in tqdm(jobs, desc=key, unit="run"):
            res = run(prepare("dfm", task, steps, seed, {**(params or {}), key: v}))
            rows.append(_param_row(task, key, v, seed, res.episodes))
        return pd.DataFrame(rows)
    from fml.experiment.config import load_sweep
    from fml.experiment.store import ResultsStore
    from fml.experiment.sweep import estimate_sweep, sweep

    cfg = load_sweep(sweep_file)
    ids = {}
    for v, seed in jobs:
        ids[v, seed] = _run_in(cfg, task, {**(params or {}), key: v}, seed, steps)
    print(sweep(sweep_file).summary() if compute else estimate_sweep(sweep_file))
    store = ResultsStore(cfg.store)
    rows = []
    for (v, seed), rid in ids.items():
        path = store.file(rid)
        if path.exists() and store.read_meta(path).get("status") == "ok":
            rows.append(_param_row(task, key, v, seed, store.load([rid])))
    return pd.DataFrame(rows, columns=["task", key, "seed", "last10_mean"])


def _run_in(cfg: Any, task: str, params: Mapping[str, Any], seed: int, steps: int) -> str:
    """The id of the run of the faithful DFM agent with ``params`` that sweep ``cfg`` holds
    (matched by run identity, so that ``{"horizon": 40}`` finds the faithful run, whatever
    implementation settings the file adds); a clear error naming the file if it has none."""
    from fml.experiment.config import load_sweep

    want = load_sweep({"tasks": [task], "agents": {"dfm": [dict(params)]}, "seeds": [seed],
                       "steps": steps}).runs[0].run_id  # fmt: skip
    if want not in {r.run_id for r in cfg.runs}:
        raise ConfigError(f"{cfg.source}: no run of dfm with {dict(params)} on {resolve(task)}, "
                          f"seed {seed}, {steps} steps (the parameters ask for it)")  # fmt: skip
    return want


def _param_row(task: str, key: str, value: Any, seed: int, episodes: pd.DataFrame) -> dict:
    ep = episodes[~episodes["cut"]]
    return {"task": resolve(task), key: value, "seed": seed,
            "last10_mean": ep["return"].tail(10).mean()}  # fmt: skip


def horizon_sweep(
    task: str, horizons: Sequence[int], steps: int, seeds: Sequence[int], sweep_file: str = "",
    compute: bool = True,
) -> pd.DataFrame:  # fmt: skip
    """The faithful DFM agent with RHEA at several horizons (population kept at 100); a
    ``sweep_file`` keeps the runs (:func:`param_sweep`)."""
    return param_sweep(task, "horizon", [int(h) for h in horizons], steps, seeds,
                       sweep_file=sweep_file, compute=compute)  # fmt: skip


# -- 04 beyond the paper ----------------------------------------------------------------------------


def horizon_variants(
    horizons: Sequence[int], value: Mapping[str, Any], base: Mapping[str, Any] | None = None,
) -> dict[str, dict[str, Any]]:  # fmt: skip
    """Variants for :func:`ablation_runs` that ask how far ahead the agent must plan, with and
    without a learned value at the horizon's end: ``"horizon H"`` (``base`` with ``horizon=H``)
    and ``"horizon H + value"`` (the same plus ``value``'s settings, e.g. ``{"value": "fitted",
    "value_interval": 250}``) for every H. :func:`fml.analysis.tables.horizon_table` reads the
    labels back."""
    if not horizons or any(int(h) < 1 for h in horizons):
        raise ConfigError(f"horizons must be positive integers, got {list(horizons)}")
    if value.get("value", "none") == "none":
        raise ConfigError(
            f"value must ask for a value (e.g. {{'value': 'fitted'}}), got {dict(value)}"
        )
    out: dict[str, dict[str, Any]] = {}
    for h in horizons:
        plain = {**(base or {}), "horizon": int(h)}
        out[f"horizon {int(h)}"] = plain
        out[f"horizon {int(h)} + value"] = {**plain, **value}
    return out


def planner_budgets(planners: Mapping[str, Mapping[str, Any]]) -> dict[str, int]:
    """Model steps per decision of each planner setting (label -> DFM parameters such as
    ``{"planner": "cem", "iterations": 2, "population": 50}``; ``{}`` is the faithful RHEA),
    resolved as the DFM agent resolves them (:func:`fml.agents.dfm.configure`)."""
    from fml.agents.dfm import configure
    from fml.planners import model_steps_per_decision

    return {label: model_steps_per_decision(configure(dict(p)).planner_config)
            for label, p in planners.items()}  # fmt: skip


def planner_variants(
    planners: Mapping[str, Mapping[str, Any]], models: Mapping[str, Mapping[str, Any]],
    base: Mapping[str, Any] | None = None,
) -> dict[str, dict[str, Any]]:  # fmt: skip
    """Variants for :func:`ablation_runs` that compare planners on several models at an equal
    budget (piece 6 of docs/beyond-the-paper.md): ``"P on M"`` -> ``{**base, **models[M],
    **planners[P]}`` for every planner label P and model label M (e.g. ``{"one tree": {},
    "5 extra trees": {"regressor": "extra_trees", "regressor_params": {"n_estimators": 5}}}``).
    Every planner must walk the same number of model steps per decision
    (:func:`planner_budgets`), else a :class:`ConfigError` lists each one's: the comparison is
    of planners, not of budgets. :func:`fml.analysis.tables.planner_table` reads the labels
    back. A planner that cannot act on a task (MPPI needs box actions) is skipped there by the
    sweep's ``skip_incompatible``."""
    from fml.analysis.tables import PLANNER_MODEL_SEP

    if not planners or not models:
        raise ConfigError("planner_variants needs at least one planner and one model")
    for label in [*planners, *models]:
        if PLANNER_MODEL_SEP in label:
            raise ConfigError(f"label {label!r} contains {PLANNER_MODEL_SEP.strip()!r}: the "
                              "table could not read it back")  # fmt: skip
    budgets = planner_budgets(planners)
    if len(set(budgets.values())) > 1:
        raise ConfigError("planners must walk equal model steps per decision, got "
                          + ", ".join(f"{k}: {v:,}" for k, v in budgets.items()))  # fmt: skip
    return {f"{p}{PLANNER_MODEL_SEP}{m}": {**(base or {}), **mp, **pp}
            for p, pp in planners.items() for m, mp in models.items()}  # fmt: skip


def _variant_agent(label: str, params: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
    """A variant's agent (its ``"agent"`` key, default ``dfm``) and its other parameters."""
    rest = dict(params)
    agent = rest.pop("agent", "dfm")
    if not isinstance(agent, str):
        raise ConfigError(f"variant {label!r}: 'agent' must be an agent's name, got {agent!r}")
    return agent, rest


def _sweep_files(sweep_file: str | Sequence[str]) -> list[str]:
    """One sweep file or several (empty: none)."""
    files = [sweep_file] if isinstance(sweep_file, str) else list(sweep_file)
    return [f for f in files if f]


def ablation_runs(
    variants: Mapping[str, Mapping[str, Any]], tasks: Sequence[str], seeds: Sequence[int],
    steps: int, evaluate_at: Sequence[int], evaluate_episodes: int = 10,
    store: str = "results/beyond", sweep_file: str | Sequence[str] = "", compute: bool = True,
    n_jobs: int | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame, str]:  # fmt: skip
    """The DFM agent's variants (label -> parameters; an ``"agent"`` key among them names
    another registered agent, e.g. ``{"agent": "dfm_plus"}``) on ``tasks`` x ``seeds``, each run with
    evaluations during training: ``(episodes, evaluations, costs, summary)``, with the variant's
    label in the ``agent`` column of each table (so Table II's and the sample-efficiency tools
    compare variants as they compare agents).

    ``sweep_file`` (a sweep of ``dfm`` variants with ``evaluate``, e.g.
    ``params/sweeps/beyond-tuning.yaml``, or a list of such files on one store) replaces the
    other settings; its variants are labelled by matching their parameters to ``variants``.
    Where several files run the same variant, task and seed at different budgets, the longest
    *stored* run serves: a DFM run's episodes and evaluations do not depend on its budget, so a
    20k-step run holds the 10k-step one (the summary says how many shorter runs were so served,
    and whether their evaluations at the steps both have agree). ``costs``: one row per run
    (task, agent, seed, ms per decision, fit seconds, wall seconds, mean horizon used).
    ``compute=False`` reads the stored runs only and lists the missing ones with their
    estimated cost."""
    from fml.experiment.config import load_sweep
    from fml.experiment.store import ResultsStore
    from fml.experiment.sweep import estimate_sweep, sweep

    split = {k: _variant_agent(k, v) for k, v in variants.items()}
    by_agent: dict[str, list[dict[str, Any]]] = {}
    for agent, params in split.values():
        by_agent.setdefault(agent, []).append(params)
    specs: list[Any] = _sweep_files(sweep_file) or [{
        "tasks": list(tasks), "agents": by_agent, "seeds": list(seeds), "steps": int(steps),
        "store": store,
        "evaluate": {"at": list(evaluate_at), "episodes": int(evaluate_episodes)},
    }]  # fmt: skip
    cfgs = [load_sweep(spec) for spec in specs]
    if len({str(c.store) for c in cfgs}) > 1:
        raise ConfigError(f"sweep files {[str(c.source) for c in cfgs]} keep their runs in "
                          "different stores: give files of one store")  # fmt: skip
    labels: dict[str, str] = {}
    cells: dict[tuple[str, str, int], list[tuple[int, str]]] = {}
    for cfg in cfgs:
        for req in cfg.runs:
            match = [k for k, (a, v) in split.items() if a == req.agent and v == req.params]
            if not match:
                raise ConfigError(f"{cfg.source}: a run of {req.agent} with parameters "
                                  f"{req.params} is none of the variants {list(variants)}")  # fmt: skip
            labels[req.run_id] = match[0]
            cells.setdefault((req.task, match[0], req.seed), []).append((req.steps, req.run_id))
    if compute:
        summary = "\n".join(sweep(spec, n_jobs=n_jobs).summary() for spec in specs)
    else:
        summary = "\n".join(estimate_sweep(spec, n_jobs=n_jobs) for spec in specs)
    st = ResultsStore(cfgs[0].store)

    def stored(rid: str) -> bool:
        path = st.file(rid)
        return path.exists() and st.read_meta(path).get("status") == "ok"

    ids, served = [], []
    for runs in cells.values():
        have = sorted(r for r in runs if stored(r[1]))
        if have:
            ids.append(have[-1][1])
            served += [(rid, have[-1][1]) for _, rid in have[:-1]]
    if served:
        summary += "\n" + _served_note(st, served)
    episodes = st.load(ids)
    evaluations = st.load_evaluations(ids)
    rows = []
    for rid in ids:
        meta = st.read_meta(st.file(rid))
        t = meta.get("timings", {})
        rows.append({"task": meta["task"], "agent": labels[rid], "seed": meta["seed"],
                     "ms_per_decision": 1000 * t.get("plan", 0.0) / max(t.get("decisions", 1), 1),
                     "fit_s": t.get("fit", 0.0) + t.get("value_fit", 0.0),
                     "wall_s": meta.get("wall_seconds"),
                     "horizon_used": t.get("horizon_used", float("nan"))})  # fmt: skip
    costs = pd.DataFrame(rows, columns=["task", "agent", "seed", "ms_per_decision", "fit_s",
                                        "wall_s", "horizon_used"])  # fmt: skip
    for df in (episodes, evaluations):
        df["agent"] = df["run_id"].map(labels)
    return episodes, evaluations, costs, summary


def _served_note(st: Any, served: Sequence[tuple[str, str]]) -> str:
    """A line on shorter stored runs served by longer ones (``(short, long)`` run ids): how many,
    and whether the evaluations they share (same step, same episode) are equal."""
    short = st.load_evaluations([s for s, _ in served])
    long = st.load_evaluations([g for _, g in served])
    pair = dict(served)
    short["run_id"] = short["run_id"].map(pair)
    key = ["run_id", "step", "episode"]
    both = short.merge(long, on=key, suffixes=("_short", "_long"))
    same = bool((both["return_short"] == both["return_long"]).all())
    return (f"{len(served)} shorter stored runs served by longer runs of the same variant, task "
            f"and seed; their {len(both)} shared evaluation episodes are "
            + ("identical" if same else "NOT identical (the budget changed the run)"))  # fmt: skip


def _run_seeds(sweep_file: str | Sequence[str], seeds: Sequence[int]) -> set[int]:
    """The seeds the sweep file(s) run, or ``seeds`` where there is none."""
    from fml.experiment.config import load_sweep

    files = _sweep_files(sweep_file)
    return {r.seed for f in files for r in load_sweep(f).runs} if files else set(seeds)


def preset_runs(
    variants: Mapping[str, Mapping[str, Any]], tasks: Sequence[str], seeds: Sequence[int],
    steps: int, evaluate_at: Sequence[int], evaluate_episodes: int = 10,
    tuned_on: Sequence[int] = (), tuning_sweep_file: str | Sequence[str] = "",
    store: str = "results/beyond",
    sweep_file: str = "", compute: bool = True, n_jobs: int | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame, str]:  # fmt: skip
    """:func:`ablation_runs` of a preset and its baseline on *report* seeds, which must not be
    the seeds the preset was tuned on (``tuned_on``, or the seeds of ``tuning_sweep_file``):
    a :class:`ConfigError` naming the shared seeds before anything is computed otherwise."""
    shared = _run_seeds(sweep_file, seeds) & _run_seeds(tuning_sweep_file, tuned_on)
    if shared:
        raise ConfigError(f"preset seeds {sorted(shared)} are also tuning seeds: a preset is "
                          "reported on seeds it was not chosen on")  # fmt: skip
    return ablation_runs(variants, tasks, seeds, steps, evaluate_at, evaluate_episodes,
                         store=store, sweep_file=sweep_file, compute=compute, n_jobs=n_jobs)  # fmt: skip


def long_goal_runs(
    variants: Mapping[str, Mapping[str, Any]], sweep_file: str | Sequence[str] = "",
    store: str = "results/beyond",
) -> tuple[pd.DataFrame, pd.DataFrame, str]:  # fmt: skip
    """The stored runs of a sweep too long to run from a notebook (``sweep_file``, e.g.
    ``params/sweeps/beyond-goals-100k.yaml``: the preset's 100k-step goal runs, hours each;
    ``python -m fml sweep FILE`` makes them), read only: ``(evaluations, swaps, summary)``.
    ``evaluations`` as :func:`ablation_runs` gives them (the variant's label in ``agent``);
    ``swaps`` in :func:`fml.experiment.shortfall.shortfall_table`'s input form: each run's
    swapped evaluations (``evaluate.swaps``) with, as ``as trained``, the same episodes of its
    own evaluation at the same steps. The summary lists the runs still to make (and those
    checkpointed part-way). With no ``sweep_file``: empty tables and a line saying so.
    Both tables are read from the sweep file's own store (as :func:`ablation_runs` reads
    them), whatever ``store`` says: the notebook's ``store`` is where it computes."""
    from fml.experiment.config import load_sweep
    from fml.experiment.evaluation import COLUMNS, SWAP_COLUMNS
    from fml.experiment.store import ResultsStore

    files = _sweep_files(sweep_file)
    if not files:
        return (pd.DataFrame(columns=[*COLUMNS, "run_id"]), pd.DataFrame(columns=SWAP_COLUMNS),
                "no long goal runs at this scale (long_goal_sweep_file is empty)")  # fmt: skip
    _, ev, _, summary = ablation_runs(variants, [], [], 0, [], store=store,
                                      sweep_file=sweep_file, compute=False)  # fmt: skip
    ids = sorted(set(ev["run_id"])) if len(ev) else []
    runs_store = ResultsStore(load_sweep(files[0]).store)
    swaps = runs_store.load_swaps(ids) if ids else pd.DataFrame(columns=SWAP_COLUMNS)
    if len(swaps):
        swaps["agent"] = swaps["run_id"].map(dict(zip(ev["run_id"], ev["agent"], strict=False)))
        key = ["run_id", "step", "episode"]
        own = ev.merge(swaps[key].drop_duplicates(), on=key).assign(condition="as trained")
        swaps = pd.concat([own, swaps], ignore_index=True)[SWAP_COLUMNS]
    return ev, swaps, summary


def _seed_steps(ev: pd.DataFrame) -> set[tuple[int, int]]:
    """The ``(seed, step)`` pairs of evaluations ``ev``."""
    return {(int(a), int(b)) for a, b in ev[["seed", "step"]].drop_duplicates().to_numpy()}


def preset_rechoice(
    evaluations: pd.DataFrame, halves: Mapping[str, Mapping[str, float]],
    baseline: str = "faithful", steps: Sequence[int] | None = None,
    extra_variants: Mapping[str, Mapping[str, Any]] | None = None,
    extra_sweep_file: str | Sequence[str] = "", store: str = "results/beyond",
    compute: bool = True, n_jobs: int | None = None, cost_as: Mapping[str, str] | None = None,
    cost_table: str | pd.DataFrame | Sequence[str | pd.DataFrame] = PIECE_COST_TABLES,
    run_steps: int = 100_000, growth: float = 0.01, max_cost: float = 3.0, tie: float = 0.02,
) -> tuple[pd.DataFrame, str]:  # fmt: skip
    """Each half of a preset (``halves``: half -> {task: goal}, e.g. the discrete and the box
    tasks) chosen on all its tasks by :func:`fml.analysis.tables.preset_choice`
    (docs/beyond-the-paper.md, "Re-choosing the preset on all its tasks"), from ``evaluations``
    (:func:`ablation_runs`' table, the variant's label in ``agent``) and, where given, the stored
    runs of ``extra_variants`` in ``extra_sweep_file`` (further candidates; ``compute=False``
    reads them only). A candidate's ``cost`` is its projected ``run_steps``-step run over the
    faithful agent's on the most expensive task of its half
    (:func:`fml.experiment.cost.projected_ratios` of ``cost_table``, refits growing by
    ``growth``; the kind measured is the candidate's label, or ``cost_as[label]``); above
    ``max_cost`` it is not eligible. A half whose baseline lacks a task has no choice yet: its
    rows are scored on the tasks it has and none is chosen; nor has a half whose baseline lacks a
    seed or evaluation step that a candidate has on one of its tasks, nor one of whose
    candidates lacks runs (it could win once they are in: the summary names it, and the
    complete candidate ahead so far). Returns ``(table, summary)``: one
    row per half and candidate (``half``, ``candidate``, ``score``, ``complete``, ``cost``,
    ``eligible``, ``chosen``, then each task's normalised return), and a line per half."""
    from fml.analysis.tables import preset_choice

    ev = evaluations
    notes = []
    if extra_variants:
        if not _sweep_files(extra_sweep_file):
            raise ConfigError("extra_variants need the sweep file(s) that run them "
                              "(extra_sweep_file)")  # fmt: skip
        _, more, _, extra_summary = ablation_runs(
            extra_variants, [], [], 0, [], store=store, sweep_file=extra_sweep_file,
            compute=compute, n_jobs=n_jobs)  # fmt: skip
        notes.append(extra_summary)
        more = more[more["agent"] != baseline]
        known = set(ev["run_id"]) if "run_id" in ev else set()
        more = more[~more["run_id"].isin(known)] if "run_id" in more else more
        ev = pd.concat([ev, more], ignore_index=True)
    ratio = projected_ratios(cost_table, run_steps, growth).set_index(["task", "kind"])["ratio"]
    have = set(ev.loc[ev["agent"] == baseline, "task"])
    head = ["half", "candidate", "score", "complete", "cost", "eligible", "chosen"]
    frames = []
    for half, goals in halves.items():
        goals = {t: float(g) for t, g in goals.items()}
        ready = {t: g for t, g in goals.items() if t in have}
        missing = [t for t in goals if t not in have]
        names = sorted(set(ev.loc[ev["task"].isin(list(goals)), "agent"]) - {baseline})
        cost = {}
        for name in names:
            kind = (cost_as or {}).get(name, name)
            vals = [ratio.get((t, kind), np.nan) for t in goals]
            cost[name] = float(np.nanmax(vals)) if np.isfinite(vals).any() else np.nan
        if not ready:
            notes.append(f"{half}: no evaluations of {baseline!r} on {sorted(goals)} yet")
            continue
        out = preset_choice(ev, baseline, ready, candidates=names, steps=steps, cost=cost,
                            tie=tie, max_cost=max_cost)  # fmt: skip
        for t in missing:
            out[t] = np.nan
        # the baseline's own runs still to come: a candidate's seed or step it lacks
        short = {}
        for t in ready:
            g = ev[ev["task"] == t]
            if steps is not None:
                g = g[g["step"].isin(list(steps))]
            lack = _seed_steps(g) - _seed_steps(g[g["agent"] == baseline])
            if lack:
                short[t] = sorted({int(seed) for seed, _ in lack})
        if missing:
            out["complete"] = False
            out["chosen"] = False
            notes.append(f"{half}: no choice yet, {baseline!r} has no runs on {missing}")
        elif short:
            out["complete"] = False
            out["chosen"] = False
            notes.append(f"{half}: no choice yet, {baseline!r} lacks runs the candidates have ("
                         + "; ".join(f"{t}: seeds {v}" for t, v in short.items()) + ")")  # fmt: skip
        elif not out["complete"].all():
            # a candidate still to run could win: the choice waits for every one of them
            waiting = out.loc[~out["complete"], "candidate"].tolist()
            lead = out.loc[out["chosen"], ["candidate", "score"]]
            out["chosen"] = False
            notes.append(f"{half}: no choice yet, {len(waiting)} of {len(out)} candidates lack "
                         f"runs ({', '.join(map(repr, waiting))})" + (
                             f"; ahead of the complete ones: {lead['candidate'].iloc[0]!r} "
                             f"(score {lead['score'].iloc[0]:.2f})" if len(lead) else ""))  # fmt: skip
        else:
            pick = out.loc[out["chosen"], "candidate"]
            note = (f"chosen {pick.iloc[0]!r} (score {out.loc[out['chosen'], 'score'].iloc[0]:.2f}"
                    f", cost {out.loc[out['chosen'], 'cost'].iloc[0]:.2f}x)" if len(pick)
                    else "no eligible candidate")  # fmt: skip
            elig = out[out["eligible"] & ~out["chosen"]]
            tied = elig[elig["score"] >= out.loc[out["eligible"], "score"].max() - tie]
            if len(pick) and len(tied):  # the tie-break decided: say against whom
                note += (f"; tied within {tie} with " + ", ".join(
                    f"{r.candidate!r} (score {r.score:.2f}, cost {r.cost:.2f}x)"
                    for r in tied.itertuples()) + ": the cheapest chosen")  # fmt: skip
            notes.append(f"{half}: {note}")
        out.insert(0, "half", half)
        frames.append(out[[*head, *goals]])
    table = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=head)
    return table, "\n".join(notes)


def preset_status(choice: pd.DataFrame, variants: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Whether each half :func:`preset_rechoice` chose (``choice``, its table) is the
    ``dfm_plus`` preset as the code has it (:data:`fml.agents.dfm.DFM_PLUS`, halves named by
    the kind of action space, ``discrete`` and ``box``): one line per half. ``variants``: each
    candidate's parameters (the notebook's ``variants`` and ``choice_variants``; ``agent``:
    dfm unless given). A chosen candidate is compared by the full config it makes, so
    different words for the same agent agree."""
    from fml.agents.dfm import configure, configure_plus

    lines = []
    for half in dict.fromkeys(choice["half"]) if len(choice) else []:
        picked = choice.loc[(choice["half"] == half) & choice["chosen"].astype(bool), "candidate"]
        if not len(picked):
            lines.append(f"{half}: no choice yet; the preset stays as it is")
            continue
        label = str(picked.iloc[0])
        if label not in variants:
            raise ConfigError(f"the chosen {half} candidate {label!r} is not among the variants")
        params = dict(variants[label])
        agent = params.pop("agent", "dfm")
        made = configure_plus(params, half) if agent == "dfm_plus" else configure(params, half)
        fit = {k: v for k, v in params.items() if k == "fit_threads"}
        same = made == configure_plus(fit, half)
        lines.append(f"{half}: the rule chose {label!r}, " + ("which is the preset" if same else
                     "which is NOT the preset in fml.agents.dfm.DFM_PLUS (at the paper scale: "
                     "change it, tag, and make its goal runs again)"))  # fmt: skip
    return lines
