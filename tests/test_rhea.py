"""RHEA: the original's mechanics (shift buffer, mutation, discount), NaN handling, seeding."""

import numpy as np
import pytest

from fml.planners import PLANNERS, RHEA, RHEAConfig, discounted_scores
from fml.types import ActionSpec, History, Rollout

BOX = ActionSpec(discrete=False, act_dim=1, low=np.array([-1.0]), high=np.array([1.0]))
DISCRETE = ActionSpec(discrete=True, act_dim=1, n=3)
HIST = History(np.zeros((1, 2, 1)), np.zeros((1, 1, 1)))


class ActionReward:
    """Toy model: the reward of a step is its first action component; counts model steps."""

    obs_dim, act_dim, memory = 1, 1, 2

    def __init__(self, nan_if=None):
        self.calls = []
        self.nan_if = nan_if

    def rollout(self, history, actions):
        self.calls.append(actions.copy())
        pop, H, _ = actions.shape
        r = actions[..., 0].astype(float).copy()
        if self.nan_if is not None:
            r[self.nan_if(actions), 0] = np.nan
        return Rollout(np.zeros((pop, H, 1)), r, np.zeros((pop, H), bool))


def test_discount_hand_computed():
    r = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 10.0]])
    np.testing.assert_allclose(discounted_scores(r, 0.9), [1 + 0.9 + 0.81, 8.1])
    bad = discounted_scores(np.array([[np.nan, 1.0], [np.inf, 0.0], [1.0, 1.0]]), 0.9)
    assert bad[0] == -np.inf and bad[1] == -np.inf and bad[2] == pytest.approx(1.9)


def test_faithful_defaults():
    c = RHEAConfig()
    assert (c.horizon, c.population, c.generations, c.mutation_rate, c.discount) == (
        40,
        100,
        1,
        0.7,
        0.9,
    )
    assert c.elitism == 0 and not c.crossover
    assert RHEA(DISCRETE).budget == 4000


def test_shift_buffer_and_at_least_one_mutation():
    rng = np.random.default_rng(0)
    planner = RHEA(BOX, RHEAConfig(horizon=6, population=50, mutation_rate=0.0))
    model = ActionReward()
    first = planner.plan(model, HIST, rng).actions
    planner.plan(model, HIST, rng)
    cands = model.calls[1]
    # each candidate: first[1:] shifted in, one new action at the end, exactly one step mutated
    base_prefix = first[1:, 0]
    vals, counts = np.unique(cands[:, -1, 0], return_counts=True)
    tail = vals[np.argmax(counts)]  # the appended action: unmutated in most candidates
    mutated = (cands[:, :-1, 0] != base_prefix).sum(axis=1) + (cands[:, -1, 0] != tail)
    np.testing.assert_array_equal(mutated, 1)


def test_mutation_probability():
    rng = np.random.default_rng(1)
    planner = RHEA(BOX, RHEAConfig(horizon=40, population=100, mutation_rate=0.7))
    model = ActionReward()
    planner.plan(model, HIST, rng)
    planner.plan(model, HIST, rng)
    best = model.calls[0][np.argmax(discounted_scores(model.calls[0][..., 0], 0.9))]
    cands = model.calls[1]
    changed = cands[:, :-1, 0] != best[1:, 0]
    assert changed.mean() == pytest.approx(0.7, abs=0.03)


def test_best_plan_is_chosen_and_nan_never_is():
    rng = np.random.default_rng(2)
    # discrete 3 actions, reward = action index; plans starting with action 2 produce NaN
    model = ActionReward(nan_if=lambda a: a[:, 0, 0] == 2)
    planner = RHEA(DISCRETE, RHEAConfig(horizon=5, population=200))
    plan = planner.plan(model, HIST, rng)
    assert plan.actions[0, 0] != 2
    scores = discounted_scores(model.calls[0][..., 0].astype(float), 0.9)
    scores[model.calls[0][:, 0, 0] == 2] = -np.inf
    assert plan.score == pytest.approx(scores.max())
    assert plan.scores.shape == (200,) and plan.population.shape == (200, 5, 1)
    assert plan.rollout.rewards.shape == (1, 5)


def test_seeded_determinism_and_budget():
    def run(seed):
        planner = RHEA(
            BOX, RHEAConfig(horizon=8, population=16, generations=3, elitism=2, crossover=True)
        )
        model = ActionReward()
        rng = np.random.default_rng(seed)
        plans = [planner.plan(model, HIST, rng) for _ in range(3)]
        return plans, model

    a, ma = run(5)
    b, mb = run(5)
    c, _ = run(6)
    for pa, pb in zip(a, b, strict=True):
        np.testing.assert_array_equal(pa.actions, pb.actions)
    assert not np.array_equal(a[0].actions, c[0].actions)
    assert all(p.model_steps == 3 * 16 * 8 for p in a)
    assert sum(x.shape[0] * x.shape[1] for x in ma.calls) == 3 * 3 * 16 * 8


def test_more_generations_with_elitism_never_score_worse():
    scores = {}
    for g in (1, 5):
        planner = RHEA(BOX, RHEAConfig(horizon=10, population=20, generations=g, elitism=1))
        scores[g] = planner.plan(ActionReward(), HIST, np.random.default_rng(3)).score
    assert scores[5] >= scores[1]
    # the optimum is all +1: sum of 0.9^h over 10 steps
    assert scores[5] <= sum(0.9**h for h in range(10)) + 1e-12


def test_gaussian_mutation_stays_in_bounds_and_is_box_only():
    planner = RHEA(BOX, RHEAConfig(horizon=5, population=30, mutation="gaussian", sigma=2.0))
    model = ActionReward()
    planner.plan(model, HIST, np.random.default_rng(0))
    planner.plan(model, HIST, np.random.default_rng(0))
    assert model.calls[1].min() >= -1 and model.calls[1].max() <= 1
    with pytest.raises(ValueError, match="box"):
        RHEA(DISCRETE, RHEAConfig(mutation="gaussian"))


def test_registered():
    assert "rhea" in PLANNERS
    assert isinstance(PLANNERS.get("rhea").factory(DISCRETE, RHEAConfig()), RHEA)
