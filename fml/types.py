"""Protocols and shape conventions shared by every layer of ``fml``.

Shapes are the API. Throughout the package:

- ``obs_dim`` is the length of a (flat, Box) observation, ``act_dim`` the length of an action.
  A discrete action is an integer stored in an ``act_dim = 1`` float array.
- A *history* is what a forward model conditions on: the last ``memory`` observations
  ``obs (batch, memory, obs_dim)`` (oldest first, the current one last) and the ``memory - 1``
  actions taken between them ``act (batch, memory - 1, act_dim)``.
- A population of plans is ``actions (pop, horizon, act_dim)``.
- ``model.rollout(history, actions)`` returns predicted ``states (pop, horizon, obs_dim)``,
  ``rewards (pop, horizon)`` and ``terminated (pop, horizon)`` (bool); rewards after a predicted
  termination are 0.
- Planner scores are ``(pop,)`` and maximised; NaN or inf scores count as ``-inf``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class History:
    """The model's conditioning window for a batch of situations.

    ``obs`` has shape ``(batch, memory, obs_dim)``; ``act`` has shape ``(batch, memory - 1, act_dim)``.
    """

    obs: np.ndarray
    act: np.ndarray

    @property
    def batch(self) -> int:
        return int(self.obs.shape[0])

    @property
    def memory(self) -> int:
        return int(self.obs.shape[1])

    @classmethod
    def at(cls, obs: np.ndarray, actions: np.ndarray, t: int, memory: int) -> History:
        """The window at step ``t`` of one episode, batch 1: its observations ``obs (T+1,
        obs_dim)`` and actions ``actions (T, act_dim)``.

        The one padding rule of the package: before the episode's start, the missing past
        states are the episode's first state and the missing past actions the all-zero action.
        """
        idx = np.arange(t - memory + 1, t + 1)
        o = np.asarray(obs, dtype=np.float64)[np.clip(idx, 0, None)]
        act_idx = np.arange(t - memory + 1, t)
        a = np.asarray(actions, dtype=np.float64).reshape(-1, actions.shape[-1])
        picked = a[np.clip(act_idx, 0, None)] if len(a) else np.zeros((len(act_idx), a.shape[1]))
        a = np.where((act_idx >= 0)[:, None], picked, 0.0).reshape(memory - 1, a.shape[1])
        return cls(o[None], a[None])

    @classmethod
    def start(cls, first_obs: np.ndarray, memory: int, act_dim: int) -> History:
        """The window at an episode's first step, batch 1 (see :meth:`at`)."""
        first = np.asarray(first_obs, dtype=np.float64).reshape(1, -1)
        return cls.at(first, np.zeros((0, act_dim)), 0, memory)

    def slide(self, action: np.ndarray, next_obs: np.ndarray) -> History:
        """The window one step later: ``action (batch, act_dim)`` taken, ``next_obs (batch,
        obs_dim)`` seen."""
        obs = np.concatenate([self.obs[:, 1:], np.asarray(next_obs, np.float64)[:, None]], axis=1)
        if self.memory == 1:
            return History(obs, self.act)
        act = np.concatenate([self.act[:, 1:], np.asarray(action, np.float64)[:, None]], axis=1)
        return History(obs, act)

    def repeat(self, n: int) -> History:
        """Broadcast a batch of one to ``n`` identical rows."""
        if self.batch == n:
            return self
        if self.batch != 1:
            raise ValueError(f"cannot broadcast a history of batch {self.batch} to {n}")
        return History(np.repeat(self.obs, n, axis=0), np.repeat(self.act, n, axis=0))


@dataclass(frozen=True)
class Rollout:
    """The result of ``ForwardModel.rollout``.

    ``states (pop, horizon, obs_dim)``, ``rewards (pop, horizon)``, ``terminated (pop, horizon)``;
    ``disagreement (pop, horizon)`` where the model was asked for it and can say (an ensemble:
    how far its members' predictions of each step spread, in units of each state dimension's
    spread in the data, averaged over dimensions), else ``None``.
    """

    states: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    disagreement: np.ndarray | None = None


@runtime_checkable
class ForwardModel(Protocol):
    """Anything that predicts trajectories for a population of plans."""

    obs_dim: int
    act_dim: int
    memory: int

    def rollout(self, history: History, actions: np.ndarray) -> Rollout:
        """Predict ``actions (pop, horizon, act_dim)`` forward from ``history`` (batch 1 or pop)."""
        ...


@dataclass(frozen=True)
class ActionSpec:
    """What a planner needs to know of an action space.

    Discrete spaces have ``n`` actions ``0..n-1`` and ``act_dim = 1``; box spaces have
    ``low``/``high`` of shape ``(act_dim,)``.
    """

    discrete: bool
    act_dim: int
    n: int = 0
    low: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Box bounds ``(act_dim,)``; empty for discrete spaces."""
    high: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def from_space(cls, space: Any) -> ActionSpec:
        import gymnasium as gym

        if isinstance(space, gym.spaces.Discrete):
            return cls(discrete=True, act_dim=1, n=int(space.n))
        if isinstance(space, gym.spaces.Box):
            low = np.asarray(space.low, dtype=np.float64).ravel()
            high = np.asarray(space.high, dtype=np.float64).ravel()
            return cls(discrete=False, act_dim=low.size, low=low, high=high)
        raise TypeError(f"unsupported action space {space!r}: need Discrete or Box")

    def sample(self, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
        """Uniform random actions of shape ``shape + (act_dim,)``."""
        if self.discrete:
            return rng.integers(0, self.n, size=shape + (1,)).astype(np.float64)
        return rng.uniform(self.low, self.high, size=shape + (self.act_dim,))

    def to_env(self, action: np.ndarray) -> Any:
        """Convert one ``(act_dim,)`` action to what ``env.step`` takes."""
        if self.discrete:
            return int(action[0])
        return np.asarray(action, dtype=np.float32)


@dataclass(frozen=True)
class Plan:
    """A planner's decision: the chosen ``actions (horizon, act_dim)`` and what it saw.

    ``score`` is the chosen plan's discounted predicted return; ``model_steps`` the number of
    (state x step) model evaluations spent; ``population`` the last generation of candidate plans
    ``(pop, horizon, act_dim)`` with their ``scores (pop,)``; ``rollout`` the chosen plan's predicted
    trajectory (batch 1).
    """

    actions: np.ndarray
    score: float
    model_steps: int
    population: np.ndarray | None = None
    scores: np.ndarray | None = None
    rollout: Rollout | None = None


@runtime_checkable
class Planner(Protocol):
    """Chooses a plan by querying a forward model. Planners are plain numpy."""

    def reset(self) -> None:
        """Forget any warm-start state (call at an episode start)."""
        ...

    def plan(self, model: ForwardModel, history: History, rng: np.random.Generator) -> Plan:
        """Return the plan to follow from ``history`` (batch 1)."""
        ...


@runtime_checkable
class Agent(Protocol):
    """The interface every agent implements (stable-baselines3-like).

    An agent is built around one environment (``env``) and a seed. ``learn`` interacts with that
    environment for exactly ``total_timesteps`` steps (the training protocol records episodes
    through a wrapper on ``env``); ``predict`` acts without learning, with stable-baselines3's
    contract (batched over environments; ``state`` carries what acting needs between calls and
    is reset where ``episode_start`` is true), so SB3's ``evaluate_policy`` works on any agent.
    ``ignores_observations`` marks agents whose actions do not depend on what they see (random).
    """

    env: Any
    ignores_observations: bool

    def learn(self, total_timesteps: int, callback: Any = None) -> Any: ...

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]: ...


@dataclass(frozen=True)
class Trajectory:
    """One episode: ``obs (T + 1, obs_dim)``, ``actions (T, act_dim)``, ``rewards (T,)``,
    ``terminated`` (the last step ended by termination) and ``truncated``."""

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminated: bool
    truncated: bool

    @property
    def length(self) -> int:
        return int(self.rewards.shape[0])
