"""Rolling Horizon Evolutionary Algorithm (Perez Liebana et al. 2013; Gaina et al. 2017).

The faithful default is the original study's: horizon 40, 100 candidates, one generation per
environment step. Each candidate is the previous step's best plan shifted by one step with a
random action appended, then every time step resampled with probability 0.7 (at least one step
per candidate). Score: predicted rewards summed with discount 0.9. No crossover, no elitism, no
terminal value. Box actions are resampled uniformly within the bounds.

Variants (parameters): several generations (tournament selection of parents), elitism (the best
``elitism`` plans of a generation survive unchanged; in the first generation the shifted previous
plan itself), uniform crossover, and Gaussian mutation for box actions.

Budget: ``generations * population * horizon`` model steps per decision.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from fml.planners.base import best_of, clip_plans, evaluate, population_for, random_plans, shifted
from fml.types import ActionSpec, ForwardModel, History, Plan


@dataclass(frozen=True)
class RHEAConfig:
    """Hyperparameters of RHEA (defaults: the original study's)."""

    horizon: int = 40
    """Plan length in steps."""
    population: int = 100
    """Candidate plans per generation."""
    generations: int = 1
    """Generations per environment step (the original: 1)."""
    mutation_rate: float = 0.7
    """Probability that a time step of a candidate is mutated (at least one step always is)."""
    discount: float = 0.9
    """Discount of predicted rewards in a plan's score."""
    elitism: int = 0
    """Plans carried unchanged into the next generation (first generation: the shifted plan)."""
    crossover: bool = False
    """Uniform crossover between two tournament-selected parents (generations > 1)."""
    mutation: Literal["resample", "gaussian"] = "resample"
    """Mutate by uniform resampling, or (box actions only) by Gaussian perturbation."""
    sigma: float = 0.1
    """Std of the Gaussian mutation as a fraction of each action dimension's range."""
    shift: bool = True
    """Warm-start each decision from the previous best plan shifted by one step."""
    budget: int = 0
    """Model steps per decision; when > 0 it sets the population (budget // (horizon x
    generations)), overriding ``population``."""

    def __post_init__(self) -> None:
        for name in ("horizon", "population", "generations"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if not 0.0 <= self.mutation_rate <= 1.0:
            raise ValueError(f"mutation_rate must be in [0, 1], got {self.mutation_rate}")
        if not 0.0 < self.discount <= 1.0:
            raise ValueError(f"discount must be in (0, 1], got {self.discount}")
        if self.budget < 0:
            raise ValueError(f"budget must be >= 0, got {self.budget}")
        pop = population_for(self.budget, self.horizon, self.generations, self.population)
        if not 0 <= self.elitism < pop:
            raise ValueError(f"elitism must be in [0, population), got {self.elitism}")
        if self.sigma <= 0:
            raise ValueError(f"sigma must be > 0, got {self.sigma}")


class RHEA:
    """RHEA over a learned (or true) model. ``plan`` returns the best plan of its last search."""

    def __init__(self, spec: ActionSpec, config: RHEAConfig | None = None):
        self.spec = spec
        self.config = config or RHEAConfig()
        if self.config.mutation == "gaussian" and spec.discrete:
            raise ValueError("gaussian mutation needs a box action space")
        c = self.config
        self.population = population_for(c.budget, c.horizon, c.generations, c.population)
        self._best: np.ndarray | None = None

    def reset(self) -> None:
        self._best = None

    @property
    def budget(self) -> int:
        """Model steps per decision."""
        c = self.config
        return c.generations * self.population * c.horizon

    def _base(self, rng: np.random.Generator) -> np.ndarray:
        c = self.config
        if self._best is None or not c.shift:
            return random_plans(self.spec, rng, 1, c.horizon)[0]
        tail = random_plans(self.spec, rng, 1, 1)[0]
        return shifted(self._best, tail)

    def _mutate(self, plans: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        c = self.config
        n, H, _ = plans.shape
        mask = rng.random((n, H)) < c.mutation_rate
        none = ~mask.any(axis=1)
        if none.any():
            mask[np.flatnonzero(none), rng.integers(0, H, size=int(none.sum()))] = True
        if c.mutation == "gaussian":
            scale = c.sigma * (self.spec.high - self.spec.low)
            noise = rng.normal(0.0, 1.0, size=plans.shape) * scale
            out = plans + noise * mask[..., None]
            return clip_plans(self.spec, out)
        fresh = random_plans(self.spec, rng, n, H)
        return np.where(mask[..., None], fresh, plans)

    def _offspring(
        self, pop: np.ndarray, scores: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Tournament-selected (and optionally crossed-over) parents, before mutation."""
        n = self.population
        idx = rng.integers(0, len(pop), size=(n, 2))
        first = np.where(scores[idx[:, 0]] >= scores[idx[:, 1]], idx[:, 0], idx[:, 1])
        if not self.config.crossover:
            return pop[first].copy()
        idx2 = rng.integers(0, len(pop), size=(n, 2))
        second = np.where(scores[idx2[:, 0]] >= scores[idx2[:, 1]], idx2[:, 0], idx2[:, 1])
        take = rng.random((n, pop.shape[1])) < 0.5
        return np.where(take[..., None], pop[first], pop[second])

    def plan(self, model: ForwardModel, history: History, rng: np.random.Generator) -> Plan:
        c = self.config
        base = self._base(rng)
        best_plan, best_score, best_roll = None, -np.inf, None
        pop = scores = None
        steps = 0
        for g in range(c.generations):
            if g == 0:
                children = self._mutate(np.repeat(base[None], self.population, axis=0), rng)
                if c.elitism > 0:
                    children[0] = base
            else:
                assert pop is not None and scores is not None
                children = self._mutate(self._offspring(pop, scores, rng), rng)
                if c.elitism > 0:
                    elite = np.argsort(-scores, kind="stable")[: c.elitism]
                    children[: c.elitism] = pop[elite]
            child_scores, roll = evaluate(model, history, children, c.discount)
            steps += children.shape[0] * children.shape[1]
            cand = best_of(children, child_scores, roll)
            if best_plan is None or cand[1] > best_score:
                best_plan, best_score, best_roll = cand
            pop, scores = children, child_scores
        assert best_plan is not None
        self._best = best_plan
        return Plan(
            actions=best_plan,
            score=best_score,
            model_steps=steps,
            population=pop,
            scores=scores,
            rollout=best_roll,
        )
