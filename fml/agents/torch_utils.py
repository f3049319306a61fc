"""Small torch helpers shared by the deep baselines: seeding, threads, MLPs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def setup_torch(rng: np.random.Generator, threads: int) -> int:
    """Seed torch from ``rng``, fix its CPU thread count, ask for deterministic kernels.

    Returns the seed given to torch (also usable for stable-baselines3).
    """
    import torch

    seed = int(rng.integers(0, 2**31 - 1))
    torch.manual_seed(seed)
    if threads > 0:
        torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(True, warn_only=True)
    return seed


def mlp(n_in: int, hidden: Sequence[int], n_out: int):
    """A ReLU MLP ``n_in -> hidden... -> n_out`` (linear output)."""
    import torch.nn as nn

    layers: list = []
    last = n_in
    for h in hidden:
        layers += [nn.Linear(last, h), nn.ReLU()]
        last = h
    layers.append(nn.Linear(last, n_out))
    return nn.Sequential(*layers)


def boltzmann(q: np.ndarray, tau: float, rng: np.random.Generator) -> int:
    """Sample an action with probabilities softmax(q / tau) (keras-rl's BoltzmannQPolicy)."""
    z = np.clip(np.asarray(q, dtype=np.float64) / tau, -500.0, 500.0)
    p = np.exp(z - z.max())
    p /= p.sum()
    return int(rng.choice(len(p), p=p))
