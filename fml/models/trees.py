"""Compiled inference for tree models: every tree of a model packed into flat arrays, and a fused
rollout of a whole population over a whole horizon in one numba call.

Exactness: scikit-learn casts inputs to float32 and walks a tree with ``x[f] <= threshold`` (the
threshold a float64), taking ``value`` at the leaf; a forest sums its trees' predictions in order,
then divides by their number. The kernels here do exactly that, so their predictions equal
``predict``'s bit for bit (tested against sklearn).

Packed layout (:class:`PackedTrees`): nodes of all trees concatenated; ``tree_start[k]`` is the
first node of tree ``k`` (``tree_start[-1]`` the total); target ``j`` (a state dimension, the
reward, or the termination classifier's P(terminal)) averages trees
``target_start[j] .. target_start[j + 1] - 1``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from sklearn.ensemble import ExtraTreesRegressor, RandomForestRegressor
from sklearn.tree import DecisionTreeClassifier, DecisionTreeRegressor


@dataclass(frozen=True)
class PackedTrees:
    """Flat arrays of the trees of several targets (see the module docstring)."""

    left: np.ndarray  # (n_nodes,) int64, -1 at leaves
    right: np.ndarray  # (n_nodes,) int64
    feature: np.ndarray  # (n_nodes,) int64
    threshold: np.ndarray  # (n_nodes,) float64
    value: np.ndarray  # (n_nodes,) float64: leaf prediction
    tree_start: np.ndarray  # (n_trees + 1,) int64
    target_start: np.ndarray  # (n_targets + 1,) int64

    @property
    def n_targets(self) -> int:
        return int(self.target_start.size - 1)


def tree_list(estimator) -> list | None:
    """The fitted sklearn trees behind ``estimator``, or None if it is not a tree model."""
    if isinstance(estimator, DecisionTreeRegressor | DecisionTreeClassifier):
        return [estimator]
    if isinstance(estimator, RandomForestRegressor | ExtraTreesRegressor):
        return list(estimator.estimators_)
    return None


def is_packable(estimator) -> bool:
    """True for single-output tree regressors/forests and binary tree classifiers."""
    trees = tree_list(estimator)
    if trees is None:
        return False
    if isinstance(estimator, DecisionTreeClassifier):
        return estimator.n_outputs_ == 1 and len(estimator.classes_) <= 2
    return all(t.n_outputs_ == 1 for t in trees)


def _leaf_values(tree) -> np.ndarray:
    """Per-node prediction: the regression value, or P(class 1) for a binary classifier."""
    value = tree.tree_.value  # (n_nodes, n_outputs, max_n_classes)
    if isinstance(tree, DecisionTreeClassifier):
        if len(tree.classes_) == 1:
            # one class seen so far: always that class (P(True) = 1 if it is True)
            return np.full(value.shape[0], 1.0 if bool(tree.classes_[0]) else 0.0)
        counts = value[:, 0, :]
        return counts[:, 1] / counts.sum(axis=1)
    return value[:, 0, 0].astype(np.float64)


def pack(estimators: list) -> PackedTrees:
    """Pack fitted tree estimators (one per target) into :class:`PackedTrees`."""
    lefts, rights, feats, thrs, vals = [], [], [], [], []
    tree_start = [0]
    target_start = [0]
    for est in estimators:
        trees = tree_list(est)
        if trees is None or not is_packable(est):
            raise TypeError(f"cannot pack {type(est).__name__}")
        for t in trees:
            tr = t.tree_
            lefts.append(tr.children_left.astype(np.int64))
            rights.append(tr.children_right.astype(np.int64))
            feats.append(tr.feature.astype(np.int64))
            thrs.append(tr.threshold.astype(np.float64))
            vals.append(_leaf_values(t))
            tree_start.append(tree_start[-1] + tr.node_count)
        target_start.append(target_start[-1] + len(trees))
    return PackedTrees(
        left=np.concatenate(lefts),
        right=np.concatenate(rights),
        feature=np.concatenate(feats),
        threshold=np.concatenate(thrs),
        value=np.concatenate(vals),
        tree_start=np.asarray(tree_start, dtype=np.int64),
        target_start=np.asarray(target_start, dtype=np.int64),
    )


@numba.njit(cache=True, inline="always")
def _tree_value(x32, left, right, feature, threshold, value, root):
    node = root
    while left[node] != -1:
        # sklearn compares the float32 input against the float64 threshold
        if np.float64(x32[feature[node]]) <= threshold[node]:
            node = root + left[node]
        else:
            node = root + right[node]
    return value[node]


@numba.njit(cache=True)
def _target_value(x32, j, left, right, feature, threshold, value, tree_start, target_start):
    t0 = target_start[j]
    t1 = target_start[j + 1]
    acc = 0.0
    for k in range(t0, t1):
        acc += _tree_value(x32, left, right, feature, threshold, value, tree_start[k])
    if t1 - t0 == 1:
        return acc
    return acc / (t1 - t0)


@numba.njit(cache=True)
def _predict(X, left, right, feature, threshold, value, tree_start, target_start, out):
    n = X.shape[0]
    n_targets = target_start.shape[0] - 1
    x32 = np.empty(X.shape[1], dtype=np.float32)
    for i in range(n):
        for f in range(X.shape[1]):
            x32[f] = X[i, f]
        for j in range(n_targets):
            out[i, j] = _target_value(
                x32, j, left, right, feature, threshold, value, tree_start, target_start
            )


def predict(packed: PackedTrees, X: np.ndarray) -> np.ndarray:
    """Predictions ``(n, n_targets)`` of every packed target for inputs ``X (n, n_features)``."""
    X = np.ascontiguousarray(X, dtype=np.float64)
    out = np.empty((X.shape[0], packed.n_targets), dtype=np.float64)
    _predict(
        X,
        packed.left,
        packed.right,
        packed.feature,
        packed.threshold,
        packed.value,
        packed.tree_start,
        packed.target_start,
        out,
    )
    return out


@numba.njit(cache=True)
def _rollout(
    obs_hist,  # (pop, m, D) float64
    act_hist,  # (pop, m - 1, A) float64
    plans,  # (pop, H, A) float64
    left,
    right,
    feature,
    threshold,
    value,
    tree_start,
    target_start,
    absolute,  # bool: targets are next states, not changes
    reward_target,  # index of the reward target
    term_target,  # index of the termination target, or -1
    states,  # out (pop, H, D)
    rewards,  # out (pop, H)
    terminated,  # out (pop, H) bool
):
    pop, m, D = obs_hist.shape
    H = plans.shape[1]
    A = plans.shape[2]
    n_feat = m * D + m * A
    x32 = np.empty(n_feat, dtype=np.float32)
    o = np.empty((m, D), dtype=np.float64)
    a = np.empty((m, A), dtype=np.float64)
    for p in range(pop):
        for i in range(m):
            for d in range(D):
                o[i, d] = obs_hist[p, i, d]
        for i in range(m - 1):
            for k in range(A):
                a[i, k] = act_hist[p, i, k]
        done = False
        for h in range(H):
            if done:
                for d in range(D):
                    states[p, h, d] = o[m - 1, d]
                rewards[p, h] = 0.0
                terminated[p, h] = True
                continue
            for k in range(A):
                a[m - 1, k] = plans[p, h, k]
            # features: the m states (oldest first), then the m actions (oldest first)
            f = 0
            for i in range(m):
                for d in range(D):
                    x32[f] = o[i, d]
                    f += 1
            for i in range(m):
                for k in range(A):
                    x32[f] = a[i, k]
                    f += 1
            r = _target_value(
                x32,
                reward_target,
                left,
                right,
                feature,
                threshold,
                value,
                tree_start,
                target_start,
            )
            term = False
            if term_target >= 0:
                term = (
                    _target_value(
                        x32,
                        term_target,
                        left,
                        right,
                        feature,
                        threshold,
                        value,
                        tree_start,
                        target_start,
                    )
                    > 0.5
                )
            # shift the window, then write the predicted next state at its end
            for i in range(m - 1):
                for d in range(D):
                    o[i, d] = o[i + 1, d]
            for i in range(m - 1):
                for k in range(A):
                    a[i, k] = a[i + 1, k]
            for d in range(D):
                y = _target_value(
                    x32, d, left, right, feature, threshold, value, tree_start, target_start
                )
                if absolute:
                    o[m - 1, d] = y
                else:
                    # the shift left o[m - 1] holding the current state
                    o[m - 1, d] = o[m - 1, d] + y
                states[p, h, d] = o[m - 1, d]
            rewards[p, h] = r
            terminated[p, h] = term
            if term:
                done = True


def rollout(
    packed: PackedTrees,
    obs_hist: np.ndarray,
    act_hist: np.ndarray,
    plans: np.ndarray,
    absolute: bool,
    reward_target: int,
    term_target: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fused rollout: ``states (pop, H, D)``, ``rewards (pop, H)``, ``terminated (pop, H)``."""
    pop, H, _ = plans.shape
    D = obs_hist.shape[2]
    states = np.empty((pop, H, D), dtype=np.float64)
    rewards = np.empty((pop, H), dtype=np.float64)
    term = np.zeros((pop, H), dtype=np.bool_)
    _rollout(
        np.ascontiguousarray(obs_hist, dtype=np.float64),
        np.ascontiguousarray(act_hist, dtype=np.float64),
        np.ascontiguousarray(plans, dtype=np.float64),
        packed.left,
        packed.right,
        packed.feature,
        packed.threshold,
        packed.value,
        packed.tree_start,
        packed.target_start,
        bool(absolute),
        int(reward_target),
        int(term_target),
        states,
        rewards,
        term,
    )
    return states, rewards, term
