"""Random shooting: evaluate uniformly random plans, follow the best one's first action.

The simplest model-predictive controller (e.g. Nagabandi et al. 2018). No warm start, no search:
a baseline that every other planner should beat at equal budget.
Budget: ``population * horizon`` model steps per decision.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fml.planners.base import (
    best_of,
    check_common,
    evaluate,
    population_for,
    random_plans,
)
from fml.types import ActionSpec, ForwardModel, History, Plan


@dataclass(frozen=True)
class RandomShootingConfig:
    """Hyperparameters of random shooting."""

    horizon: int = 40
    """Plan length in steps."""
    population: int = 100
    """Random plans per decision."""
    discount: float = 0.9
    """Discount of predicted rewards in a plan's score."""
    budget: int = 0
    """Model steps per decision; when > 0 it sets the population (budget // horizon)."""

    def __post_init__(self) -> None:
        check_common(self)


class RandomShooting:
    """Best of ``population`` uniformly random plans."""

    def __init__(self, spec: ActionSpec, config: RandomShootingConfig | None = None):
        self.spec = spec
        self.config = config or RandomShootingConfig()
        c = self.config
        self.population = population_for(c.budget, c.horizon, 1, c.population)

    def reset(self) -> None:
        pass

    def plan(self, model: ForwardModel, history: History, rng: np.random.Generator) -> Plan:
        c = self.config
        plans = random_plans(self.spec, rng, self.population, c.horizon)
        scores, roll = evaluate(model, history, plans, c.discount)
        best, score, sub = best_of(plans, scores, roll)
        return Plan(best, score, plans.shape[0] * c.horizon, plans, scores, sub)
