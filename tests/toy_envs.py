"""Small environments for learning tests (registered on import)."""

import gymnasium as gym
import numpy as np


class Point1D(gym.Env):
    """Drive a point to the origin: x' = clip(x + 0.2 a, -1, 1), reward -|x'|, 40 steps."""

    def __init__(self):
        self.observation_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.x = 0.0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = float(self.np_random.uniform(-1, 1))
        return np.array([self.x], dtype=np.float32), {}

    def step(self, action):
        self.x = float(np.clip(self.x + 0.2 * float(np.asarray(action).ravel()[0]), -1.0, 1.0))
        return np.array([self.x], dtype=np.float32), -abs(self.x), False, False, {}


if "fml-test/Point1D-v0" not in gym.registry:
    gym.register("fml-test/Point1D-v0", entry_point=Point1D, max_episode_steps=40)
