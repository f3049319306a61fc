"""Cross-entropy policy search over the weights of a softmax MLP policy (keras-rl's CEMAgent).

Each episode runs with one weight vector drawn from a diagonal Gaussian; the episode's return is
stored with it (memory of the last ``memory_limit`` episodes). Once past ``warmup_steps``, every
``train_interval`` episodes the agent samples ``batch_size`` stored episodes, keeps the best
``elite_fraction`` of them, and sets the Gaussian to the elites' mean and std (plus optional
decaying noise). Actions are sampled from the policy's softmax while training; ``predict`` acts with the best
weights seen in training (keras-rl's agent switched to them when training ended; the mean before
any update), the argmax when ``deterministic``, else a softmax sample. Defaults are the original's: MLP 512-256-64, batch 50, elite
fraction 0.05 (two elites), 2,000 warm-up steps, an update every 50 episodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from fml.agents.base import StepAgent
from fml.settings import added


@dataclass(frozen=True)
class CEMAgentConfig:
    """Hyperparameters of CEM policy search (defaults: the original's)."""

    net_arch: tuple[int, ...] = (512, 256, 64)
    """Hidden layers of the softmax policy (ReLU)."""
    batch_size: int = 50
    """Stored episodes sampled for each update."""
    elite_fraction: float = 0.05
    """Share of the batch kept as elites (at least one)."""
    warmup_steps: int = 2000
    """Steps before the first update."""
    train_interval: int = 50
    """Episodes between updates."""
    memory_limit: int = 1000
    """Episodes kept in the parameter memory."""
    init_std: float = 1.0
    """Initial std of every weight (mean 0)."""
    noise_ampl: float = 0.0
    """Extra std added at each update, decaying as exp(-step * noise_decay)."""
    noise_decay: float = 0.0
    """Decay constant of the extra noise."""
    double_softmax: bool = added(False)
    """The original's quirk, for measuring it: sample from the softmax of the policy's softmax
    (the original's network ended in a softmax and keras-rl's CEMAgent took another of its output),
    which keeps every action's probability between 1/(e + n-1) and e/(e + n-1) for n actions:
    on CartPole never below 0.27. Off: sample from one softmax of the logits."""

    def __post_init__(self) -> None:
        if not 0 < self.elite_fraction <= 1:
            raise ValueError(f"elite_fraction must be in (0, 1], got {self.elite_fraction}")
        for name in ("batch_size", "train_interval", "memory_limit"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")


class CEMAgent(StepAgent):
    """CEM policy search on a discrete action space (numpy MLP)."""

    def __init__(
        self, env: gym.Env, rng: np.random.Generator, config: CEMAgentConfig | None = None
    ):
        super().__init__(env, rng)
        self.config = c = config or CEMAgentConfig()
        sizes = [self.obs_dim, *c.net_arch, self.spec.n]
        self.shapes = [(a, b) for a, b in zip(sizes[:-1], sizes[1:], strict=True)]
        self.n_params = sum(a * b + b for a, b in self.shapes)
        self.mean = np.zeros(self.n_params)
        self.std = np.full(self.n_params, c.init_std)
        self.memory: list[tuple[np.ndarray, float]] = []
        self.episodes = 0
        self.best_seen: tuple[float, np.ndarray] | None = None
        self._return = 0.0
        self._draw()

    def _draw(self) -> None:
        self.theta = self.mean + self.std * self.rng.standard_normal(self.n_params)
        self.layers = self._unflatten(self.theta)

    def _unflatten(self, theta: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        layers, i = [], 0
        for a, b in self.shapes:
            w = theta[i : i + a * b].reshape(a, b)
            i += a * b
            layers.append((w, theta[i : i + b]))
            i += b
        return layers

    def _logits(self, obs: np.ndarray, layers: list | None = None) -> np.ndarray:
        x = obs
        layers = self.layers if layers is None else layers
        for k, (w, b) in enumerate(layers):
            x = x @ w + b
            if k < len(layers) - 1:
                x = np.maximum(x, 0.0)
        return x

    def probabilities(self, z: np.ndarray) -> np.ndarray:
        """The sampling distribution over actions for logits ``z`` ``(n_actions,)``: their softmax
        (and its softmax again with ``double_softmax``)."""
        p = np.exp(z - z.max())
        p /= p.sum()
        if self.config.double_softmax:
            p = np.exp(p - p.max())
            p /= p.sum()
        return p

    def act(self, obs: np.ndarray) -> np.ndarray:
        p = self.probabilities(self._logits(obs))
        return np.array([int(self.rng.choice(self.spec.n, p=p))], dtype=np.float64)

    def observe(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        self._return += reward
        if not (terminated or truncated):
            return
        c = self.config
        self.memory.append((self.theta, self._return))
        self.memory = self.memory[-c.memory_limit :]
        self.episodes += 1
        self._return = 0.0
        if self.num_timesteps > c.warmup_steps and self.episodes % c.train_interval == 0:
            idx = self.rng.integers(0, len(self.memory), size=c.batch_size)
            params = np.stack([self.memory[i][0] for i in idx])
            rets = np.array([self.memory[i][1] for i in idx])
            n_elite = max(1, int(c.batch_size * c.elite_fraction))
            best = np.argsort(rets, kind="stable")[-n_elite:]
            if self.best_seen is None or rets[best[-1]] > self.best_seen[0]:
                self.best_seen = (float(rets[best[-1]]), params[best[-1]])
            extra = c.noise_ampl * np.exp(-self.num_timesteps * c.noise_decay)
            self.mean = params[best].mean(axis=0)
            self.std = params[best].std(axis=0) + extra
        self._draw()

    def policy(self, obs, window, extra, rng, deterministic) -> np.ndarray:
        theta = self.mean if self.best_seen is None else self.best_seen[1]
        z = self._logits(obs, self._unflatten(theta))
        if deterministic:
            return np.array([int(np.argmax(z))], dtype=np.float64)
        return np.array([int(rng.choice(self.spec.n, p=self.probabilities(z)))], dtype=np.float64)
