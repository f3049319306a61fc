"""The exact tree builder grows scikit-learn's trees, bit for bit."""

import numpy as np
import pytest
import sklearn
from sklearn.tree import DecisionTreeRegressor

from fml.experiment.train import prepare, run
from fml.models import DecomposedForwardModel, ModelConfig
from fml.models.cart import SKLEARN_VERSION, SortedInputs, build_tree

FIELDS = ("children_left", "children_right", "feature", "threshold", "value", "n_node_samples",
          "impurity")  # fmt: skip


def identical(a, b) -> bool:
    ta, tb = a.tree_, b.tree_
    return (
        ta.node_count == tb.node_count
        and ta.max_depth == tb.max_depth
        and all(np.array_equal(getattr(ta, k), getattr(tb, k)) for k in FIELDS)
    )


def test_the_pinned_sklearn_version_is_the_one_installed():
    # The builder replays sklearn's tree-growing rules; a new sklearn may change them. Re-run
    # tests/test_cart.py against the new version, then update SKLEARN_VERSION.
    assert sklearn.__version__ == SKLEARN_VERSION, (
        f"fml.models.cart reproduces scikit-learn {SKLEARN_VERSION}, but {sklearn.__version__} "
        "is installed: check the builder against it before trusting refits"
    )


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_identical_to_sklearn_on_random_data_with_ties(seed):
    rng = np.random.default_rng(seed)
    n = 800
    X = rng.normal(size=(n, 6))
    X[:, 0] = np.round(X[:, 0], 1)  # many ties
    X[:, 4] = rng.integers(0, 3, n)  # a discrete column
    X[:, 5] = 1.0  # a constant column
    X[n // 2 :, 1] = X[: n // 2, 1]  # duplicated values
    for y in (np.sin(X[:, 0]) + X[:, 1] * X[:, 4] + 0.05 * rng.normal(size=n),
              (X[:, 2] > 0).astype(float),  # constant targets in many nodes
              np.round(rng.normal(size=n), 2)):  # fmt: skip
        inputs = SortedInputs()
        inputs.update(X)
        for rs in (0, 3, 99):
            a = build_tree(inputs, y, rs)
            b = DecisionTreeRegressor(random_state=rs).fit(X, y)
            assert identical(a, b)
            np.testing.assert_array_equal(a.predict(X[:50] + 0.01), b.predict(X[:50] + 0.01))


@pytest.mark.parametrize("task", ["CartPole-v1", "Pendulum-v1", "LunarLander-v3"])
def test_identical_to_sklearn_on_a_real_run(task):
    res = run(prepare("dfm", task, 1200, 0, {"population": 8, "horizon": 4}), keep_agent=True)
    model = res.agent.model
    assert model.uses_exact_builder and model.n_fits > 1
    n = model.fitted_on  # the rows of the last refit
    X, Y = model.X[:n], model.Y[:n]
    for j, est in enumerate(model.estimators):
        ref = DecisionTreeRegressor(random_state=int(model._seeds[j])).fit(X, Y[:, j])
        assert identical(est, ref), (task, j)


def test_merged_sorted_inputs_equal_a_fresh_sort():
    rng = np.random.default_rng(0)
    X = np.round(rng.normal(size=(500, 4)), 2)
    inc = SortedInputs()
    for n in (100, 250, 500):
        inc.update(X[:n])
    fresh = SortedInputs()
    fresh.update(X)
    vals_inc = np.take_along_axis(inc.XT, inc.order, axis=1)
    vals_fresh = np.take_along_axis(fresh.XT, fresh.order, axis=1)
    np.testing.assert_array_equal(vals_inc, vals_fresh)  # sorted values agree (ties may permute)
    y = rng.normal(size=500)
    assert identical(build_tree(inc, y, 5), build_tree(fresh, y, 5))


def test_model_falls_back_to_sklearn_when_asked_or_needed():
    m = DecomposedForwardModel(2, 1, ModelConfig(tree_builder="sklearn"), np.random.default_rng(0))
    assert not m.uses_exact_builder
    m = DecomposedForwardModel(
        2, 1, ModelConfig(regressor_params={"max_depth": 3}), np.random.default_rng(0)
    )
    assert not m.uses_exact_builder
