"""Incremental refits: a previous tree's subtrees copied where the new rows do not reach them.

A faithful refit adds at most a hundred rows to up to 100,000 and grows every tree again. A node
whose samples are exactly those of its counterpart in the previous tree (none of the new rows
reach it) would grow the same subtree, but for two things sklearn carries from node to node:
its random feature draws (one stream, in depth-first order) and its permutation of the feature
list. Both depend only on the stream's state, the features known to be constant on entry and
which features are constant in each node, so :func:`_reuse` replays them through the cached
subtree without its data, and checks that every node still picks the split it picked (a node
whose best proxy several features reach keeps the first one visited, which the replayed order
decides). The reasoning, and the conditions that keep this exact: ``docs/tree-builder.md``.
"""

from __future__ import annotations

import numba
import numpy as np

from fml.models.cart._common import EPSILON, TREE_LEAF
from fml.models.cart._splitter import _rand_int

CACHE = np.dtype(
    [
        ("const", np.int64),  # bit f: feature f is constant in the node (sklearn's test)
        ("tie", np.int64),  # bit f: feature f reaches the node's best proxy
        ("err", np.float64),  # bound on the node's impurity error in any sample order
        ("key1", np.uint64),  # the node's sample-set key (_set_key)
        ("key2", np.uint64),
        ("t0", np.int64),  # its first entry in the tree's tie lists (when several reach it)
        ("tn", np.int64),  # how many entries (0: one feature alone)
        ("sorted", np.int64),  # bit f: sklearn sorted feature f there (its values not all equal)
        ("unsorted", np.int64),  # bit f: it drew f, all values equal (a sort without effect)
        ("tied", np.int64),  # bit f: two samples may share a value of f (sklearn's sort of f
        # then depends on the order it starts from: _recover)
        ("flag", np.uint8),  # DREW | OK | MODE2
    ]
)
"""What a later refit needs of each node to reuse it (:func:`_reuse`)."""

DREW = 1
"""The node drew features (sklearn called its splitter there)."""
OK = 2
"""Order-free, and every test it made holds in any sample order: reusable."""
MODE2 = 4
"""Its squared sums, too, are exact in any order (the builder's node mode 2)."""


@numba.njit(cache=True, nogil=True, inline="always")
def _row_key(s, salt):
    """A pseudo-random 64-bit key of row ``s`` (splitmix64's finaliser)."""
    z = np.uint64(s) * np.uint64(0x9E3779B97F4A7C15) + salt
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@numba.njit(cache=True, nogil=True)
def _set_key(rows, start, end):
    """The key of the sample set ``rows[start:end]``: two independent 64-bit sums (mod 2**64) of
    its rows' keys, so any order gives it and a parent's is the sum of its children's. Two
    different sets share it with probability about 2**-128."""
    k1 = np.uint64(0)
    k2 = np.uint64(0)
    a = np.uint64(0x243F6A8885A308D3)
    b = np.uint64(0x13198A2E03707344)
    for q in range(start, end):
        k1 += _row_key(rows[q], a)
        k2 += _row_key(rows[q], b)
    return k1, k2


@numba.njit(cache=True, nogil=True)
def _lookup(keys, ids, cache, key1, key2):
    """The previous node whose sample set has the key (``key1``, ``key2``), or -1; ``keys``:
    the ``key1`` of the candidate nodes ``ids``, sorted."""
    i = np.searchsorted(keys, key1)
    while i < keys.shape[0] and keys[i] == key1:
        j = ids[i]
        if cache[j].key2 == key2:
            return j
        i += 1
    return -1


@numba.njit(cache=True, nogil=True)
def _replay_draws(state, features, constant_features, n_known, n_features, const, tie, visit):
    """sklearn's feature draws (``BestSplitter.node_split``) at a node whose constant features
    are the bits of ``const``, without its data: advances ``state`` and permutes ``features`` and
    ``constant_features`` as sklearn does, and writes the features it visits (sorts) to
    ``visit``, in order. Returns the first feature of ``tie`` visited (-1: none), the constants
    known below (the children's ``n_known``) and how many features it visited."""
    f_i = n_features
    n_visited = 0
    n_found = 0
    n_drawn = 0
    n_total = n_known
    first = -1
    while f_i > n_total and (n_visited < n_features or n_visited <= n_found + n_drawn):
        n_visited += 1
        f_j = _rand_int(n_drawn, f_i - n_found, state)
        if f_j < n_known:
            features[n_drawn], features[f_j] = features[f_j], features[n_drawn]
            n_drawn += 1
            continue
        f_j += n_found
        f = features[f_j]
        visit[n_visited - n_drawn - 1] = f
        if (const >> f) & 1:
            features[f_j], features[n_total] = features[n_total], features[f_j]
            n_found += 1
            n_total += 1
            continue
        f_i -= 1
        features[f_i], features[f_j] = features[f_j], features[f_i]
        if first < 0 and (tie >> f) & 1:
            first = f
    for k in range(n_known):
        features[k] = constant_features[k]
    for k in range(n_found):
        constant_features[n_known + k] = features[n_known + k]
    return first, n_total, n_visited - n_drawn


@numba.njit(cache=True, nogil=True, inline="always")
def _improvement_test(w_node, w_total, impurity, imp_err, w_left, imp_left, err_left,
                      w_right, imp_right, err_right):  # fmt: skip
    """The builder's improvement test (sklearn's ``improvement + EPSILON < 0``: a leaf) from a
    node's and its children's impurities and their error bounds; returns (leaf, sure): ``sure``
    when no sample order within the bounds could decide it the other way."""
    improvement = (w_node / w_total) * (
        impurity - (w_right / w_node * imp_right) - (w_left / w_node * imp_left)
    )
    err_imp = (w_node / w_total) * (imp_err + w_right / w_node * err_right
                                    + w_left / w_node * err_left)  # fmt: skip
    if err_imp > 0.0:
        err_imp += (
            4.0 * EPSILON * (w_node / w_total) * (abs(impurity) + abs(imp_right) + abs(imp_left))
        )
    sure = not (err_imp > 0.0 and abs(improvement + EPSILON) <= err_imp)
    return improvement + EPSILON < 0.0, sure


@numba.njit(cache=True, nogil=True)
def _copy_split(o, old_i, old_f, o_cache, o_ties_f, o_ties_t, o_ties_same, state, features,
                constant_features, n_known, n_node, impurity, imp_err, w_total, f_save,
                visit):  # fmt: skip
    """Decide a node from its previous counterpart ``o`` (the same samples) without its data:
    sklearn's draws there replayed, the split checked. Returns (status, feature, threshold,
    missing_go_to_left, swap, n_total, n_visit): status 0 when the node must be grown (the draw
    state ``state``, ``features``, ``constant_features`` then as it was), 1 a leaf, 2 a split
    (``swap``: the previous children change sides); ``n_total`` the constants known below;
    ``visit[:n_visit]`` the features the draws visited, in order.

    With the same samples, the node's candidate splits, value and constant features are the
    previous ones; what may differ is the draw state on entry, which decides which feature wins
    where several reach the best proxy: one that splits the samples as the previous winner
    did takes its place (its threshold), one that splits them mirrored takes it with the
    children swapped, any other means growing the node. The improvement test is rechecked with
    this tree's ``w_total`` and the ``impurity`` (error bound ``imp_err``) the parent passed.
    """
    F = features.shape[0]
    drew = o_cache[o].flag & DREW != 0
    if (n_node < 2 or impurity <= EPSILON) == drew:
        return 0, -1, 0.0, 0, False, n_known, 0
    if not drew:
        return 1, -1, 0.0, 0, False, n_known, 0
    saved = state[0]
    for k in range(F):
        f_save[k] = features[k]
        f_save[F + k] = constant_features[k]
    first, n_total, n_visit = _replay_draws(state, features, constant_features, n_known, F,
                                            o_cache[o].const, o_cache[o].tie, visit)  # fmt: skip
    lo = old_i[0, o]
    if lo == TREE_LEAF:
        return 1, -1, 0.0, 0, False, n_total, n_visit  # a leaf after its draws: all constant
    ro = old_i[1, o]
    f = old_i[2, o]
    threshold = old_f[0, o]
    mgl = old_i[4, o]
    swap = False
    ok = True
    if first != f and not o_cache[o].flag & MODE2:
        # another feature comes first now: the children's sums would be taken in its sorted
        # order, which can round their impurities otherwise (squared sums not exact: mode 1)
        # than the previous winner's order did; the copied impurities would not be this
        # build's. Grow the node. (Found by benchmarks/incremental_check.py at 20k steps on
        # CartPole: a 2-sample child at impurity 2.2204e-16 = EPSILON under the old winner,
        # 2.4980e-16 under the new, a leaf in one build and a split in the other.)
        ok = False
    elif first != f:
        # another feature reaching the best proxy comes first now
        c = o_cache[o].t0
        c_end = c + o_cache[o].tn
        while c < c_end and o_ties_f[c] != first:
            c += 1
        if c == c_end or o_ties_same[c] == 0:
            ok = False  # it splits the samples otherwise
        else:
            f = first
            threshold = o_ties_t[c]
            if o_ties_same[c] == 2:  # mirrored: the children swap sides
                swap = True
                mgl = 1 if old_i[3, ro] > old_i[3, lo] else 0
    if ok:
        leaf, sure = _improvement_test(float(n_node), w_total, impurity, imp_err,
                                       float(old_i[3, lo]), old_f[1, lo], o_cache[lo].err,
                                       float(old_i[3, ro]), old_f[1, ro],
                                       o_cache[ro].err)  # fmt: skip
        ok = sure and not leaf
    if not ok:
        state[0] = saved  # the draw state back as it was
        for k in range(F):
            features[k] = f_save[k]
            constant_features[k] = f_save[F + k]
        return 0, -1, 0.0, 0, False, n_known, 0
    return 2, f, threshold, mgl, swap, n_total, n_visit


@numba.njit(cache=True, nogil=True)
def _copy_ties(t0, tn, o_ties_f, o_ties_t, o_ties_same, swap, ties_f, ties_t, ties_same, n_ties):
    """Append a previous node's tie list (``tn`` entries from ``t0``) to this tree's, at
    ``n_ties[0]``; ``swap``: its children changed sides, so "same split" and "mirrored" swap."""
    t = n_ties[0]
    for c in range(tn):
        ties_f[t + c] = o_ties_f[t0 + c]
        ties_t[t + c] = o_ties_t[t0 + c]
        k = o_ties_same[t0 + c]
        ties_same[t + c] = 3 - k if swap and k != 0 else k
    n_ties[0] = t + tn
