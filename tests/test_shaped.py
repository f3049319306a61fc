"""Disagreement-shaped planning (``fml.models.shaped``, the DFM agent's pessimism, optimism and
adaptive horizon): the shaping arithmetic, the agent's options and their errors, and the
faithful agent untouched."""

from dataclasses import replace

import numpy as np
import pytest

from fml.agents import make_agent
from fml.envs import make_env
from fml.models.shaped import ShapedModel, Shaping, shape
from fml.settings import ConfigError
from fml.types import Rollout


def _roll(rewards, u):
    r = np.asarray(rewards, float)
    return Rollout(np.zeros(r.shape + (1,)), r, np.zeros(r.shape, bool), np.asarray(u, float))


def test_shape_penalises_rewards_bonus_adds_and_horizon_cuts():
    roll = _roll([[1.0, 1.0, 1.0, 1.0], [2.0, 2.0, 2.0, 2.0]], [[0.1, 0.2, 0.3, 0.4], [1.0] * 4])
    out, used = shape(roll, Shaping(penalty=2.0))
    np.testing.assert_allclose(out.rewards, [[0.8, 0.6, 0.4, 0.2], [0.0] * 4])
    assert used.tolist() == [4, 4]
    out, _ = shape(roll, Shaping(penalty=1.0, bonus=3.0))
    np.testing.assert_allclose(out.rewards, roll.rewards + 2.0 * roll.disagreement)
    # summed disagreement 0.1, 0.3, 0.6, 1.0 and 1, 2, 3, 4: cut before the first above 0.5
    # (the first step always counts); past the cut, the last trusted step's reward
    roll = _roll([[1.0, 2.0, 3.0, 4.0], [-2.0, -3.0, -4.0, -5.0]], roll.disagreement)
    out, used = shape(roll, Shaping(max_disagreement=0.5))
    assert used.tolist() == [2, 1]
    np.testing.assert_allclose(out.rewards, [[1.0, 2.0, 2.0, 2.0], [-2.0] * 4])
    out, used = shape(roll, Shaping(penalty=1.0, max_disagreement=0.5))
    np.testing.assert_allclose(out.rewards, [[0.9, 1.8, 1.8, 1.8], [-3.0] * 4])
    np.testing.assert_array_equal(out.states, roll.states)
    with pytest.raises(ValueError, match="disagreement"):
        shape(Rollout(roll.states, roll.rewards, roll.terminated), Shaping(penalty=1.0))
    with pytest.raises(ValueError, match="bonus"):
        Shaping(bonus=-1.0)
    assert not Shaping().active and Shaping(max_disagreement=3.0).active


def _agent(params, steps=300, seed=0):
    env = make_env("Pendulum-v1", seed=seed)
    agent = make_agent("dfm", env, seed, {"population": 12, "horizon": 6, **params})
    env.reset(seed=seed)
    agent.learn(steps)
    return agent


ENSEMBLE = {"regressor": "extra_trees", "regressor_params": {"n_estimators": 4}}


def test_pessimism_changes_what_the_planner_sees_and_counts_horizons():
    agent = _agent({**ENSEMBLE, "pessimism": 5.0, "max_disagreement": 2.0})
    assert isinstance(agent.world, ShapedModel) and isinstance(agent.eval_world, ShapedModel)
    hist = agent.history()
    plans = agent.spec.sample(np.random.default_rng(0), (8, 6))
    raw = agent.model.rollout(hist, plans, disagreement=True)
    seen = agent.world.rollout(hist, plans)
    # the penalty is in units of the reward's spread over the data (Pendulum's: several)
    unit = agent.model.reward_scale()
    assert unit == pytest.approx(agent.model.Y[: agent.model.fitted_on, 3].std()) and unit > 1.5
    sh = agent.config.shaping(training=True)
    want, _ = shape(raw, replace(sh, penalty=sh.penalty * unit))
    np.testing.assert_array_equal(seen.rewards, want.rewards)
    np.testing.assert_array_equal(seen.states, raw.states)
    assert (seen.rewards != raw.rewards).any()
    t = agent.timings()
    assert 0 < t["horizon_used"] <= 6


def test_exploration_bonus_decays_with_the_data_and_stays_out_of_evaluation():
    agent = _agent({**ENSEMBLE, "optimism": 4.0, "optimism_halflife": 100}, steps=250)
    assert agent._bonus_scale() == pytest.approx(1 / (1 + agent.model.n / 100))
    assert agent.world.shaping.bonus == 4.0 and agent.eval_world.shaping.bonus == 0.0
    hist = agent.history()
    plans = agent.spec.sample(np.random.default_rng(1), (8, 6))
    raw = agent.model.rollout(hist, plans, disagreement=True)
    seen = agent.world.rollout(hist, plans)
    bonus = 4.0 * agent._bonus_scale() * agent.model.reward_scale()
    np.testing.assert_allclose(seen.rewards, raw.rewards + bonus * raw.disagreement)
    np.testing.assert_array_equal(agent.eval_world.rollout(hist, plans).rewards, raw.rewards)


@pytest.mark.parametrize("params, match", [
    ({"pessimism": 1.0}, "pessimism needs an ensemble"),
    ({"max_disagreement": 3.0}, "max_disagreement needs an ensemble"),
    ({**ENSEMBLE, "optimism": -1.0}, "optimism must be >= 0"),
    ({**ENSEMBLE, "optimism_halflife": 0}, "optimism_halflife"),
])  # fmt: skip
def test_shaping_options_fail_clearly_before_any_compute(params, match):
    env = make_env("Pendulum-v1", seed=0)
    with pytest.raises((ConfigError, ValueError), match=match):
        make_agent("dfm", env, 0, params)


def test_shaped_runs_repeat_and_the_faithful_agent_is_untouched():
    a = _agent({**ENSEMBLE, "pessimism": 1.0, "optimism": 1.0}, steps=260, seed=3)
    b = _agent({**ENSEMBLE, "pessimism": 1.0, "optimism": 1.0}, steps=260, seed=3)
    np.testing.assert_array_equal(a.model.Y, b.model.Y)  # same transitions, run twice
    plain = _agent({}, steps=200)
    assert plain.world is plain.model and plain.eval_world is plain.model
    assert "horizon_used" not in plain.timings()


def test_fitted_value_iterates_towards_the_discounted_return():
    from fml.models.value import FittedValue, ValueConfig

    rng = np.random.default_rng(0)
    v = FittedValue(2, ValueConfig(discount=0.5, members=3), seed=1)
    assert not v.is_fitted and v.predict(np.zeros((3, 2))).tolist() == [0.0] * 3
    # reward 1 everywhere; states in a disc never end, states near (5, 0) always do
    S = rng.uniform(-1, 1, size=(2000, 2))
    ends = np.array([5.0, 0.0]) + rng.uniform(-0.2, 0.2, size=(500, 2))
    for i in range(len(S) - 1):
        v.add(S[i], 1.0, S[i + 1], False)
    for e in ends:
        v.add(e, 1.0, S[0], True)
    for k in range(1, 5):
        v.fit()
        inside = v.predict(np.array([[0.0, 0.0], [0.5, -0.5]]))
        np.testing.assert_allclose(inside, 2 * (1 - 0.5**k), rtol=1e-12)  # 1 + 0.5 + ...
        np.testing.assert_allclose(v.predict(np.array([[5.0, 0.1]])), 1.0)  # an end: r alone
    with pytest.raises(RuntimeError):
        FittedValue(2, ValueConfig(), 0).fit()


def test_fitted_value_predicts_what_its_sklearn_forest_predicts_bit_for_bit():
    """The value predicts through the compiled tree kernels: the same numbers as sklearn's
    ``predict`` of the forest it fitted (so stored dfm_plus runs keep their episodes), also after
    a pickle round trip and for an agent saved before the packing (no ``_packed``)."""
    import pickle

    from fml.models.value import FittedValue, ValueConfig

    rng = np.random.default_rng(11)
    S = rng.normal(size=(700, 4)) * [1.0, 3.0, 0.1, 10.0]
    r = np.sin(S[:, 0]) + S[:, 1] ** 2 + rng.normal(0, 0.1, size=700)
    v = FittedValue(4, ValueConfig(0.9, 7), seed=2)
    for i in range(len(S) - 1):
        v.add(S[i], r[i], S[i + 1], i % 97 == 96)
    probe = np.vstack([rng.normal(size=(37, 4)) * [1.0, 3.0, 0.1, 10.0], S[:20]])
    for _ in range(3):
        v.fit()
        np.testing.assert_array_equal(v.predict(probe), v.model.predict(probe))
    old = pickle.loads(pickle.dumps(v))
    del old._packed  # as unpickled from before the packing
    np.testing.assert_array_equal(old.predict(probe), v.model.predict(probe))
    assert v.predict(probe[:0]).shape == (0,)


def test_several_value_iterations_per_fit_equal_as_many_single_fits():
    from fml.models.value import FittedValue, ValueConfig

    rng = np.random.default_rng(3)
    S = rng.uniform(-1, 1, size=(300, 2))
    r = rng.normal(size=300)
    one, three = (FittedValue(2, ValueConfig(0.8, 4, iterations_per_fit=k), seed=5) for k in (1, 3))
    for v in (one, three):
        for i in range(len(S) - 1):
            v.add(S[i], r[i], S[i + 1], i % 50 == 49)
    for _ in range(3):
        one.fit()
    three.fit()
    assert one.iterations == three.iterations == 3
    probe = rng.uniform(-1, 1, size=(20, 2))
    np.testing.assert_array_equal(one.predict(probe), three.predict(probe))
    first = FittedValue(2, ValueConfig(0.8, 4), seed=5)
    for i in range(len(S) - 1):
        first.add(S[i], r[i], S[i + 1], i % 50 == 49)
    first.fit()
    assert not np.array_equal(first.predict(probe), three.predict(probe))  # the iterations count
    with pytest.raises(ValueError, match="iterations_per_fit"):
        ValueConfig(iterations_per_fit=0)


def test_add_value_scores_the_state_reached_unless_the_plan_ended():
    from fml.models.shaped import add_value

    class V:
        def predict(self, s):
            return s[:, 0] * 10.0

    states = np.arange(2 * 3, dtype=float).reshape(2, 3, 1)  # plan 0: 0,1,2; plan 1: 3,4,5
    roll = Rollout(states, np.ones((2, 3)), np.array([[False] * 3, [False, True, True]]))
    out = add_value(roll, np.array([3, 2]), V(), 0.5)
    np.testing.assert_allclose(out.rewards, [[1, 1, 1 + 0.5 * 20], [1, 1, 1]])  # plan 1 ended
    out = add_value(roll, np.array([1, 1]), V(), 0.5)
    np.testing.assert_allclose(out.rewards[:, 0], [1 + 0.5 * 0, 1 + 0.5 * 30])


def test_agent_with_a_value_fits_it_and_plans_with_it():
    a = _agent({"value": "fitted", "value_interval": 100, "value_members": 3}, steps=300, seed=2)
    assert a.value is not None and a.value.iterations == 3
    assert isinstance(a.world, ShapedModel) and a.world.value is a.value
    assert a.world.discount == a.config.planner_config.discount
    hist = a.history()
    plans = a.spec.sample(np.random.default_rng(5), (6, 6))
    raw = a.model.rollout(hist, plans)
    seen = a.world.rollout(hist, plans)
    extra = a.config.planner_config.discount * a.value.predict(raw.states[:, -1])
    np.testing.assert_allclose(seen.rewards[:, -1], raw.rewards[:, -1] + extra)
    t = a.timings()
    assert t["value_fit"] > 0 and t["horizon_used"] == 6
    b = _agent({"value": "fitted", "value_interval": 100, "value_members": 3}, steps=300, seed=2)
    np.testing.assert_array_equal(a.model.Y, b.model.Y)
