"""Deep SARSA (on-policy TD control with a neural Q-function), as the original's keras-rl agent.

MLP 512-256-64, Boltzmann exploration (tau 1), Adam 1e-3, gamma 0.99, one gradient step per
environment step on the latest transition ``(s, a, r, s', a')`` with target ``r + gamma Q(s', a')``.
A terminal step's target is ``r``. Where the original treated a time-limit truncation as terminal
(old gym's ``done``), we bootstrap it with the expected value under the Boltzmann policy.

Two of the original's details are options, off by default, for measuring what they do
(``docs/results.md``, Sarsa on LunarLander): ``weight_init="glorot"`` (Keras's initialisation)
and ``keras_terminal`` (keras-rl's end-of-episode updates).
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from fml.agents.base import StepAgent
from fml.agents.torch_utils import (
    WEIGHT_INITS,
    boltzmann,
    mlp,
    multi_tensor,
    setup_torch,
    zero_grads,
)
from fml.settings import added, implementation


@dataclass(frozen=True)
class SarsaConfig:
    """Hyperparameters of deep SARSA (defaults: the original's)."""

    net_arch: tuple[int, ...] = (512, 256, 64)
    """Hidden layers of the Q-network."""
    learning_rate: float = 1e-3
    """Adam learning rate."""
    gamma: float = 0.99
    """Discount factor."""
    boltzmann_tau: float = 1.0
    """Temperature of the Boltzmann (softmax) exploration policy."""
    warmup_steps: int = 10
    """Steps before the first update."""
    torch_threads: int = implementation(1)
    """CPU threads for torch."""
    weight_init: str = added("torch")
    """How the Q-network starts: ``torch`` (PyTorch's default) or ``glorot`` (Keras's, which the
    original had: Glorot-uniform weights, zero biases)."""
    keras_terminal: bool = added(False)
    """The original's end-of-episode updates (keras-rl's ``SARSAAgent`` with its ``fit`` loop): the
    episode's last step (terminated or truncated alike) zeroes the bootstrap of the transition
    *before* it (target ``r`` alone), and the last transition itself is updated after the episode,
    bootstrapped from the final observation: ``r + gamma Q(s_end, a')``, ``a'`` drawn by the
    Boltzmann policy. Off: textbook SARSA (the last transition's target is ``r``)."""

    def __post_init__(self) -> None:
        if self.weight_init not in WEIGHT_INITS:
            raise ValueError(f"weight_init must be one of {WEIGHT_INITS}, got {self.weight_init!r}")
        if self.boltzmann_tau <= 0:
            raise ValueError(f"boltzmann_tau must be > 0, got {self.boltzmann_tau}")
        if not 0 <= self.gamma <= 1:
            raise ValueError(f"gamma must be in [0, 1], got {self.gamma}")


class SarsaAgent(StepAgent):
    """Deep SARSA on a discrete action space."""

    def __init__(self, env: gym.Env, rng: np.random.Generator, config: SarsaConfig | None = None):
        super().__init__(env, rng)
        import torch

        self.config = c = config or SarsaConfig()
        setup_torch(rng, c.torch_threads)
        self.torch = torch
        self.q = mlp(self.obs_dim, c.net_arch, self.spec.n, init=c.weight_init)
        self.opt = torch.optim.Adam(self.q.parameters(), lr=c.learning_rate)
        multi_tensor(self.opt)
        self._pending: tuple | None = None  # (s, a, r) waiting for a'
        # keras_terminal: (s, a, r, Q(s', a')), its update waiting for this step's done
        self._deferred: tuple | None = None

    def _q(self, obs: np.ndarray) -> np.ndarray:
        with self.torch.no_grad():
            return self.q(self.torch.as_tensor(obs, dtype=self.torch.float32)[None])[0].numpy()

    def _update(self, s, a, target: float) -> None:
        if self.num_timesteps <= self.config.warmup_steps:
            return
        t = self.torch
        pred = self.q(t.as_tensor(s, dtype=t.float32)[None])[0, a]
        loss = (pred - t.tensor(target, dtype=t.float32)) ** 2
        zero_grads(self.opt)
        loss.backward()
        self.opt.step()

    def begin_episode(self, obs: np.ndarray) -> None:
        self._pending = None
        self._deferred = None

    def act(self, obs: np.ndarray) -> np.ndarray:
        q = self._q(obs)
        a = boltzmann(q, self.config.boltzmann_tau, self.rng)
        if self._pending is not None:
            s, pa, r = self._pending
            if self.config.keras_terminal:  # its target waits for this step's done
                self._deferred = (s, pa, r, float(q[a]))
            else:
                self._update(s, pa, r + self.config.gamma * float(q[a]))
            self._pending = None
        return np.array([a], dtype=np.float64)

    def observe(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        a = int(action[0])
        if self.config.keras_terminal:
            self._observe_keras(obs, a, reward, next_obs, terminated or truncated)
        elif terminated:
            self._update(obs, a, reward)
        elif truncated:
            q = self._q(next_obs)
            z = q / self.config.boltzmann_tau
            p = np.exp(z - z.max())
            p /= p.sum()
            self._update(obs, a, reward + self.config.gamma * float(p @ q))
        else:
            self._pending = (obs, a, reward)

    def _observe_keras(self, obs, a: int, reward: float, next_obs, done: bool) -> None:
        """keras-rl's order: the previous transition's update sees this step's ``done``; at the
        end the last transition bootstraps from the final observation (``keras_terminal``)."""
        g = self.config.gamma
        if self._deferred is not None:
            s, pa, r, q_next = self._deferred
            self._update(s, pa, r if done else r + g * q_next)
            self._deferred = None
        if done:
            q = self._q(next_obs)
            a_end = boltzmann(q, self.config.boltzmann_tau, self.rng)
            self._update(obs, a, reward + g * float(q[a_end]))
        else:
            self._pending = (obs, a, reward)

    def policy(self, obs, window, extra, rng, deterministic) -> np.ndarray:
        q = self._q(obs)
        a = int(np.argmax(q)) if deterministic else boltzmann(q, self.config.boltzmann_tau, rng)
        return np.array([a], dtype=np.float64)
