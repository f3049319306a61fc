"""One contract test parametrised over the planner registry, and a toy problem with a known optimum."""

import dataclasses

import numpy as np
import pytest

from fml.planners import PLANNERS, discounted_scores, model_steps_per_decision
from fml.types import ActionSpec, History, Rollout

BOX = ActionSpec(discrete=False, act_dim=2, low=np.array([-1.0, -2.0]), high=np.array([1.0, 2.0]))
DISC = ActionSpec(discrete=True, act_dim=1, n=3)
HIST = History(np.zeros((1, 2, 1)), np.zeros((1, 1, 1)))


def spaces(entry):
    return [s for s in ("discrete", "box") if s in entry.meta["spaces"]]


CASES = [(e.name, s) for e in PLANNERS for s in spaces(e)]


def make(name, spec, **params):
    entry = PLANNERS.get(name)
    fields = {f.name for f in dataclasses.fields(entry.config_cls)}
    cfg = entry.make_config({k: v for k, v in params.items() if k in fields})
    return entry.factory(spec, cfg), cfg


class Counting:
    """Toy model: reward = first action component; counts model steps; NaN where ``bad``."""

    obs_dim, act_dim, memory = 1, 1, 2

    def __init__(self, bad=None, bad_reward=10.0):
        self.steps = 0
        self.bad = bad
        self.bad_reward = bad_reward

    def rollout(self, history, actions):
        pop, H, _ = actions.shape
        self.steps += pop * H
        r = actions[..., 0].astype(float).copy()
        if self.bad is not None:
            b = self.bad(actions)
            r[b] = self.bad_reward
            r[b, H // 2] = np.nan
        return Rollout(np.zeros((pop, H, 1)), r, np.zeros((pop, H), bool))


@pytest.mark.parametrize("name, space", CASES)
def test_model_steps_per_decision_is_what_the_planner_walks(name, space):
    """The count from a config alone (what equal-budget comparisons check before any run) is the
    number of model steps each decision really walks, with a budget and with explicit plans and
    rounds (RHEA's generations, iCEM's and MPPI's iterations)."""
    spec = BOX if space == "box" else DISC
    settings = [{"budget": 1000, "horizon": 7}, {"horizon": 6, "population": 9, "generations": 3,
                "iterations": 3}, {"horizon": 4, "population": 5}]  # fmt: skip
    for params in settings:
        planner, cfg = make(name, spec, **params)
        model = Counting()
        rng = np.random.default_rng(3)
        plans = [planner.plan(model, HIST, rng) for _ in range(2)]
        assert model.steps == 2 * model_steps_per_decision(cfg), params
        assert all(p.model_steps == model_steps_per_decision(cfg) for p in plans)


@pytest.mark.parametrize("name, space", CASES)
def test_shape_bounds_budget_determinism(name, space):
    spec = BOX if space == "box" else DISC
    budget = 1200
    results = []
    for _ in range(2):
        planner, cfg = make(name, spec, budget=budget, horizon=10)
        model = Counting()
        rng = np.random.default_rng(11)
        plans = [planner.plan(model, HIST, rng) for _ in range(3)]
        assert model.steps == 3 * budget  # budget respected exactly
        assert all(p.model_steps == budget for p in plans)
        results.append(plans)
        for p in plans:
            a = p.actions
            assert a.ndim == 2 and a.shape[1] == spec.act_dim and a.shape[0] >= 1
            if hasattr(cfg, "horizon"):
                assert a.shape[0] == cfg.horizon
            if spec.discrete:
                assert np.all(np.isin(a, np.arange(spec.n)))
            else:
                assert np.all(a >= spec.low) and np.all(a <= spec.high)
    for p, q in zip(*results, strict=True):  # seeded determinism
        np.testing.assert_array_equal(p.actions, q.actions)
    others = []  # another seed gives another plan (a few seeds: two plans may agree by chance)
    for seed in range(12, 16):
        planner, _ = make(name, spec, budget=budget, horizon=10)
        others.append(planner.plan(Counting(), HIST, np.random.default_rng(seed)).actions)
    assert any(not np.array_equal(o, results[0][0].actions) for o in others)


@pytest.mark.parametrize("name, space", CASES)
def test_nan_or_inf_rollouts_are_never_chosen(name, space):
    spec = BOX if space == "box" else DISC
    # plans starting "high" would score best, but their rollouts hold a NaN
    if spec.discrete:
        bad = lambda a: a[:, 0, 0] == 2  # noqa: E731
    else:
        bad = lambda a: a[:, 0, 0] > 0.0  # noqa: E731
    planner, _ = make(name, spec, budget=2000, horizon=8)
    rng = np.random.default_rng(0)
    for _ in range(3):
        planner.reset()  # no warm start: a shifted plan may leave no finite candidate at all
        plan = planner.plan(Counting(bad=bad), HIST, rng)
        assert not bad(plan.actions[None])[0], plan.actions[0]
        assert np.isfinite(plan.score) or plan.score == -np.inf


class Point:
    """1-D point: x' = x + 0.1 u (u in [-1, 1], or discrete {-1, 0, +1}), reward -|x' - 1|."""

    obs_dim, act_dim, memory = 1, 1, 1

    def __init__(self, discrete):
        self.discrete = discrete

    def rollout(self, history, actions):
        u = actions[..., 0] - 1.0 if self.discrete else actions[..., 0]
        x = history.obs[:, -1, 0][:, None] + 0.1 * np.cumsum(u, axis=1)
        r = -np.abs(x - 1.0)
        return Rollout(x[..., None], r, np.zeros_like(r, bool))


def optimum(length, discount):
    x = np.minimum(0.1 * np.arange(1, length + 1), 1.0)
    return float(discounted_scores(-np.abs(x - 1.0)[None], discount)[0])


TOLERANCE = {"random_shooting": 0.6, "rhea": 0.45}
"""Largest accepted normalised regret, (optimum - plan) / (optimum - mean random plan), at 8,000
model steps a decision; 0.15 unless listed. Random shooting is a floor by design (seen: 0.15
discrete, 0.38-0.47 box over seeds); RHEA's uniform resampling is coarse on box actions (seen:
0.25-0.37 box, 0.04 discrete); CEM, MPPI and MCTS land at 0.00-0.11."""


@pytest.mark.parametrize("name, space", CASES)
def test_finds_the_known_optimum_of_a_toy_problem(name, space):
    spec = (ActionSpec(discrete=False, act_dim=1, low=np.array([-1.0]), high=np.array([1.0]))
            if space == "box" else ActionSpec(discrete=True, act_dim=1, n=3))  # fmt: skip
    model = Point(space == "discrete")
    hist = History(np.zeros((1, 1, 1)), np.zeros((1, 0, 1)))
    planner, cfg = make(name, spec, budget=8000, horizon=15, generations=4, iterations=4, elitism=2)
    rng = np.random.default_rng(0)
    plan = planner.plan(model, hist, rng)
    for _ in range(2):  # warm-started planners refine over decisions from the same state
        planner_plan = planner.plan(model, hist, rng)
        plan = planner_plan if planner_plan.actions.shape[0] >= plan.actions.shape[0] else plan
    L = plan.actions.shape[0]
    disc = cfg.discount
    got = float(discounted_scores(model.rollout(hist, plan.actions[None]).rewards, disc)[0])
    rand = discounted_scores(model.rollout(hist, spec.sample(rng, (500, L))).rewards, disc).mean()
    best = optimum(L, disc)
    regret = (best - got) / (best - rand)
    assert regret <= TOLERANCE.get(name, 0.15), (name, L, got, best, rand)
    first = plan.actions[0, 0] - 1.0 if spec.discrete else plan.actions[0, 0]
    assert first > 0.5  # head for the target
