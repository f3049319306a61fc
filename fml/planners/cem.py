"""Cross-entropy method over plans, with the refinements of iCEM (Pinneri et al. 2020).

Box actions: a Gaussian per time step and action dimension; samples use *coloured* noise (power
spectrum ~ 1/f^beta along the horizon, beta = ``noise_beta``: 0 is white, 2 smooth), are clipped to
the bounds, and after each iteration the mean and std move towards the elites' (smoothing
``alpha``). A fraction ``keep_elites`` of the elites is carried into the next iteration, and
between decisions the mean is shifted by one step (the new last step starts at the centre).

Discrete actions: a categorical distribution per time step, moved towards the elites' action
frequencies; shifted between decisions with a uniform last step.

Budget: ``iterations * population * horizon`` model steps per decision.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fml.numerics import power
from fml.planners.base import best_of, check_common, evaluate, population_for, shifted
from fml.types import ActionSpec, ForwardModel, History, Plan


@dataclass(frozen=True)
class CEMConfig:
    """Hyperparameters of (i)CEM."""

    horizon: int = 40
    """Plan length in steps."""
    population: int = 50
    """Plans sampled per iteration."""
    iterations: int = 2
    """Refinement iterations per decision."""
    elite_fraction: float = 0.1
    """Share of each iteration's plans that form the elite set."""
    keep_elites: float = 0.3
    """Share of the elites carried into the next iteration (iCEM)."""
    alpha: float = 0.1
    """Smoothing: new = alpha * old + (1 - alpha) * elite statistic."""
    noise_beta: float = 2.0
    """Colour of the sampling noise for box actions (0 white, 1 pink, 2 red/smooth)."""
    init_std: float = 0.5
    """Initial std as a fraction of each action dimension's range."""
    min_std: float = 0.02
    """Floor of the std as a fraction of the range (keeps exploring; box actions)."""
    min_prob: float = 0.05
    """Floor of each action's probability per step (keeps exploring; discrete actions)."""
    discount: float = 0.9
    """Discount of predicted rewards in a plan's score."""
    budget: int = 0
    """Model steps per decision; when > 0 it sets the population (budget // (horizon x
    iterations))."""

    def __post_init__(self) -> None:
        check_common(self)
        if self.iterations < 1:
            raise ValueError(f"iterations must be >= 1, got {self.iterations}")
        if not 0 < self.elite_fraction <= 1:
            raise ValueError(f"elite_fraction must be in (0, 1], got {self.elite_fraction}")
        if not 0 <= self.keep_elites <= 1:
            raise ValueError(f"keep_elites must be in [0, 1], got {self.keep_elites}")
        if not 0 <= self.min_prob < 1:
            raise ValueError(f"min_prob must be in [0, 1), got {self.min_prob}")
        if not 0 <= self.alpha < 1:
            raise ValueError(f"alpha must be in [0, 1), got {self.alpha}")


def coloured_noise(rng: np.random.Generator, beta: float, shape: tuple[int, ...]) -> np.ndarray:
    """Unit-variance Gaussian noise with power spectrum ~ 1/f^beta along the last axis."""
    n = shape[-1]
    if beta == 0 or n < 2:
        return rng.standard_normal(shape)
    freqs = np.fft.rfftfreq(n)
    freqs[0] = freqs[1]  # no infinite power at f = 0
    scale = power(freqs, -beta / 2.0)  # the same bits on every CPU (fml.numerics)
    spec = (rng.standard_normal(shape[:-1] + (freqs.size,))
            + 1j * rng.standard_normal(shape[:-1] + (freqs.size,))) * scale  # fmt: skip
    x = np.fft.irfft(spec, n=n, axis=-1)
    return x / x.std(axis=-1, keepdims=True).clip(1e-12)


class CEM:
    """iCEM for box actions, categorical CEM for discrete actions."""

    def __init__(self, spec: ActionSpec, config: CEMConfig | None = None):
        self.spec = spec
        self.config = config or CEMConfig()
        c = self.config
        self.population = population_for(c.budget, c.horizon, c.iterations, c.population)
        self.n_elite = max(1, int(round(c.elite_fraction * self.population)))
        self.reset()

    def reset(self) -> None:
        c, s = self.config, self.spec
        if s.discrete:
            self.probs = np.full((c.horizon, s.n), 1.0 / s.n)
        else:
            self.mean = np.tile((s.low + s.high) / 2.0, (c.horizon, 1))
            self.std = np.tile(c.init_std * (s.high - s.low), (c.horizon, 1))
        self._elites: np.ndarray | None = None

    def _shift(self, rng: np.random.Generator) -> None:
        c, s = self.config, self.spec
        if s.discrete:
            self.probs = shifted(self.probs, np.full((1, s.n), 1.0 / s.n))
        else:
            self.mean = shifted(self.mean, ((s.low + s.high) / 2.0)[None])
            self.std = shifted(self.std, (c.init_std * (s.high - s.low))[None])
        if self._elites is not None:  # shifted elites, last step from the new distribution
            tail = self._sample(len(self._elites), rng)[:, -1:]
            self._elites = shifted(self._elites, tail, axis=1)

    def _sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        c, s = self.config, self.spec
        if s.discrete:
            u = rng.random((n, c.horizon, 1))
            cdf = np.cumsum(self.probs, axis=1)[None]  # (1, H, n)
            return np.minimum((u > cdf).sum(axis=2, keepdims=True), s.n - 1).astype(np.float64)
        noise = coloured_noise(rng, c.noise_beta, (n, s.act_dim, c.horizon)).transpose(0, 2, 1)
        return np.clip(self.mean[None] + self.std[None] * noise, s.low, s.high)

    def _refit(self, elites: np.ndarray) -> None:
        c, s = self.config, self.spec
        if s.discrete:
            counts = np.stack([(elites[..., 0] == a).mean(axis=0) for a in range(s.n)], axis=1)
            probs = np.maximum(c.alpha * self.probs + (1 - c.alpha) * counts, c.min_prob)
            self.probs = probs / probs.sum(axis=1, keepdims=True)
        else:
            self.mean = c.alpha * self.mean + (1 - c.alpha) * elites.mean(axis=0)
            std = c.alpha * self.std + (1 - c.alpha) * elites.std(axis=0)
            self.std = np.maximum(std, c.min_std * (s.high - s.low))

    def plan(self, model: ForwardModel, history: History, rng: np.random.Generator) -> Plan:
        c = self.config
        best = None
        steps = 0
        plans = scores = None
        for _ in range(c.iterations):
            plans = self._sample(self.population, rng)
            if self._elites is not None:
                k = min(int(round(c.keep_elites * len(self._elites))), self.population)
                if k:
                    plans[:k] = self._elites[:k]
            scores, roll = evaluate(model, history, plans, c.discount)
            steps += plans.shape[0] * c.horizon
            order = np.argsort(-scores, kind="stable")
            elites = plans[order[: self.n_elite]]
            self._elites = elites
            self._refit(elites)
            cand = best_of(plans, scores, roll)
            if best is None or cand[1] > best[1]:
                best = cand
        assert best is not None
        actions, score, sub = best
        self._shift(rng)
        return Plan(actions, score, steps, plans, scores, sub)
