"""The compiled tree path against scikit-learn's own predict (bit-for-bit)."""

import numpy as np
import pytest
from sklearn.ensemble import ExtraTreesRegressor, RandomForestRegressor
from sklearn.tree import DecisionTreeClassifier, DecisionTreeRegressor

from fml.agents import make_agent
from fml.envs import make_env
from fml.models import trees


def _data(n=2000, d=6, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d))
    X[:, 0] = np.round(X[:, 0], 1)  # ties and repeated values
    y = np.sin(X[:, 0]) + X[:, 1] * X[:, 2] + 0.1 * rng.normal(size=n)
    return X, y


@pytest.mark.parametrize(
    "est",
    [
        DecisionTreeRegressor(random_state=0),
        DecisionTreeRegressor(max_depth=4, random_state=1),
        RandomForestRegressor(n_estimators=7, random_state=0),
        ExtraTreesRegressor(n_estimators=5, random_state=0),
        DecisionTreeRegressor(max_leaf_nodes=60, random_state=0),  # best-first: relabelled
    ],
    ids=["tree", "shallow", "forest", "extra", "best-first"],
)
def test_compiled_predict_equals_sklearn(est):
    X, y = _data()
    est.fit(X[:1500], y[:1500])
    packed = trees.pack([est])
    Xq = np.concatenate([X[1500:], X[:200]])  # held-out and training points
    got = trees.predict(packed, Xq)[:, 0]
    np.testing.assert_array_equal(got, est.predict(Xq))


def test_pack_refuses_what_its_nodes_cannot_hold():
    X = np.random.default_rng(0).normal(size=(50, 130))  # more features than a node's 7 bits
    with pytest.raises(TypeError, match="features"):
        trees.pack([DecisionTreeRegressor(random_state=0).fit(X, X[:, 0])])


def test_compiled_classifier_matches_predict():
    X, y = _data()
    clf = DecisionTreeClassifier(max_depth=6, random_state=0).fit(X, y > 0.5)
    packed = trees.pack([clf])
    p = trees.predict(packed, X)[:, 0]
    np.testing.assert_array_equal(p > 0.5, clf.predict(X))


def test_inputs_near_float32_rounding_follow_sklearn():
    # thresholds sit at midpoints; queries just around them must go the way sklearn sends them
    X, y = _data(500, 3)
    est = DecisionTreeRegressor(random_state=0).fit(X, y)
    thr = est.tree_.threshold[est.tree_.feature >= 0]
    feat = est.tree_.feature[est.tree_.feature >= 0]
    Q = np.repeat(X[:1], len(thr) * 3, axis=0).copy()
    for k, (f, t) in enumerate(zip(feat, thr, strict=True)):
        Q[3 * k, f] = t
        Q[3 * k + 1, f] = np.nextafter(t, np.inf)
        Q[3 * k + 2, f] = np.nextafter(t, -np.inf)
    np.testing.assert_array_equal(trees.predict(trees.pack([est]), Q)[:, 0], est.predict(Q))
    # the kernels compare float32 inputs with float32 thresholds (rounded down): the float32
    # values next to each threshold must still go sklearn's way
    Q32 = np.repeat(X[:1], len(thr) * 3, axis=0).astype(np.float32)
    for k, (f, t) in enumerate(zip(feat, thr, strict=True)):
        t32 = np.float32(t)
        Q32[3 * k, f] = t32
        Q32[3 * k + 1, f] = np.nextafter(t32, np.float32(np.inf))
        Q32[3 * k + 2, f] = np.nextafter(t32, np.float32(-np.inf))
    Q32 = Q32.astype(np.float64)
    np.testing.assert_array_equal(trees.predict(trees.pack([est]), Q32)[:, 0], est.predict(Q32))


def test_compiled_equals_sklearn_on_a_model_fitted_in_a_real_run():
    env = make_env("CartPole-v1", seed=0)
    agent = make_agent("dfm", env, 0, {"population": 20, "horizon": 10})
    env.reset(seed=0)
    agent.learn(600)
    model = agent.model
    assert model.packed is not None and model.n_fits > 1
    X = model.X
    for j, est in enumerate(model.estimators):
        np.testing.assert_array_equal(trees.predict(model.packed, X)[:, j], est.predict(X))
    # fused rollout == per-step sklearn predict, over a population of plans
    hist = agent.history()
    plans = agent.spec.sample(np.random.default_rng(1), (30, 15))
    fast = model.rollout(hist, plans)
    slow = model._rollout_predict(hist.repeat(30), plans)
    np.testing.assert_array_equal(fast.states, slow.states)
    np.testing.assert_array_equal(fast.rewards, slow.rewards)


def test_parallel_rollout_equals_serial():
    env = make_env("Pendulum-v1", seed=0)
    agent = make_agent("dfm", env, 0, {"population": 10, "horizon": 5})
    env.reset(seed=0)
    agent.learn(400)
    packed = agent.model.packed
    plans = agent.spec.sample(np.random.default_rng(2), (37, 12))  # not a multiple of the lanes
    hist = agent.history().repeat(37)
    serial = trees.rollout(packed, hist.obs, hist.act, plans, False, 3, -1, threads=1)
    parallel = trees.rollout(packed, hist.obs, hist.act, plans, False, 3, -1, threads=2)
    for s, p in zip(serial[:3], parallel[:3], strict=True):
        np.testing.assert_array_equal(s, p)
    assert serial[3] is None and parallel[3] is None


def test_block_width_changes_no_result():
    """The serial rollout walks a whole population at once (SERIAL_LANES); any width gives
    the same states, rewards, ends and disagreement, through the members' mean and sampled."""
    env = make_env("Pendulum-v1", seed=0)
    params = {"population": 10, "horizon": 5, "regressor": "extra_trees",
              "regressor_params": {"n_estimators": 3}}  # fmt: skip
    agent = make_agent("dfm", env, 0, params)
    env.reset(seed=0)
    agent.learn(400)
    packed = agent.model.packed
    assert packed.target_start[1] - packed.target_start[0] == 3
    pop = trees.SERIAL_LANES + 22  # two blocks at the default width, the second partial
    plans = agent.spec.sample(np.random.default_rng(3), (pop, 12))
    hist = agent.history().repeat(pop)
    scale = np.array([0.5, 1.0, 2.0])
    members = np.arange(pop) % 3
    for m in (None, members):
        ref = trees.rollout(packed, hist.obs, hist.act, plans, False, 3, -1, scale=scale,
                            members=m)  # fmt: skip
        assert ref[3].max() > 0  # the members disagree somewhere
        for lanes in (1, 7, trees.LANES, trees.SERIAL_LANES, 2 * pop):
            for threads in (1, 2):
                got = trees.rollout(packed, hist.obs, hist.act, plans, False, 3, -1,
                                    threads=threads, scale=scale, members=m, lanes=lanes)  # fmt: skip
                for a, b in zip(ref, got, strict=True):
                    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="lanes"):
        trees.rollout(packed, hist.obs, hist.act, plans, False, 3, -1, lanes=0)


def test_grown_trees_pack_as_their_estimators_do():
    """The exact builder's arrays pack exactly as the sklearn estimators made from them pack
    (both relabelled breadth-first)."""
    from fml.models.cart import SortedInputs, grow_tree

    rng = np.random.default_rng(4)
    X = rng.normal(size=(3000, 5)).astype(np.float32)
    X[:, 4] = rng.integers(0, 3, 3000)
    inputs = SortedInputs()
    inputs.update(X)
    grown = [grow_tree(inputs, y, j) for j, y in enumerate(rng.normal(size=(3, 3000)))]
    a = trees.pack(grown)
    b = trees.pack([g.estimator() for g in grown])
    for field in ("nodes", "value", "tree_start", "depth", "target_start"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    assert a.n_nodes == sum(g.node_count for g in grown) > 5000
