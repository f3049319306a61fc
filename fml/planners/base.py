"""What every planner shares: scoring rollouts and the registry.

Planners are plain numpy over populations ``(pop, horizon, act_dim)``; they work with any model
that has ``rollout`` (see :mod:`fml.types`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fml.numerics import powers
from fml.registry import Registry
from fml.types import ActionSpec, ForwardModel, History, Rollout

PLANNERS: Registry = Registry("planner")
"""Planners by name; ``factory(spec: ActionSpec, config) -> Planner``."""


def discounted_scores(rewards: np.ndarray, discount: float) -> np.ndarray:
    """``sum_h discount**h * rewards[:, h]`` per plan, ``(pop,)``; NaN or inf scores are -inf."""
    weights = powers(discount, rewards.shape[1])  # the same bits on every CPU (fml.numerics)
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


def model_steps_per_decision(config: Any) -> int:
    """Model steps one decision walks under a planner's ``config`` (any registered planner's):
    ``horizon x plans x rounds`` (rounds: RHEA's ``generations``, iCEM's and MPPI's
    ``iterations``, 1 for random shooting; plans as :func:`population_for` sets them from a
    ``budget``); MCTS spends exactly its ``budget``."""
    if not hasattr(config, "horizon"):  # MCTS: a budget of model steps, no horizon
        return int(config.budget)
    rounds = int(getattr(config, "generations", getattr(config, "iterations", 1)))
    pop = population_for(int(config.budget), int(config.horizon), rounds, int(config.population))
    return int(config.horizon) * pop * rounds


def population_for(budget: int, horizon: int, iterations: int, default: int) -> int:
    """Plans per iteration: ``default`` without a budget, else as many as ``budget`` affords.

    A budget (model steps per decision) smaller than one iteration's single plan is an error.
    """
    if budget <= 0:
        return default
    pop = budget // (horizon * iterations)
    if pop < 1:
        raise ValueError(
            f"budget {budget} is too small for horizon {horizon} x {iterations} iteration(s)"
        )
    return pop


def check_common(config) -> None:
    """Validate the fields most planners share (horizon, discount, budget, population)."""
    if getattr(config, "horizon", 1) < 1:
        raise ValueError(f"horizon must be >= 1, got {config.horizon}")
    if not 0.0 < getattr(config, "discount", 1.0) <= 1.0:
        raise ValueError(f"discount must be in (0, 1], got {config.discount}")
    if getattr(config, "budget", 0) < 0:
        raise ValueError(f"budget must be >= 0, got {config.budget}")
    if getattr(config, "population", 1) < 1:
        raise ValueError(f"population must be >= 1, got {config.population}")


def shifted(seq: np.ndarray, last: np.ndarray, axis: int = 0) -> np.ndarray:
    """``seq`` one decision later: its first step along ``axis`` dropped, ``last`` (one step along
    ``axis``) appended. The warm start every planner carries between decisions: a plan ``(H, A)``,
    a distribution's per-step parameters ``(H, ...)``, or elite plans ``(n, H, A)`` with
    ``axis=1``."""
    keep = [slice(None)] * seq.ndim
    keep[axis] = slice(1, None)
    return np.concatenate([seq[tuple(keep)], last], axis=axis)


def best_of(
    plans: np.ndarray, scores: np.ndarray, roll: Rollout
) -> tuple[np.ndarray, float, Rollout]:
    """The best plan of a population, its score and its (batch-1) rollout."""
    i = int(np.argmax(scores))
    sub = Rollout(roll.states[i : i + 1], roll.rewards[i : i + 1], roll.terminated[i : i + 1])
    return plans[i].copy(), float(scores[i]), sub
