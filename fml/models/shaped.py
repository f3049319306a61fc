"""Planning with a model that knows what it does not know: an ensemble's disagreement shapes the
rewards a planner sees (pessimism, optimism) and cuts rollouts where it runs out (adaptive
horizon). A wrapper, so that every planner works with it unchanged.

The paper's future work (its Section V): the model's error grows with rollout length, and the
agent "solely decides based on its predicted reward". Here, at each predicted step ``h`` of a
plan, with ``u_h`` the members' disagreement (:func:`fml.models.trees.rollout`; state-dimension
spreads in units of the data's spread, averaged):

- the reward becomes ``r_h + (bonus - penalty) * sigma_r * u_h`` (pessimism discounts predictions
  the members disagree on; optimism seeks them out, to explore), ``sigma_r`` the reward's standard
  deviation over the data (:class:`ShapedModel`'s ``reward_unit``), so that one ``penalty`` means
  the same on tasks whose rewards differ in scale (CartPole's 1 a step, Pendulum's 0..-16);
- with ``max_disagreement`` finite, a plan's horizon ends before the first step at which the
  summed disagreement ``u_1 + ... + u_h`` exceeds it (the first step always counts): past it,
  each step is scored with the last trusted step's reward, a value-free estimate of the tail.
  (Zeros instead would reward plans for leaving the data where rewards are negative, as on
  Pendulum.) The horizons used are counted (:attr:`ShapedModel.horizons`).

With a learned value (:class:`~fml.models.value.FittedValue`), a plan's tail is the value
instead: its score becomes ``sum_{h<k} discount**h r_h + discount**k V(s_k)``, ``k`` the
horizon used and ``s_k`` the state reached, nothing after a predicted end (TD-MPC's short
horizon with a value at its end).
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


def shape(roll: Rollout, shaping: Shaping, tail: str = "last") -> tuple[Rollout, np.ndarray]:
    """The rollout with shaped rewards (:class:`Shaping`), and each plan's horizon used
    ``(pop,)`` (the steps whose own rewards count, at least 1). ``roll.disagreement`` must be
    given. ``tail``: what the steps past a cut score: ``"last"`` the last trusted reward,
    ``"zero"`` nothing (a value takes their place: :func:`add_value`)."""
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
        last = rewards[np.arange(pop), cut - 1] if tail == "last" else np.zeros(pop)
        rewards = np.where(np.arange(H)[None, :] < cut[:, None], rewards, last[:, None])
        used = cut.astype(np.int64)
    return replace(roll, rewards=rewards), used


def add_value(roll: Rollout, used: np.ndarray, value: Any, discount: float) -> Rollout:
    """Each plan's value at the end of its horizon, ``used (pop,)`` steps: ``discount *
    V(s)`` added to the last counted step's reward (so a planner discounting by ``discount``
    scores ``discount**k V(s_k)``), where the plan has not ended by then. ``value`` predicts
    states ``(batch, obs_dim)``; rewards past ``used`` should be 0 already."""
    pop = roll.rewards.shape[0]
    rows = np.arange(pop)
    last = used - 1
    end_states = roll.states[rows, last]  # s_k: the state after step k - 1
    alive = ~roll.terminated[rows, last]
    rewards = roll.rewards.copy()
    rewards[rows, last] += np.where(alive, discount * value.predict(end_states), 0.0)
    return replace(roll, rewards=rewards)


class ShapedModel:
    """A forward model whose rollouts carry :class:`Shaping`'s rewards (batched as the model it
    wraps: ``rollout(history, actions (pop, H, A))``); anything else is the inner model's.

    ``bonus_scale()`` (optional) multiplies ``shaping.bonus`` at each call (e.g. an exploration
    bonus decaying with the data); ``reward_unit()`` (optional) multiplies both ``penalty`` and
    ``bonus`` (the reward's spread in the data: :meth:`DecomposedForwardModel.reward_scale`). ``value`` (optional, with ``discount``): a learned value
    scored at each plan's horizon end (:func:`add_value`) once it is fitted. :attr:`horizons`
    counts the plans rolled out (``n``) and the horizons they used (``sum``), for reports.
    """

    def __init__(self, inner: Any, shaping: Shaping, bonus_scale: Any = None, value: Any = None,
                 discount: float = 1.0, reward_unit: Any = None):  # fmt: skip
        self.inner = inner
        self.reward_unit = reward_unit
        self.shaping = shaping
        self.bonus_scale = bonus_scale
        self.value = value
        self.discount = float(discount)
        self.horizons = {"n": 0, "sum": 0}

    def __getattr__(self, name: str) -> Any:  # obs_dim, act_dim, memory, is_fitted, ...
        if name == "inner":  # (unpickling: before __dict__ is set)
            raise AttributeError(name)
        return getattr(self.inner, name)

    def rollout(self, history: History, actions: np.ndarray) -> Rollout:
        valued = self.value is not None and self.value.is_fitted
        shaping = self.shaping
        if shaping.active:
            roll = self.inner.rollout(history, actions, disagreement=True)
            if self.bonus_scale is not None and shaping.bonus > 0:
                shaping = replace(shaping, bonus=shaping.bonus * float(self.bonus_scale()))
            if self.reward_unit is not None and (shaping.bonus > 0 or shaping.penalty > 0):
                unit = float(self.reward_unit())
                shaping = replace(shaping, bonus=shaping.bonus * unit,
                                  penalty=shaping.penalty * unit)  # fmt: skip
            roll, used = shape(roll, shaping, tail="zero" if valued else "last")
        else:
            roll = self.inner.rollout(history, actions)
            used = np.full(roll.rewards.shape[0], roll.rewards.shape[1], dtype=np.int64)
        if valued:
            roll = add_value(roll, used, self.value, self.discount)
        self.horizons["n"] += int(used.size)
        self.horizons["sum"] += int(used.sum())
        return roll
