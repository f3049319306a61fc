"""Ensemble disagreement along rollouts: the compiled kernel against a plain numpy computation
over sklearn's own member trees, and nothing else changed by asking for it."""

import numpy as np
import pytest

from fml.agents import make_agent
from fml.envs import make_env
from fml.models import trees
from fml.types import History


def _fitted(regressor: str, params: dict, steps: int = 400):
    env = make_env("Pendulum-v1", seed=0)
    agent = make_agent("dfm", env, 0, {"population": 10, "horizon": 5, "regressor": regressor,
                                       "regressor_params": params})  # fmt: skip
    env.reset(seed=0)
    agent.learn(steps)
    return agent


def _numpy_rollout_spread(model, hist, plans):
    """Disagreement by hand: roll the members' mean forward with sklearn's predict, and at each
    step take each state target's members' std over the data's std, averaged."""
    pop, H, _ = plans.shape
    D, m = model.obs_dim, model.memory
    scale = model.Y[:, :D].std(axis=0)
    obs = hist.obs.copy()
    act = np.concatenate([hist.act, np.zeros((pop, 1, model.act_dim))], axis=1)
    out = np.zeros((pop, H))
    for h in range(H):
        act[:, m - 1] = plans[:, h]
        X = np.concatenate([obs.reshape(pop, -1), act.reshape(pop, -1)], axis=1)
        nxt = np.empty((pop, D))
        for d in range(D):
            est = model.estimators[d]
            P = np.stack([t.predict(X.astype(np.float32)) for t in est.estimators_])
            out[:, h] += P.std(axis=0) / scale[d]
            nxt[:, d] = obs[:, m - 1, d] + est.predict(X)
        out[:, h] /= D
        obs = np.concatenate([obs[:, 1:], nxt[:, None]], axis=1)
        act = np.concatenate([act[:, 1:], act[:, -1:]], axis=1)
    return out


@pytest.mark.parametrize("regressor", ["extra_trees", "forest"])
def test_kernel_disagreement_matches_numpy_over_sklearn_members(regressor):
    agent = _fitted(regressor, {"n_estimators": 5})
    model = agent.model
    assert model.packed is not None
    plans = agent.spec.sample(np.random.default_rng(1), (21, 6))
    hist = agent.history().repeat(21)
    plain = model.rollout(hist, plans)
    got = model.rollout(hist, plans, disagreement=True)
    assert plain.disagreement is None
    for field in ("states", "rewards", "terminated"):  # asking changes nothing else
        np.testing.assert_array_equal(getattr(got, field), getattr(plain, field))
    want = _numpy_rollout_spread(model, hist, plans)
    np.testing.assert_allclose(got.disagreement, want, rtol=1e-6, atol=1e-9)
    assert (got.disagreement > 0).all()
    # the estimator path (compiled off) computes the same
    model.packed = None
    slow = model.rollout(hist, plans, disagreement=True)
    np.testing.assert_allclose(slow.disagreement, want, rtol=1e-6, atol=1e-9)


def test_single_trees_have_no_disagreement_and_keep_their_rollout():
    agent = _fitted("tree", {}, steps=300)
    model = agent.model
    plans = agent.spec.sample(np.random.default_rng(2), (17, 4))
    hist = agent.history().repeat(17)
    plain = model.rollout(hist, plans)
    got = model.rollout(hist, plans, disagreement=True)
    np.testing.assert_array_equal(got.states, plain.states)
    np.testing.assert_array_equal(got.rewards, plain.rewards)
    assert got.disagreement is not None and not got.disagreement.any()


def test_disagreement_scale_is_checked():
    agent = _fitted("extra_trees", {"n_estimators": 3}, steps=250)
    hist = agent.history()
    plans = agent.spec.sample(np.random.default_rng(3), (4, 3))
    with pytest.raises(ValueError, match="scale"):
        trees.rollout(agent.model.packed, hist.repeat(4).obs, hist.repeat(4).act, plans, False,
                      3, -1, scale=np.zeros(3))  # fmt: skip


def test_parallel_disagreement_equals_serial():
    agent = _fitted("extra_trees", {"n_estimators": 4}, steps=250)
    model = agent.model
    hist = agent.history().repeat(37)
    plans = agent.spec.sample(np.random.default_rng(4), (37, 5))  # not a multiple of the lanes
    scale = model.disagreement_scale()
    a = trees.rollout(model.packed, hist.obs, hist.act, plans, False, 3, -1, 1, scale)
    b = trees.rollout(model.packed, hist.obs, hist.act, plans, False, 3, -1, 2, scale)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("regressor", ["extra_trees", "forest"])
def test_sampled_rollout_follows_each_plans_member_bit_for_bit(regressor):
    """Trajectory sampling: plan p's whole rollout is member members[p]'s own, as a model made
    of that member's trees alone rolls it (states, rewards, ends, bit for bit), and the
    estimator path (compiled off) gives the same."""
    agent = _fitted(regressor, {"n_estimators": 4})
    model = agent.model
    plans = agent.spec.sample(np.random.default_rng(3), (21, 6))
    hist = agent.history().repeat(21)
    members = np.random.default_rng(4).integers(0, 9, size=21)  # taken modulo the 4 members
    args = dict(absolute=False, reward_target=model.obs_dim, term_target=-1)
    s, r, t, _ = trees.rollout(model.packed, hist.obs, hist.act, plans, members=members, **args)
    mean_s = trees.rollout(model.packed, hist.obs, hist.act, plans, **args)[0]
    assert not np.array_equal(s, mean_s)  # the members differ from their mean
    for k in range(4):
        alone = trees.pack([est.estimators_[k] for est in model.estimators])
        rows = members % 4 == k
        sk, rk, tk, _ = trees.rollout(alone, hist.obs[rows], hist.act[rows], plans[rows], **args)
        np.testing.assert_array_equal(s[rows], sk)
        np.testing.assert_array_equal(r[rows], rk)
        np.testing.assert_array_equal(t[rows], tk)
    slow = model._rollout_predict(hist, plans, members=members)
    np.testing.assert_allclose(slow.states, s, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(slow.rewards, r, rtol=1e-12, atol=1e-12)
    # asking for the disagreement changes nothing else; it is measured over all members
    s2, r2, _, u = trees.rollout(model.packed, hist.obs, hist.act, plans, members=members,
                                 scale=model.disagreement_scale(), **args)  # fmt: skip
    np.testing.assert_array_equal(s2, s)
    np.testing.assert_array_equal(r2, r)
    assert (u > 0).all()


def test_plan_members_take_turns_and_depend_only_on_the_window():
    env = make_env("Pendulum-v1", seed=0)
    params = {"population": 10, "horizon": 5, "regressor": "extra_trees",
              "regressor_params": {"n_estimators": 3}, "ensemble_rollout": "sample"}  # fmt: skip
    agent = make_agent("dfm", env, 0, params)
    env.reset(seed=0)
    agent.learn(300)
    model = agent.model
    hist = agent.history()
    m = model.plan_members(hist, 10)
    assert m is not None and sorted(set(m.tolist())) == [0, 1, 2]
    assert np.array_equal(np.diff(m) % 3, np.ones(9, dtype=int))  # in turn
    np.testing.assert_array_equal(model.plan_members(hist, 10), m)  # no state kept
    windows = [History.start(model.X[i, :3], 2, 1) for i in range(12)]
    offsets = {int(model.plan_members(w, 1)[0]) for w in windows}
    assert len(offsets) > 1  # the window moves the turn
    faithful = make_agent("dfm", make_env("Pendulum-v1", seed=0), 0, {"population": 10})
    assert faithful.model.plan_members(hist, 10) is None


def test_sampled_rollout_runs_repeat_and_need_an_ensemble():
    from fml.settings import ConfigError

    params = {"population": 10, "horizon": 5, "regressor": "extra_trees",
              "regressor_params": {"n_estimators": 3}, "ensemble_rollout": "sample"}  # fmt: skip
    data = []
    for _ in range(2):
        env = make_env("CartPole-v1", seed=0)
        agent = make_agent("dfm", env, 0, params)
        env.reset(seed=0)
        data.append(agent.learn(400).model.Y)
    np.testing.assert_array_equal(data[0], data[1])  # the same transitions, run twice
    with pytest.raises(ConfigError, match="ensemble_rollout='sample' needs an ensemble"):
        make_agent("dfm", make_env("CartPole-v1", seed=0), 0, {"ensemble_rollout": "sample"})
