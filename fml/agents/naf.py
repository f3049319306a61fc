"""Normalized Advantage Functions (Gu et al. 2016), continuous Q-learning for box actions.

``Q(s, a) = V(s) - 1/2 (a - mu(s))^T P(s) (a - mu(s))`` with ``P = L L^T``, ``L`` lower-triangular
with a positive (exp) diagonal. Networks as the original's keras-rl agent: V and mu 16-16-16, L
32-32-32; replay 100k, batch 32, Ornstein-Uhlenbeck exploration (theta 0.15, sigma 0.3, dt 0.01
as keras-rl's process), Adam 1e-3
with gradient-norm clip 1, gamma 0.99, soft target update 1e-3 of V, 100 warm-up steps. The
original trained on rewards / 100 (``reward_scale``); the episode record always holds the
environment's own returns. The original's L network also saw the action; ours sees the state only,
as in the paper that introduced NAF.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from fml.agents import torch_utils
from fml.agents.base import StepAgent
from fml.agents.torch_utils import mlp, multi_tensor, setup_torch, zero_grads
from fml.settings import implementation


@dataclass(frozen=True)
class NAFConfig:
    """Hyperparameters of NAF (defaults: the original's)."""

    v_arch: tuple[int, ...] = (16, 16, 16)
    """Hidden layers of V(s)."""
    mu_arch: tuple[int, ...] = (16, 16, 16)
    """Hidden layers of mu(s)."""
    l_arch: tuple[int, ...] = (32, 32, 32)
    """Hidden layers of L(s)."""
    buffer_size: int = 100_000
    """Replay memory size."""
    batch_size: int = 32
    """Minibatch size."""
    gamma: float = 0.99
    """Discount factor."""
    learning_rate: float = 1e-3
    """Adam learning rate."""
    clip_norm: float = 1.0
    """Gradient-norm clip."""
    target_tau: float = 1e-3
    """Soft target update rate of V."""
    warmup_steps: int = 100
    """Steps before the first update."""
    ou_theta: float = 0.15
    """Ornstein-Uhlenbeck mean reversion."""
    ou_sigma: float = 0.3
    """Ornstein-Uhlenbeck noise scale."""
    ou_dt: float = 0.01
    """Ornstein-Uhlenbeck time step (keras-rl's default: slowly varying noise)."""
    reward_scale: float = 0.01
    """Rewards are multiplied by this for training (the original: 1/100)."""
    torch_threads: int = implementation(1)
    """CPU threads for torch."""

    def __post_init__(self) -> None:
        if self.batch_size < 1 or self.buffer_size < self.batch_size:
            raise ValueError("need 1 <= batch_size <= buffer_size")


class NAFAgent(StepAgent):
    """NAF on a box action space."""

    def __init__(self, env: gym.Env, rng: np.random.Generator, config: NAFConfig | None = None):
        super().__init__(env, rng)
        import torch

        self.torch = torch
        self.config = c = config or NAFConfig()
        setup_torch(rng, c.torch_threads)
        D, A = self.obs_dim, self.spec.act_dim
        self.A = A
        self.v = mlp(D, c.v_arch, 1)
        self.v_target = mlp(D, c.v_arch, 1)
        self.v_target.load_state_dict(self.v.state_dict())
        self.mu = mlp(D, c.mu_arch, A)
        self.l_net = mlp(D, c.l_arch, A * (A + 1) // 2)
        params = (
            list(self.v.parameters()) + list(self.mu.parameters()) + list(self.l_net.parameters())
        )
        self.params = params
        self.opt = torch.optim.Adam(params, lr=c.learning_rate)
        multi_tensor(self.opt)
        self.tril = torch.tril_indices(A, A)
        self.diag = self.tril[0] == self.tril[1]
        n = c.buffer_size
        self._s = np.zeros((n, D), np.float32)
        self._a = np.zeros((n, A), np.float32)
        self._r = np.zeros(n, np.float32)
        self._s2 = np.zeros((n, D), np.float32)
        self._d = np.zeros(n, np.float32)
        self._n = 0
        self._i = 0
        self._noise = np.zeros(A)

    def begin_episode(self, obs: np.ndarray) -> None:
        self._noise[:] = 0.0

    def _mu(self, obs: np.ndarray) -> np.ndarray:
        with self.torch.no_grad():
            return self.mu(self.torch.as_tensor(obs, dtype=self.torch.float32)[None])[0].numpy()

    def act(self, obs: np.ndarray) -> np.ndarray:
        c = self.config
        self._noise += -c.ou_theta * self._noise * c.ou_dt + c.ou_sigma * np.sqrt(
            c.ou_dt
        ) * self.rng.standard_normal(self.A)
        return np.clip(self._mu(obs) + self._noise, self.spec.low, self.spec.high)

    def _q(self, s, a):
        t = self.torch
        entries = self.l_net(s)
        entries = t.where(self.diag, t.exp(entries), entries)
        L = t.zeros(s.shape[0], self.A, self.A)
        L[:, self.tril[0], self.tril[1]] = entries
        P = L @ L.transpose(1, 2)
        d = (a - self.mu(s)).unsqueeze(-1)
        adv = -0.5 * (d.transpose(1, 2) @ P @ d).squeeze(-1).squeeze(-1)
        return self.v(s).squeeze(-1) + adv

    def observe(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        c = self.config
        i = self._i
        self._s[i], self._a[i], self._r[i] = obs, action, reward * c.reward_scale
        self._s2[i], self._d[i] = next_obs, float(terminated)
        self._i = (i + 1) % c.buffer_size
        self._n = min(self._n + 1, c.buffer_size)
        if self.num_timesteps <= c.warmup_steps or self._n < c.batch_size:
            return
        t = self.torch
        idx = self.rng.integers(0, self._n, size=c.batch_size)
        s, a = t.as_tensor(self._s[idx]), t.as_tensor(self._a[idx])
        r, s2, d = t.as_tensor(self._r[idx]), t.as_tensor(self._s2[idx]), t.as_tensor(self._d[idx])
        with t.no_grad():
            y = r + c.gamma * (1.0 - d) * self.v_target(s2).squeeze(-1)
        loss = ((self._q(s, a) - y) ** 2).mean()
        zero_grads(self.opt)
        loss.backward()
        t.nn.utils.clip_grad_norm_(self.params, c.clip_norm)
        self.opt.step()
        with t.no_grad():  # target <- target * (1 - tau) + (tau * online), tensor by tensor
            online, target = list(self.v.parameters()), list(self.v_target.parameters())
            if torch_utils.LEAN:  # the same ops in one call each (torch's multi-tensor path)
                t._foreach_mul_(target, 1 - c.target_tau)
                t._foreach_add_(target, t._foreach_mul(online, c.target_tau))
            else:
                for p, pt in zip(online, target, strict=True):
                    pt.mul_(1 - c.target_tau).add_(c.target_tau * p)

    def new_extra(self) -> np.ndarray:
        return np.zeros(self.A)  # this environment's OU noise

    def policy(self, obs, window, extra, rng, deterministic) -> np.ndarray:
        a = self._mu(obs)
        if not deterministic:
            c = self.config
            extra += -c.ou_theta * extra * c.ou_dt + c.ou_sigma * np.sqrt(
                c.ou_dt
            ) * rng.standard_normal(self.A)
            a = a + extra
        return np.clip(a, self.spec.low, self.spec.high)
