"""Planning with a model that knows what it does not know: an ensemble's disagreement shapes the
rewards a planner sees (pessimism, optimism) and cuts rollouts where it runs out (adaptive
horizon). A wrapper, so that every planner works with it unchanged.

The paper's future work (its Section V): the model's error grows with rollout length, and the
agent "solely decides based on its predicted reward". Here, at each predicted step ``h`` of a
plan, with ``u_h`` the members' disagreement (:func:`fml.models.trees.rollout`; state-dimension
spreads in units of the data's spread, averaged):

- the reward becomes ``r_h - penalty * u_h + bonus * u_h`` (pessimism discounts predictions the
  members disagree on; optimism seeks them out, to explore);
- with ``max_disagreement`` finite, a plan's horizon ends before the first step at which the
  summed disagreement ``u_1 + ... + u_h`` exceeds it (the first step always counts): past it,
  each step is scored with the last trusted step's reward, a value-free estimate of the tail.
  (Zeros instead would reward plans for leaving the data where rewards are negative, as on
  Pendulum.) The horizons used are counted (:attr:`ShapedModel.horizons`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from fml.types import History, Rollout


@dataclass(frozen=True)
class Shaping:
    """How disagreement shapes a rollout's rewards (all off: the rewards as predicted)."""

    penalty: float = 0.0
    """Pessimism: subtract ``penalty * u_h`` from each predicted reward."""
    bonus: float = 0.0
    """Optimism: add ``bonus * u_h`` (an exploration bonus)."""
    max_disagreement: float = float("inf")
    """Adaptive horizon: past the step where the summed disagreement exceeds this, score each
    step with the last trusted step's reward."""

    def __post_init__(self) -> None:
        for name in ("penalty", "bonus", "max_disagreement"):
            v = getattr(self, name)
            if not v >= 0:
                raise ValueError(f"{name} must be >= 0, got {v}")

    @property
    def active(self) -> bool:
        return self.penalty > 0 or self.bonus > 0 or np.isfinite(self.max_disagreement)


def shape(roll: Rollout, shaping: Shaping) -> tuple[Rollout, np.ndarray]:
    """The rollout with shaped rewards (:class:`Shaping`), and each plan's horizon used
    ``(pop,)`` (the steps whose own rewards count, at least 1). ``roll.disagreement`` must be
    given."""
    u = roll.disagreement
    if u is None:
        raise ValueError(
            "shaping needs the rollout's disagreement (rollout(..., disagreement=True))"
        )
    pop, H = roll.rewards.shape
    rewards = roll.rewards + (shaping.bonus - shaping.penalty) * u
    used = np.full(pop, H, dtype=np.int64)
    if np.isfinite(shaping.max_disagreement):
        over = np.cumsum(u, axis=1) > shaping.max_disagreement
        cut = np.maximum(np.where(over.any(axis=1), over.argmax(axis=1), H), 1)
        last = rewards[np.arange(pop), cut - 1]
        rewards = np.where(np.arange(H)[None, :] < cut[:, None], rewards, last[:, None])
        used = cut.astype(np.int64)
    return replace(roll, rewards=rewards), used


class ShapedModel:
    """A forward model whose rollouts carry :class:`Shaping`'s rewards (batched as the model it
    wraps: ``rollout(history, actions (pop, H, A))``); anything else is the inner model's.

    ``bonus_scale()`` (optional) multiplies ``shaping.bonus`` at each call (e.g. an exploration
    bonus decaying with the data). :attr:`horizons` counts the plans rolled out (``n``) and the
    horizons they used (``sum``), for reports.
    """

    def __init__(self, inner: Any, shaping: Shaping, bonus_scale: Any = None):
        self.inner = inner
        self.shaping = shaping
        self.bonus_scale = bonus_scale
        self.horizons = {"n": 0, "sum": 0}

    def __getattr__(self, name: str) -> Any:  # obs_dim, act_dim, memory, is_fitted, ...
        if name == "inner":  # (unpickling: before __dict__ is set)
            raise AttributeError(name)
        return getattr(self.inner, name)

    def rollout(self, history: History, actions: np.ndarray) -> Rollout:
        roll = self.inner.rollout(history, actions, disagreement=True)
        shaping = self.shaping
        if self.bonus_scale is not None and shaping.bonus > 0:
            shaping = replace(shaping, bonus=shaping.bonus * float(self.bonus_scale()))
        shaped, used = shape(roll, shaping)
        self.horizons["n"] += int(used.size)
        self.horizons["sum"] += int(used.sum())
        return shaped
