"""Incremental refits (``cart.grow_tree(previous=...)``): the same trees as full builds."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from sklearn.tree import DecisionTreeRegressor

from fml.experiment.train import prepare, run
from fml.models import DecomposedForwardModel
from fml.models.cart import SortedInputs, _scan_blocks, _scan_order_free, grow_tree

FIELDS = ("left", "right", "feature", "threshold", "n_node_samples", "value", "missing_go_to_left")


def same_tree(a, b) -> bool:
    """Structure, thresholds, counts, values (what sklearn's trees are held to; impurity may
    differ in its last bits, as between the strict builder and sklearn)."""
    if a.node_count != b.node_count or a.max_depth != b.max_depth:
        return False
    if not all(np.array_equal(getattr(a, k), getattr(b, k)) for k in FIELDS):
        return False
    scale = max(abs(b.impurity[0]), 1e-300)
    return bool(np.allclose(a.impurity, b.impurity, rtol=1e-6, atol=1e-9 * scale))


@pytest.mark.parametrize(
    "task", ["CartPole-v1", "Pendulum-v1", "fml/AcrobotHeight-v1", "LunarLander-v3", "Swimmer-v5"]
)
def test_every_refit_of_a_real_run_equals_a_full_build(task, monkeypatch):
    """A short faithful run: at every refit, each tree grown from the previous one equals the
    tree grown in full (and, at the last, sklearn's); reuse happens."""
    checked = {"refits": 0, "reused": 0, "nodes": 0}
    fit = DecomposedForwardModel.fit

    def checking_fit(self):
        fit(self)
        if not self.uses_exact_builder:
            return
        Y = self.Y
        for j, tree in enumerate(self._fitted):
            full = grow_tree(self._sorted, Y[:, j], int(self._seeds[j]))
            assert same_tree(tree, full), (task, self.n, j)
            checked["reused"] += tree.reused
            checked["nodes"] += tree.node_count
        checked["refits"] += 1

    monkeypatch.setattr(DecomposedForwardModel, "fit", checking_fit)
    overrides = {"population": 8, "horizon": 4, "incremental_refit": True}
    res = run(prepare("dfm", task, 1000, 0, overrides), keep_agent=True)
    model = res.agent.model
    assert checked["refits"] >= 8
    assert checked["reused"] > 0.3 * checked["nodes"], checked  # most of each tree is reused
    X, Y = model.X[: model.fitted_on], model.Y[: model.fitted_on]
    for j, est in enumerate(model.estimators):
        ref = DecisionTreeRegressor(random_state=int(model._seeds[j])).fit(X, Y[:, j])
        np.testing.assert_array_equal(est.tree_.feature, ref.tree_.feature)
        np.testing.assert_array_equal(est.tree_.threshold, ref.tree_.threshold)
        np.testing.assert_array_equal(est.tree_.value, ref.tree_.value)


def trajectory_data(rng, n):
    """Rows along smooth trajectories (features monotone over stretches, as a run's are: many
    features then reach a node's best proxy at once, split the same or mirrored) with targets
    of few distinct float32 values."""
    t = np.cumsum(rng.random(n)) / 20
    X = np.stack(
        [np.sin(t), -np.sin(t), np.cos(t), t % 1.0, -(t % 1.0), np.round(rng.random(n))], 1
    )
    y = np.round(4 * np.sin(3 * t)).astype(np.float32).astype(np.float64) / 8
    return X.astype(np.float32).astype(np.float64), y


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_refits_equal_full_builds_where_features_tie(seed):
    rng = np.random.default_rng(seed)
    X, y = trajectory_data(rng, 3000)
    prev = None
    reused = 0
    for n in range(600, 3001, 120):
        inputs = SortedInputs()
        inputs.update(X[:n])
        full = grow_tree(inputs, y[:n], seed)
        inc = grow_tree(inputs, y[:n], seed, previous=prev, reusable=True)
        assert same_tree(inc, full), n
        ref = DecisionTreeRegressor(random_state=seed).fit(X[:n], y[:n])
        np.testing.assert_array_equal(inc.threshold, ref.tree_.threshold)
        np.testing.assert_array_equal(inc.feature, ref.tree_.feature)
        assert inc.ties is not None and inc.ties[0].shape[0] > 0  # ties are there
        reused += inc.reused
        prev = inc
    assert reused > 0


def test_a_previous_tree_on_other_rows_is_refused_and_pickles_drop_the_cache():
    rng = np.random.default_rng(3)
    X, y = trajectory_data(rng, 400)
    small = SortedInputs()
    small.update(X[:200, :3])
    inputs = SortedInputs()
    inputs.update(X[:100])
    prev = grow_tree(inputs, y[:100], 0, reusable=True)
    with pytest.raises(ValueError, match="previous was grown on"):
        grow_tree(small, y[:200], 0, previous=prev)
    back = pickle.loads(pickle.dumps(prev))
    assert back.cache is None and back.ties is None and prev.cache is not None
    np.testing.assert_array_equal(back.threshold, prev.threshold)


def test_scans_report_the_first_position_equalling_the_best():
    """The tie position the incremental refit records: the first split position whose proxy
    equals the best so far exactly (none where a position beats it), by both scans."""
    rng = np.random.default_rng(5)
    for trial in range(30):
        n = int(rng.integers(4, 400))
        x = np.round(rng.normal(size=n), 1).astype(np.float32)
        y = np.round(rng.normal(size=n)) / 4  # exact sums: proxies repeat exactly
        iv = np.argsort(x, kind="stable").astype(np.int32)
        inv = np.zeros(n + 1)
        inv[1:] = 1.0 / np.arange(1, n + 1)
        st = float(y.sum())
        # every split position's proxy, as sklearn computes it
        ys = y[iv]
        xs = x[iv]
        pos = [q for q in range(1, n) if xs[q] > xs[q - 1] + np.float32(1e-7)]
        if not pos:
            continue
        left = np.cumsum(ys)
        proxies = [left[q - 1] ** 2 / q + (st - left[q - 1]) ** 2 / (n - q) for q in pos]
        top = max(proxies)
        first_eq = pos[proxies.index(top)]
        for scan in (_scan_order_free, lambda *a: _scan_blocks(*a, True)):
            best, p, _, p_eq = scan(x, y, iv, 0, n, st, float(n), top, inv)
            assert p == n and p_eq == first_eq, (trial, p, p_eq, first_eq)
            best, p, _, p_eq = scan(x, y, iv, 0, n, st, float(n), -np.inf, inv)
            assert p == first_eq and p_eq == n


def test_incremental_refits_give_the_same_episodes_and_are_off_by_default():
    spec = prepare("dfm", "CartPole-v1", 700, 3, {"population": 8, "horizon": 4})
    base = run(spec, keep_agent=True)
    assert not base.agent.model.config.incremental_refit
    assert all(t.cache is None for t in base.agent.model._fitted)  # nothing kept for reuse
    spec_inc = prepare("dfm", "CartPole-v1", 700, 3,
                       {"population": 8, "horizon": 4, "incremental_refit": True})  # fmt: skip
    inc = run(spec_inc, keep_agent=True)
    assert spec_inc.run_id == spec.run_id  # an implementation choice: the same run
    assert inc.episodes["return"].tolist() == base.episodes["return"].tolist()
    assert sum(t.reused for t in inc.agent.model._fitted) > 0


def test_a_tie_switch_does_not_copy_children_impurities_rounded_in_another_order():
    """Regression (benchmarks/incremental_check.py, 20k steps on CartPole): a reused 10-sample
    node whose tie went to another feature passed on its children's impurities as the previous
    winner's order had rounded them; a 2-sample child sat at 2.2204e-16 = EPSILON (a leaf) where
    the new winner's order gives 2.4980e-16 (a split). The refit at 13,255 rows of that run,
    from its trees at 13,155 (shipped: its rows and target 1)."""
    from pathlib import Path

    case = np.load(Path(__file__).parent / "fixtures" / "incremental-tie-switch.npz")
    X, y, seed, n_prev = case["X"], case["y"], int(case["seed"]), int(case["n_prev"])
    si = SortedInputs()
    si.update(X[:n_prev])
    prev = grow_tree(si, y[:n_prev], seed, reusable=True)
    si.update(X)
    inc = grow_tree(si, y, seed, previous=prev, reusable=True)
    assert inc.reused > 0.5 * inc.node_count
    assert same_tree(inc, grow_tree(si, y, seed))
    ref = DecisionTreeRegressor(random_state=seed).fit(X, y).tree_
    np.testing.assert_array_equal(inc.feature, ref.feature)
    np.testing.assert_array_equal(inc.threshold, ref.threshold)
