"""Ensemble disagreement along rollouts: the compiled kernel against a plain numpy computation
over sklearn's own member trees, and nothing else changed by asking for it."""

import numpy as np
import pytest

from fml.agents import make_agent
from fml.envs import make_env
from fml.models import trees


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
