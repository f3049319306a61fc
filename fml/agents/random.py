"""The random agent: uniform actions, no learning. The floor every learning test beats."""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from fml.agents.base import StepAgent


@dataclass(frozen=True)
class RandomConfig:
    """The random agent has no hyperparameters."""


class RandomAgent(StepAgent):
    """Acts uniformly at random in the action space, drawing from its own generator."""

    def __init__(self, env: gym.Env, rng: np.random.Generator, config: RandomConfig | None = None):
        super().__init__(env, rng)
        self.config = config or RandomConfig()

    ignores_observations = True

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.spec.sample(self.rng, ())

    def policy(self, obs, window, extra, rng, deterministic) -> np.ndarray:
        return self.spec.sample(rng, ())
