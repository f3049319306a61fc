"""Open-loop prediction error of forward models over rollout length (the paper's horizon question).

A model is fitted on some recorded episodes (:func:`fit_model`, fed as the agent feeds it), then,
from every start step of held-out episodes that leaves ``horizon`` steps, rolled open-loop with
the recorded actions; its predicted states and rewards are compared with the recorded ones at
every depth 1..horizon (:func:`open_loop_error`). Episodes are :class:`fml.types.Trajectory`.

Errors are absolute, and normalised per state dimension by that dimension's standard deviation
in the training data (so dimensions and tasks can share an axis). Metrics over the resulting
tables live in :mod:`fml.analysis.model_error`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from fml.models.decomposed import DecomposedForwardModel, ModelConfig
from fml.types import History, Trajectory


def history_at(traj: Trajectory, t: int, memory: int) -> History:
    """The agent's conditioning window at step ``t`` (padded at the episode start), batch 1."""
    return History.at(traj.obs, traj.actions, t, memory)


def fit_model(
    trajectories: Sequence[Trajectory], config: ModelConfig, seed: int = 0
) -> DecomposedForwardModel:
    """A decomposed model fitted on every transition of ``trajectories`` (as the agent feeds it)."""
    first = trajectories[0]
    model = DecomposedForwardModel(
        first.obs.shape[1], first.actions.shape[1], config, np.random.default_rng(seed)
    )
    m = config.memory
    for tr in trajectories:
        for t in range(tr.length):
            h = history_at(tr, t, m)
            x = model.features(h, tr.actions[t][None])[0]
            last = t == tr.length - 1
            model.add(x, tr.obs[t], tr.obs[t + 1], float(tr.rewards[t]),
                      terminated=last and tr.terminated, ended=last)  # fmt: skip
    model.fit()
    return model


def open_loop_error(
    model,
    trajectories: Sequence[Trajectory],
    horizon: int,
    scale: np.ndarray | None = None,
    max_starts: int = 200,
    rng: np.random.Generator | None = None,
) -> pd.DataFrame:
    """Mean absolute open-loop error at every depth ``1..horizon``.

    Returns a tidy table: ``depth``, ``target`` (``s0..s{D-1}``, ``state`` = mean over normalised
    dims, ``reward``), ``error`` (absolute), ``normalised`` (divided by ``scale``, the per-dim std;
    for the reward, by the std of recorded rewards). Up to ``max_starts`` start steps are drawn.
    """
    rng = rng or np.random.default_rng(0)
    starts = [(i, t) for i, tr in enumerate(trajectories) for t in range(tr.length - horizon + 1)]
    if not starts:
        raise ValueError(f"no episode is {horizon} steps long")
    if len(starts) > max_starts:
        pick = rng.choice(len(starts), size=max_starts, replace=False)
        starts = [starts[k] for k in sorted(pick)]
    D = trajectories[0].obs.shape[1]
    all_obs = np.concatenate([tr.obs for tr in trajectories])
    scale = np.asarray(scale if scale is not None else all_obs.std(axis=0), dtype=float)
    scale = np.where(scale > 0, scale, 1.0)
    r_scale = float(np.concatenate([tr.rewards for tr in trajectories]).std()) or 1.0
    memory = getattr(model, "memory", 1)
    errs_s = np.zeros((len(starts), horizon, D))
    errs_r = np.zeros((len(starts), horizon))
    for k, (i, t) in enumerate(starts):
        tr = trajectories[i]
        h = history_at(tr, t, memory)
        roll = model.rollout(h, tr.actions[t : t + horizon][None])
        errs_s[k] = np.abs(roll.states[0] - tr.obs[t + 1 : t + 1 + horizon])
        errs_r[k] = np.abs(roll.rewards[0] - tr.rewards[t : t + horizon])
    rows = []
    for d in range(horizon):
        for j in range(D):
            e = errs_s[:, d, j].mean()
            rows.append((d + 1, f"s{j}", e, e / scale[j]))
        rows.append((d + 1, "state", np.nan, (errs_s[:, d] / scale).mean()))
        e = errs_r[:, d].mean()
        rows.append((d + 1, "reward", e, e / r_scale))
    return pd.DataFrame(rows, columns=["depth", "target", "error", "normalised"])
