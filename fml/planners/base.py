"""What every planner shares: scoring rollouts and the registry.

Planners are plain numpy over populations ``(pop, horizon, act_dim)``; they work with any model
that has ``rollout`` (see :mod:`fml.types`).
"""

from __future__ import annotations

import numpy as np

from fml.registry import Registry
from fml.types import ActionSpec, ForwardModel, History, Rollout

PLANNERS: Registry = Registry("planner")
"""Planners by name; ``factory(spec: ActionSpec, config) -> Planner``."""


def discounted_scores(rewards: np.ndarray, discount: float) -> np.ndarray:
    """``sum_h discount**h * rewards[:, h]`` per plan, ``(pop,)``; NaN or inf scores are -inf."""
    weights = discount ** np.arange(rewards.shape[1])
    with np.errstate(invalid="ignore", over="ignore"):
        scores = rewards @ weights
    scores[~np.isfinite(scores)] = -np.inf
    return scores


def evaluate(
    model: ForwardModel, history: History, plans: np.ndarray, discount: float
) -> tuple[np.ndarray, Rollout]:
    """Roll ``plans (pop, H, A)`` through ``model``; return ``scores (pop,)`` and the rollout."""
    roll = model.rollout(history, plans)
    return discounted_scores(roll.rewards, discount), roll


def random_plans(spec: ActionSpec, rng: np.random.Generator, pop: int, horizon: int) -> np.ndarray:
    """Uniformly random plans ``(pop, horizon, act_dim)``."""
    return spec.sample(rng, (pop, horizon))


def clip_plans(spec: ActionSpec, plans: np.ndarray) -> np.ndarray:
    """Keep box actions within bounds (discrete plans are returned as they are)."""
    if spec.discrete:
        return plans
    return np.clip(plans, spec.low, spec.high)
