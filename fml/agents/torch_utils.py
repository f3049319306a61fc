"""Small torch helpers shared by the deep baselines: seeding, threads, MLPs."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np


def check_portable_cpu() -> None:
    """Raise unless torch runs on the portable CPU paths that :data:`fml.PORTABLE_CPU` pins.

    The pin works through environment variables that torch reads when it first dispatches; a
    process that used torch before importing ``fml`` may have chosen its kernels already.
    """
    import torch

    import fml

    if not fml.CPU_PINNED:
        return
    torch.backends.mkldnn.enabled = False  # type: ignore[assignment]
    cap = torch.backends.cpu.get_cpu_capability()
    if cap == "AVX2":
        return
    if cap == "DEFAULT":  # a CPU without AVX2: torch fell back; results will differ from others
        warnings.warn(
            "this CPU has no AVX2: the torch baselines run on torch's default kernels here and "
            "their episodes will differ from runs made on AVX2 machines",
            RuntimeWarning,
            stacklevel=2,
        )
        return
    raise RuntimeError(
        f"torch is dispatching to {cap} kernels, not the portable ones fml pins "
        f"({fml.PORTABLE_CPU}): import fml before torch (or set those variables before "
        "python starts), so that runs give the same episodes on every machine"
    )


def setup_torch(rng: np.random.Generator, threads: int) -> int:
    """Seed torch from ``rng``, fix its CPU thread count, ask for deterministic kernels on the
    portable CPU paths (:func:`check_portable_cpu`).

    Returns the seed given to torch (also usable for stable-baselines3).
    """
    import torch

    check_portable_cpu()
    seed = int(rng.integers(0, 2**31 - 1))
    torch.manual_seed(seed)
    if threads > 0:
        torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(True, warn_only=True)
    return seed


MULTI_TENSOR = True
"""Whether :func:`multi_tensor` switches optimizers to the foreach path."""


def multi_tensor(*optimizers: Any) -> None:
    """Make each torch optimizer given (Adam here) take its multi-tensor ("foreach") path.

    On CPU torch's foreach ops loop over the tensors in C++ and call the same kernels, with the
    same scalars (step size, bias corrections), as the per-tensor Python loop that is the CPU
    default: the parameters come out the same bit for bit (golden-episode tests), with less
    Python per step (1.0-1.2x per NAF, Sarsa or DQN run: ``benchmarks/baseline_speed.py``). An
    implementation choice, not part of a run's identity. ``None`` entries are skipped; with
    :data:`MULTI_TENSOR` False (the benchmark's reference) nothing changes."""
    if not MULTI_TENSOR:
        return
    for opt in optimizers:
        if opt is None:
            continue
        for group in opt.param_groups:
            group["foreach"] = True


def optimizers_of(*owners: Any) -> list:
    """The torch optimizers held as attributes of ``owners`` (e.g. an SB3 model, its policy,
    actor and critic), each once."""
    import torch

    found: list = []
    for owner in owners:
        if owner is None:
            continue
        for value in vars(owner).values():
            if isinstance(value, torch.optim.Optimizer) and all(value is not f for f in found):
                found.append(value)
    return found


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
