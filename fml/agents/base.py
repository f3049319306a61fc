"""A small base for agents that act one step at a time (ours, not stable-baselines3's).

Subclasses implement ``act`` (choose an action), ``observe`` (learn from a transition) and
optionally ``begin_episode``; :meth:`StepAgent.learn` runs the interaction loop.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from fml.types import ActionSpec


class StepAgent:
    """Base of step-wise agents: holds ``env``, its :class:`ActionSpec` and the agent's ``rng``."""

    def __init__(self, env: gym.Env, rng: np.random.Generator):
        self.env = env
        self.rng = rng
        self.spec = ActionSpec.from_space(env.action_space)
        self.obs_dim = int(np.prod(env.observation_space.shape))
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

    # -- the SB3-like interface ----------------------------------------------------------------
    def learn(self, total_timesteps: int, callback: Any = None, progress_bar: bool = False):
        """Interact with ``env`` for ``total_timesteps`` steps, learning as it goes.

        ``callback(agent, step)`` is called after each step; returning ``False`` stops training.
        Progress is shown by the training protocol's recorder, so ``progress_bar`` is accepted for
        SB3 compatibility only.
        """
        obs, _ = self.env.reset()
        obs = np.asarray(obs, dtype=np.float64).ravel()
        self.begin_episode(obs)
        for _ in range(int(total_timesteps)):
            action = self.act(obs)
            next_obs, reward, terminated, truncated, _ = self.env.step(self.spec.to_env(action))
            next_obs = np.asarray(next_obs, dtype=np.float64).ravel()
            self.num_timesteps += 1
            self.observe(obs, action, float(reward), next_obs, bool(terminated), bool(truncated))
            if callback is not None and callback(self, self.num_timesteps) is False:
                break
            if terminated or truncated:
                obs, _ = self.env.reset()
                obs = np.asarray(obs, dtype=np.float64).ravel()
                self.begin_episode(obs)
            else:
                obs = next_obs
        return self

    def predict(self, observation: np.ndarray, deterministic: bool = True):
        """SB3-style: ``(action for env.step, None)`` for one observation."""
        obs = np.asarray(observation, dtype=np.float64).ravel()
        return self.spec.to_env(self.act(obs)), None
