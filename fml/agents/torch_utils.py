"""Small torch helpers shared by the deep baselines: seeding, threads, MLPs."""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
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


WEIGHT_INITS = ("torch", "glorot")
"""How :func:`mlp` initialises its layers: ``torch``, PyTorch's default for ``nn.Linear``
(Kaiming-uniform weights with ``a = sqrt(5)``, uniform biases); ``glorot``, Keras's default for
``Dense`` (Glorot-uniform weights, zero biases), which the original's keras-rl baselines had."""


def mlp(n_in: int, hidden: Sequence[int], n_out: int, init: str = "torch"):
    """A ReLU MLP ``n_in -> hidden... -> n_out`` (linear output), initialised by ``init`` (one of
    :data:`WEIGHT_INITS`; ``glorot`` re-initialises every layer after torch's own draws)."""
    import torch
    import torch.nn as nn

    if init not in WEIGHT_INITS:
        raise ValueError(f"init must be one of {WEIGHT_INITS}, got {init!r}")
    layers: list = []
    last = n_in
    for h in hidden:
        layers += [nn.Linear(last, h), nn.ReLU()]
        last = h
    layers.append(nn.Linear(last, n_out))
    if init == "glorot":
        with torch.no_grad():
            for layer in layers:
                if isinstance(layer, nn.Linear):
                    nn.init.xavier_uniform_(layer.weight)
                    nn.init.zeros_(layer.bias)
    return nn.Sequential(*layers)


def boltzmann(q: np.ndarray, tau: float, rng: np.random.Generator) -> int:
    """Sample an action with probabilities softmax(q / tau) (keras-rl's BoltzmannQPolicy).

    ``q``: shape ``(n_actions,)``. Draws exactly what ``rng.choice(n, p=p)`` draws (numpy's
    Generator inverts the normalised cumulative sum at one uniform draw, ``side="right"``),
    without its argument checks: about half the time per call (the same draws for the same
    generator: ``tests/test_baselines_lean.py``; :data:`LEAN` False: ``rng.choice`` itself)."""
    z = np.clip(np.asarray(q, dtype=np.float64) / tau, -500.0, 500.0)
    p = np.exp(z - z.max())
    p /= p.sum()
    if not LEAN:
        return int(rng.choice(len(p), p=p))
    cdf = np.cumsum(p)
    cdf /= cdf[-1]
    return int(np.searchsorted(cdf, rng.random(), side="right"))


LEAN = True
"""Whether the baselines skip work that is not the algorithm (:func:`boltzmann`'s checks,
:func:`lean_policy`'s recursive mode switches and :func:`lean_zero_grad`'s wrappers): same
numbers bit for bit; ``False`` is the benchmarks' reference (``benchmarks/baseline_speed.py``)."""


class _ModeSwitch:
    """A policy's ``set_training_mode`` that sets the same modules' ``training`` flags as the
    policy's own method does, directly instead of through torch's recursive ``Module.train``.

    SB3 switches the policy to training mode before each gradient step and back before each
    environment step; the recursive walk (a generator per module, ``Module.__setattr__``) is
    ~10% of a DQN run and ~4% of a SAC run. Which modules the policy's method switches (DQN's
    and SAC's leave their target networks alone) is found once, by calling it both ways; the
    flags are then set exactly as it sets them (``tests/test_baselines_lean.py``).
    """

    def __init__(self, policy: Any):
        self.policy = policy
        self.switch = type(policy).set_training_mode
        modules = list(policy.modules())
        before = [m.training for m in modules]
        self.switch(policy, True)
        on = [m.training for m in modules]
        self.switch(policy, False)
        self.modules = [m for m, a in zip(modules, on, strict=True) if a and not m.training]
        for m, flag in zip(modules, before, strict=True):
            m.__dict__["training"] = flag
        import torch.nn as nn

        # a module with its own train() (e.g. one that does more than set the flag): the original
        self.direct = all(type(m).train is nn.Module.train for m in self.modules)

    def __call__(self, mode: bool) -> None:
        if not self.direct:
            self.switch(self.policy, mode)
            return
        mode = bool(mode)
        for m in self.modules:
            m.__dict__["training"] = mode


class _SetGradsToNone:
    """``optimizer.zero_grad()`` as torch does it by default (``set_to_none=True``: each
    parameter's ``grad`` becomes ``None``), without its profiler and compiler wrappers."""

    def __init__(self, optimizer: Any):
        self.optimizer = optimizer

    def __call__(self, set_to_none: bool = True) -> None:
        if not set_to_none:
            return type(self.optimizer).zero_grad(self.optimizer, set_to_none=False)
        zero_grads(self.optimizer)


def zero_grads(optimizer: Any) -> None:
    """``optimizer.zero_grad()`` (torch's default ``set_to_none=True``), without its profiler and
    compiler wrappers when :data:`LEAN` (~0.3 ms a call here, a few % of a baseline run)."""
    if not LEAN:
        optimizer.zero_grad()
        return
    for group in optimizer.param_groups:
        for p in group["params"]:
            p.grad = None


@contextmanager
def no_distribution_checks() -> Iterator[None]:
    """Within: torch distributions skip their argument checks (``validate_args``; they only
    raise on invalid parameters or samples, and change no number), as SB3's PPO and SAC make a
    distribution every step (~3% of a run). Restored on leaving; nothing with :data:`LEAN`
    False."""
    from torch.distributions import Distribution

    before = Distribution._validate_args
    if LEAN:
        Distribution.set_default_validate_args(False)
    try:
        yield
    finally:
        Distribution.set_default_validate_args(before)


def lean_policy(policy: Any) -> None:
    """Give an SB3 policy a ``set_training_mode`` without torch's recursive walk
    (:class:`_ModeSwitch`); on a restored policy it binds to that one. Nothing with :data:`LEAN`
    False."""
    if LEAN and policy is not None and hasattr(policy, "set_training_mode"):
        policy.set_training_mode = _ModeSwitch(policy)


def lean_zero_grad(*optimizers: Any) -> None:
    """Give each torch optimizer a ``zero_grad`` without wrappers (:class:`_SetGradsToNone`).
    ``None`` entries are skipped; nothing with :data:`LEAN` False."""
    if not LEAN:
        return
    for opt in optimizers:
        if opt is not None:
            opt.zero_grad = _SetGradsToNone(opt)
