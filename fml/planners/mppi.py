"""Model Predictive Path Integral control (Williams et al. 2017), for box actions.

Each iteration perturbs the current mean plan with Gaussian noise, scores the perturbed plans, and
moves the mean to their exponentially weighted average, weights
``exp((S - max S) / (temperature * std S))`` on the plans' discounted returns ``S``: the
temperature is relative to the spread of the returns, so one value serves tasks whose reward
scales differ (CartPole's +1 a step, Pendulum's -16..0). Between decisions the mean is shifted by one step (the new
last step starts at the centre of the bounds). The returned plan is the updated mean; its
``score`` is the weighted mean of the samples' scores (the mean itself is not evaluated, so the
plan carries no rollout). Plans with NaN or infinite scores get zero weight.

Budget: ``iterations * population * horizon`` model steps per decision.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fml.numerics import exp
from fml.planners.base import check_common, evaluate, population_for, shifted
from fml.types import ActionSpec, ForwardModel, History, Plan


@dataclass(frozen=True)
class MPPIConfig:
    """Hyperparameters of MPPI."""

    horizon: int = 40
    """Plan length in steps."""
    population: int = 100
    """Perturbed plans per iteration."""
    iterations: int = 1
    """Mean updates per decision."""
    temperature: float = 0.1
    """Softmax temperature, in units of the returns' standard deviation (lower: greedier)."""
    sigma: float = 0.3
    """Std of the perturbations as a fraction of each action dimension's range."""
    discount: float = 0.9
    """Discount of predicted rewards in a plan's score."""
    budget: int = 0
    """Model steps per decision; when > 0 it sets the population (budget // (horizon x
    iterations))."""

    def __post_init__(self) -> None:
        check_common(self)
        if self.iterations < 1:
            raise ValueError(f"iterations must be >= 1, got {self.iterations}")
        if self.temperature <= 0:
            raise ValueError(f"temperature must be > 0, got {self.temperature}")
        if self.sigma <= 0:
            raise ValueError(f"sigma must be > 0, got {self.sigma}")


class MPPI:
    """MPPI over box actions."""

    def __init__(self, spec: ActionSpec, config: MPPIConfig | None = None):
        if spec.discrete:
            raise ValueError("MPPI needs a box action space")
        self.spec = spec
        self.config = config or MPPIConfig()
        c = self.config
        self.population = population_for(c.budget, c.horizon, c.iterations, c.population)
        self.reset()

    def reset(self) -> None:
        s = self.spec
        self.mean = np.tile((s.low + s.high) / 2.0, (self.config.horizon, 1))

    def plan(self, model: ForwardModel, history: History, rng: np.random.Generator) -> Plan:
        c, s = self.config, self.spec
        scale = c.sigma * (s.high - s.low)
        steps = 0
        plans = scores = None
        score = -np.inf
        for _ in range(c.iterations):
            noise = rng.standard_normal((self.population, c.horizon, s.act_dim)) * scale
            plans = np.clip(self.mean[None] + noise, s.low, s.high)
            scores, roll = evaluate(model, history, plans, c.discount)
            steps += self.population * c.horizon
            finite = np.isfinite(scores)
            if finite.any():
                spread = float(scores[finite].std()) or 1.0
                z = np.where(
                    finite, (scores - scores[finite].max()) / (c.temperature * spread), -np.inf
                )
                w = exp(z)  # the same bits on every CPU (fml.numerics)
                w /= w.sum()
                self.mean = np.clip(np.tensordot(w, plans, axes=1), s.low, s.high)
                score = float(w[finite] @ scores[finite])
        actions = self.mean.copy()
        self.mean = shifted(self.mean, ((s.low + s.high) / 2.0)[None])
        return Plan(actions, score, steps, plans, scores, None)
