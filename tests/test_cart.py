"""The exact tree builder grows scikit-learn's trees: structure, thresholds and values bit for
bit in every order mode; impurity bit for bit when replayed, within rounding when order-free."""

import numpy as np
import pytest
import sklearn
from sklearn.tree import DecisionTreeRegressor

from fml.experiment.train import prepare, run
from fml.models import DecomposedForwardModel, ModelConfig
from fml.models.cart import ORDERS, SKLEARN_VERSION, SortedInputs, _exactness, _low_bit, build_tree

STRUCTURE = ("children_left", "children_right", "feature", "threshold", "value", "n_node_samples")


def identical(a, b, impurity: str = "exact") -> bool:
    """Same tree; ``impurity`` "exact" (bit for bit) or "close" (order-free rounding)."""
    ta, tb = a.tree_, b.tree_
    if not (
        ta.node_count == tb.node_count
        and ta.max_depth == tb.max_depth
        and all(np.array_equal(getattr(ta, k), getattr(tb, k)) for k in STRUCTURE)
    ):
        return False
    if impurity == "exact":
        return np.array_equal(ta.impurity, tb.impurity)
    # order-free squared sums round differently: relative 1e-6 of the value or of the root's
    scale = max(abs(tb.impurity[0]), 1e-300)
    return bool(np.allclose(ta.impurity, tb.impurity, rtol=1e-6, atol=1e-9 * scale))


def float32_deltas(rng, n):
    """Targets like the decomposed model's: differences of float32 states."""
    s = rng.normal(size=n).astype(np.float32)
    nxt = (s + np.float32(0.05) * rng.normal(size=n).astype(np.float32)).astype(np.float32)
    return s.astype(np.float64) - nxt.astype(np.float64)


def normal_inputs_with_a_binary_column(rng, n):
    """Rows of 3 normal float32 columns and a 0/1 one (ties), and their sorted inputs."""
    X = rng.normal(size=(n, 4)).astype(np.float32)
    X[:, 3] = rng.integers(0, 2, n)
    inputs = SortedInputs()
    inputs.update(X)
    return X, inputs


def test_the_pinned_sklearn_version_is_the_one_installed():
    # The builder replays sklearn's tree-growing rules; a new sklearn may change them. Re-run
    # tests/test_cart.py against the new version, then update SKLEARN_VERSION.
    assert sklearn.__version__ == SKLEARN_VERSION, (
        f"fml.models.cart reproduces scikit-learn {SKLEARN_VERSION}, but {sklearn.__version__} "
        "is installed: check the builder against it before trusting refits"
    )


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_identical_to_sklearn_on_random_data_with_ties(seed, order):
    rng = np.random.default_rng(seed)
    n = 800
    X = rng.normal(size=(n, 6))
    X[:, 0] = np.round(X[:, 0], 1)  # many ties
    X[:, 4] = rng.integers(0, 3, n)  # a discrete column
    X[:, 5] = 1.0  # a constant column
    X[n // 2 :, 1] = X[: n // 2, 1]  # duplicated values
    reward = np.where(rng.random(n) < 0.4, 0.0, 20 * rng.normal(size=n))  # rounds near the root
    for y in (np.sin(X[:, 0]) + X[:, 1] * X[:, 4] + 0.05 * rng.normal(size=n),  # rounds anywhere
              (X[:, 2] > 0).astype(float),  # constant targets in many nodes
              np.round(rng.normal(size=n), 2),
              float32_deltas(rng, n) * (1 + X[:, 4]),  # exact sums: order-free
              reward):  # fmt: skip
        inputs = SortedInputs()
        inputs.update(X)
        for rs in (0, 3, 99):
            a = build_tree(inputs, y, rs, order=order)
            b = DecisionTreeRegressor(random_state=rs).fit(X, y)
            assert identical(a, b, "exact" if order == "replay" else "close")
            np.testing.assert_array_equal(a.predict(X[:50] + 0.01), b.predict(X[:50] + 0.01))
            if order == "replay":
                assert a.fml_replayed_ == a.tree_.node_count


def test_order_free_growth_where_sums_are_exact_and_replay_where_they_round():
    rng = np.random.default_rng(5)
    n = 2000
    X, inputs = normal_inputs_with_a_binary_column(rng, n)
    deltas = float32_deltas(rng, n)
    a = build_tree(inputs, deltas, 1)
    assert a.fml_replayed_ == 0 and a.fml_uncertain_ == 0  # every sum exact
    assert identical(a, DecisionTreeRegressor(random_state=1).fit(X, deltas), "close")
    rounding = rng.normal(size=n)  # 53-bit targets: sums round until nodes are tiny
    b = build_tree(inputs, rounding, 1)
    internal = int((b.tree_.children_left >= 0).sum())
    assert b.fml_replayed_ > 0.8 * internal  # all but the smallest internal nodes
    assert identical(b, DecisionTreeRegressor(random_state=1).fit(X, rounding), "close")
    mixed = np.where(rng.random(n) < 0.5, 0.0, 30 * rng.normal(size=n))  # like a reward
    c = build_tree(inputs, mixed, 1, order="free")
    assert 0 < c.fml_replayed_ < c.tree_.node_count  # replayed near the root, free below
    strict = build_tree(inputs, mixed, 1)  # sklearn's order recovered where rounding decides
    assert strict.fml_uncertain_ == 0
    assert identical(strict, DecisionTreeRegressor(random_state=1).fit(X, mixed), "close")
    with pytest.raises(ValueError, match="order"):
        build_tree(inputs, mixed, 1, order="fast")


def test_exactness_bound_is_tight_and_safe():
    """Signed targets k * 2**-40 whose positive (and negative) part sums to just below 2**13
    (= 2**(53 - 40)): every running sum in any order is exact, though sum|y| is twice the
    limit; a positive part just above it makes some order round, and the check says so."""
    rng = np.random.default_rng(3)
    e = -40
    limit = 2**53  # in units of 2**e
    for target, expect in ((limit - 2**20, True), (limit + 1, False)):
        k = rng.integers(2**40, 2**44, size=400)
        k = k * (limit // k.sum())  # scale the positive part close to the limit
        k[1] |= 1  # one odd multiple: the lowest set bit is 2**e
        k[0] += target - k.sum()  # the positive part sums to target
        ints = np.concatenate([k, -k])  # the negative part mirrors it
        y = np.ldexp(ints.astype(np.float64), e)
        assert np.array_equal(np.ldexp(y, -e).astype(np.int64), ints)  # each target exact
        low = np.empty(len(y), np.int16)
        bits = np.empty(len(y), np.int16)
        for q, v in enumerate(y):
            low[q], bits[q] = _low_bit(v)
        order = np.arange(len(y))
        sums_ok, _ = _exactness(y, low, bits, order, 0, len(y))
        assert sums_ok == expect
        positives_first = np.argsort(-ints, kind="stable")
        run_float = np.cumsum(y[positives_first])
        run_exact = np.cumsum(ints[positives_first])
        rounds = not np.array_equal(np.ldexp(run_float, -e), run_exact.astype(np.float64))
        assert rounds == (not expect)
        for _ in range(20):  # exact in any order when the check passes
            perm = rng.permutation(len(y))
            if expect:
                assert np.array_equal(np.ldexp(np.cumsum(y[perm]), -e), np.cumsum(ints[perm]))


def test_nodes_within_the_sharper_bound_grow_order_free_and_match_sklearn():
    """Targets k * 2**-30 whose positive part sums to ~2**53.3 units at the root: the root's
    sums round; most of its children's (~2**52.3: within 2**53 though sum|y| is not) cannot.
    Only the root and a few nodes below it are replayed (4 here; the old bound, sum|y| below
    2**52, replayed 12), and the tree is sklearn's."""
    rng = np.random.default_rng(8)
    n = 3000
    X, inputs = normal_inputs_with_a_binary_column(rng, n)
    k = rng.integers(-(2**43), 2**43, size=n)
    k = np.round(k * (2**53.3 / k[k > 0].sum())).astype(np.int64)
    assert 2**53 < k[k > 0].sum() < 2**54 and (k % 2 != 0).any()
    y = np.ldexp(k.astype(np.float64), -30)
    est = build_tree(inputs, y, 2)
    assert 1 <= est.fml_replayed_ <= 6
    assert identical(est, DecisionTreeRegressor(random_state=2).fit(X, y), "close")


@pytest.mark.parametrize("task", ["CartPole-v1", "Pendulum-v1", "LunarLander-v3"])
def test_identical_to_sklearn_on_a_real_run(task):
    res = run(prepare("dfm", task, 1200, 0, {"population": 8, "horizon": 4}), keep_agent=True)
    model = res.agent.model
    assert model.uses_exact_builder and model.n_fits > 1
    n = model.fitted_on  # the rows of the last refit
    X, Y = model.X[:n], model.Y[:n]
    for j, est in enumerate(model.estimators):
        ref = DecisionTreeRegressor(random_state=int(model._seeds[j])).fit(X, Y[:, j])
        assert identical(est, ref, "close"), (task, j)
        assert est.fml_uncertain_ == 0  # strict: no test was left to our rounding
        replayed = build_tree(model._sorted, Y[:, j], int(model._seeds[j]), order="replay")
        assert identical(replayed, ref), (task, j)


def test_merged_sorted_inputs_equal_a_fresh_sort():
    rng = np.random.default_rng(0)
    X = np.round(rng.normal(size=(500, 4)), 2)
    X[:, 0] = rng.permutation(500) / 64  # one column without ties
    inc = SortedInputs()
    for n in (100, 250, 500):
        inc.update(X[:n])
    fresh = SortedInputs()
    fresh.update(X)
    # the merges give a stable sort's order (ties by row), as a fresh sort does
    stable = np.argsort(X.astype(np.float32).T, axis=1, kind="stable")
    np.testing.assert_array_equal(inc.order, stable)
    np.testing.assert_array_equal(fresh.order, stable)
    has_ties, inv = inc.shared()
    assert inc.order.dtype == np.int32
    vals = np.take_along_axis(inc.XT, stable, axis=1)
    np.testing.assert_array_equal(has_ties, (vals[:, 1:] == vals[:, :-1]).any(axis=1))
    assert has_ties.tolist() == [False, True, True, True]
    np.testing.assert_array_equal(inv[1:], 1.0 / np.arange(1, 501))
    assert inv.shape == (501,) and inv[0] == 0.0
    y = rng.normal(size=500)
    for order in ORDERS:
        assert identical(build_tree(inc, y, 5, order=order), build_tree(fresh, y, 5, order=order))


def test_model_falls_back_to_sklearn_when_asked_or_needed():
    m = DecomposedForwardModel(2, 1, ModelConfig(tree_builder="sklearn"), np.random.default_rng(0))
    assert not m.uses_exact_builder
    m = DecomposedForwardModel(
        2, 1, ModelConfig(regressor_params={"max_depth": 3}), np.random.default_rng(0)
    )
    assert not m.uses_exact_builder


def test_the_tie_pruned_introsort_equals_sklearns_introsort():
    from fml.models.cart import _sort, _sort_ties

    rng = np.random.default_rng(3)
    for n, levels in [(40, 5), (500, 40), (5000, 4900), (5000, 2), (3000, 3000)]:
        x = rng.integers(0, levels, n).astype(np.float32)  # ties in proportion to n / levels
        start_order = rng.permutation(n).astype(np.int32)
        v1, s1 = x[start_order].copy(), start_order.copy()
        _sort(v1, s1, 0, n)
        sorted_s = np.argsort(x, kind="stable").astype(np.int32)
        xs = x[sorted_s]
        ties = np.concatenate([[0], np.cumsum(xs[1:] == xs[:-1])]).astype(np.int64)
        v2, s2 = x[start_order].copy(), start_order.copy()
        _sort_ties(v2, s2, 0, n, x, sorted_s, ties)
        np.testing.assert_array_equal(s1, s2)
        np.testing.assert_array_equal(v1, v2)


def near_ties(rng, n, X):
    """Targets whose nodes' impurities are rounding noise around sklearn's 2.2e-16 stop limit:
    float32 values a few ulps apart (their squares have 48 bits, so squared sums round)."""
    ulps = rng.integers(0, 4, n).astype(np.float32)
    base = (np.float32(0.1) + np.float32(7.45e-9) * ulps).astype(np.float64)
    other = np.float32(0.3) + np.float32(3e-8) * rng.integers(0, 3, n).astype(np.float32)
    noise = rng.normal(size=n).astype(np.float32).astype(np.float64)
    return (base, np.where(X[:, 2] > 1, base, other.astype(np.float64)),
            np.where(rng.random(n) < 0.3, base, noise))  # fmt: skip


def test_strict_recovers_sklearns_order_where_rounding_decides_a_stop():
    # Inputs with many ties (so nodes' sorts depend on the order they start from) and targets
    # whose stop tests sit within rounding: free decides some differently (and its trees then
    # differ), strict recovers sklearn's order and grows sklearn's trees.
    recovered = free_differs = trees = 0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        n = int(rng.integers(200, 3000))
        X = rng.normal(size=(n, 5)).astype(np.float32)
        X[:, 0] = rng.integers(0, 2, n)
        X[:, 1] = np.round(X[:, 1], 1)
        X[:, 2] = rng.integers(0, 4, n)
        if seed % 2:
            X[:, 3] = np.round(X[:, 3], 2)
        inputs = SortedInputs()
        inputs.update(X)
        for y in near_ties(rng, n, X):
            for rs in (0, 7):
                ref = DecisionTreeRegressor(random_state=rs).fit(X, y)
                a = build_tree(inputs, y, rs)
                assert identical(a, ref, "close"), (seed, rs)
                assert a.fml_uncertain_ == 0
                recovered += a.fml_recovered_
                free = build_tree(inputs, y, rs, order="free")
                free_differs += not identical(free, ref, "close")
                trees += 1
    assert recovered > 100 and free_differs > trees // 10, (recovered, free_differs, trees)


def test_block_pruned_scan_equals_the_full_scan():
    from fml.models.cart import _scan_blocks, _scan_order_free

    rng = np.random.default_rng(4)
    for trial in range(40):
        n = int(rng.integers(2, 3000))
        x = np.round(rng.normal(size=n), int(rng.integers(0, 4))).astype(np.float32)
        y = float32_deltas(rng, n) + (rng.random() < 0.5) * (x > 0)  # exact sums, some signal
        iv = np.argsort(x, kind="stable").astype(np.int32)
        inv = np.zeros(n + 1)
        inv[1:] = 1.0 / np.arange(1, n + 1)
        st = float(np.sum(y))
        full = _scan_order_free(x, y, iv, 0, n, st, float(n), -np.inf, inv)
        for best in (-np.inf, full[0] * (1 - 1e-9), full[0], full[0] * 0.5):  # bests so far
            a = _scan_order_free(x, y, iv, 0, n, st, float(n), best, inv)
            b = _scan_blocks(x, y, iv, 0, n, st, float(n), best, inv, True)
            assert a[:2] == b[:2] and a[3] == b[3], (trial, best)
            assert b[2] or not a[2]  # a skipped block may only make the tie flag "tied"
