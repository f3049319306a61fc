"""A small base for agents that act one step at a time (ours, not stable-baselines3's).

Subclasses implement ``act`` (choose an action while training), ``observe`` (learn from a
transition), optionally ``begin_episode``, and ``policy`` (act without learning, for
:meth:`StepAgent.predict`); :meth:`StepAgent.learn` runs the interaction loop.

``predict`` follows stable-baselines3's contract, so SB3's tools (``evaluate_policy``) work on
every agent: ``predict(observation, state=None, episode_start=None, deterministic=True) ->
(actions, state)``, batched over environments. ``state`` (an :class:`ActingState`) carries what
acting needs between calls: each environment's conditioning window, agent-specific per-environment
state (a planner's warm start) and a generator of its own; entries are reset where
``episode_start`` is true. Nothing the agent trains with is touched.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from fml.types import ActionSpec, History


@dataclass
class ActingState:
    """What :meth:`StepAgent.predict` carries between calls, one entry per environment."""

    rng: np.random.Generator
    """The acting generator (never the training one)."""
    windows: list[History | None]
    """Each environment's conditioning window (batch 1); None before its first observation."""
    last_actions: np.ndarray
    """``(n_envs, act_dim)``: the actions returned by the last call."""
    extra: list[Any] = field(default_factory=list)
    """Agent-specific per-environment state (e.g. a planner with its warm start)."""

    @property
    def n_envs(self) -> int:
        return len(self.windows)


class StepAgent:
    """Base of step-wise agents: holds ``env``, its :class:`ActionSpec` and the agent's ``rng``."""

    ignores_observations: ClassVar[bool] = False
    """True for agents whose actions do not depend on the observation by design (random)."""
    history_length: int = 1
    """Observations in the conditioning window ``predict`` keeps per environment."""
    pause_point: Any = None
    """Called as ``pause_point(obs)`` at the top of every training step when set (checkpoints);
    never part of a checkpoint itself."""

    def __init__(self, env: gym.Env, rng: np.random.Generator):
        self.env = env
        self.rng = rng
        self.spec = ActionSpec.from_space(env.action_space)
        self.obs_dim = int(np.prod(env.observation_space.shape or ()))
        self.num_timesteps = 0

    # -- hooks -------------------------------------------------------------------------------
    def begin_episode(self, obs: np.ndarray) -> None:
        """Called after every ``reset`` with the first observation of the episode."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Return the ``(act_dim,)`` action to take in ``obs`` while training."""
        raise NotImplementedError

    def observe(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
        truncated: bool,
    ) -> None:
        """Learn from one transition."""

    def timings(self) -> dict[str, float]:
        """Seconds spent in the agent's phases (e.g. planning, fitting)."""
        return {}

    # -- checkpoints (fml.experiment.checkpoint) -----------------------------------------------
    def checkpoint_state(self) -> Any:
        """What a checkpoint pickles: the agent itself (its environment becomes a placeholder)."""
        return self

    def restore_checkpoint(self, state: Any) -> StepAgent:
        """The agent to continue with, from :meth:`checkpoint_state`'s unpickled value."""
        return state

    # -- the SB3-like interface ----------------------------------------------------------------
    def learn(
        self, total_timesteps: int, callback: Any = None, start_obs: np.ndarray | None = None
    ):
        """Interact with ``env`` for ``total_timesteps`` steps, learning as it goes.

        ``callback(agent, step)`` is called after each step; returning ``False`` stops training.
        Progress is shown by the training protocol's recorder. ``start_obs``: continue the
        episode in progress from this observation (a resumed checkpoint) instead of resetting.
        :attr:`pause_point`, when set, is called with the observation at the top of every step
        (where a checkpoint captures the agent; it may raise to stop the run).
        """
        obs = self._new_episode() if start_obs is None else start_obs
        for _ in range(int(total_timesteps)):
            if self.pause_point is not None:
                self.pause_point(obs)
            action = self.act(obs)
            next_obs, reward, terminated, truncated, _ = self.env.step(self.spec.to_env(action))
            next_obs = np.asarray(next_obs, dtype=np.float64).ravel()
            self.num_timesteps += 1
            self.observe(obs, action, float(reward), next_obs, bool(terminated), bool(truncated))
            if callback is not None and callback(self, self.num_timesteps) is False:
                break
            obs = self._new_episode() if terminated or truncated else next_obs
        return self

    def _new_episode(self) -> np.ndarray:
        """Reset the environment, start the agent's episode; the first ``(obs_dim,)`` obs."""
        obs, _ = self.env.reset()
        obs = np.asarray(obs, dtype=np.float64).ravel()
        self.begin_episode(obs)
        return obs

    # -- acting without learning (SB3's predict contract) -------------------------------------
    def policy(
        self, obs: np.ndarray, window: History, extra: Any, rng: np.random.Generator,
        deterministic: bool,
    ) -> np.ndarray:  # fmt: skip
        """The ``(act_dim,)`` action for ``obs (obs_dim,)`` without learning: ``window`` is its
        conditioning window (batch 1), ``extra`` this environment's entry of
        :attr:`ActingState.extra`, ``rng`` the acting generator."""
        raise NotImplementedError

    def new_extra(self) -> Any:
        """A fresh per-environment entry of :attr:`ActingState.extra` (at an episode start)."""
        return None

    def acting_state(self, n_envs: int = 1, seed: int = 0) -> ActingState:
        """A fresh :class:`ActingState` for ``n_envs`` environments, its generator from ``seed``."""
        return ActingState(
            rng=np.random.default_rng(seed),
            windows=[None] * n_envs,
            last_actions=np.zeros((n_envs, self.spec.act_dim)),
            extra=[None] * n_envs,
        )

    def predict(
        self,
        observation: np.ndarray,
        state: ActingState | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[Any, ActingState]:
        """Actions for ``observation`` — ``(obs_dim,)`` or batched ``(n_envs, obs_dim)`` — and the
        state to pass to the next call (the one given is not changed).

        Returns actions as ``env.step`` (or a vectorised env's ``step``) takes them: an int or
        ``(n_envs,)`` ints for discrete actions, ``(act_dim,)`` or ``(n_envs, act_dim)`` floats
        for box actions. ``state=None`` starts a fresh :meth:`acting_state` (seed 0).
        """
        obs = np.asarray(observation, dtype=np.float64)
        vectorized = obs.ndim > len(self.env.observation_space.shape or ())
        batch = obs.reshape(-1, self.obs_dim)
        n = len(batch)
        state = self.acting_state(n) if state is None else copy.deepcopy(state)
        if state.n_envs != n:
            raise ValueError(f"predict: the state is for {state.n_envs} envs, got {n} observations")
        starts = np.zeros(n, bool) if episode_start is None else np.asarray(episode_start, bool)
        actions = np.zeros((n, self.spec.act_dim))
        for i in range(n):
            w = state.windows[i]
            if w is None or starts.reshape(n)[i]:
                w = History.start(batch[i], self.history_length, self.spec.act_dim)
                state.extra[i] = self.new_extra()
            else:
                w = w.slide(state.last_actions[i][None], batch[i][None])
            state.windows[i] = w
            actions[i] = self.policy(batch[i], w, state.extra[i], state.rng, deterministic)
        state.last_actions = actions
        if self.spec.discrete:
            out: Any = actions[:, 0].astype(np.int64)
        else:
            out = actions.astype(np.float32)
        return (out if vectorized else out[0]), state
