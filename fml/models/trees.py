"""Compiled inference for tree models: every tree of a model packed into flat arrays, and a fused
rollout of a whole population over a whole horizon in one numba call.

Exactness: scikit-learn casts inputs to float32 and walks a tree with ``x[f] <= threshold`` (the
threshold a float64), taking ``value`` at the leaf; a forest sums its trees' predictions in order,
then divides by their number. The kernels here do exactly that, so their predictions equal
``predict``'s bit for bit (tested against sklearn).

Packed layout (:class:`PackedTrees`): nodes of all trees concatenated; ``tree_start[k]`` is the
first node of tree ``k`` (``tree_start[-1]`` the total); target ``j`` (a state dimension, the
reward, or the termination classifier's P(terminal)) averages trees
``target_start[j] .. target_start[j + 1] - 1``. Within a tree the nodes are in breadth-first
order with siblings side by side (see :data:`NODE`): the levels every walk passes through sit
together at the front, a few cache lines, instead of spread over the whole tree.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from sklearn.ensemble import ExtraTreesRegressor, RandomForestRegressor
from sklearn.tree import DecisionTreeClassifier, DecisionTreeRegressor

from fml.models.cart import GrownTree

NODE = np.dtype([("threshold", np.float32), ("link", np.int32)])
"""A node as the kernels read it: 8 bytes, one load. A tree's nodes are numbered breadth-first
(the root is 0) with the two children of a node side by side, left first: ``link`` holds the
left child's index (within its tree) times 128 plus the feature, and the next node is
``link >> 7`` plus 1 if the input goes right (``x > threshold``), 0 if it goes left: arithmetic,
no branch. ``threshold`` is the largest float32 not above sklearn's float64 threshold, so for a
float32 input ``x <= threshold`` here exactly when ``float64(x) <= threshold`` there. A leaf has
threshold +inf and links to itself: every input stays."""
FEATURE_BITS = 7
"""Bits of ``link`` that hold the feature (at most 127 features; 2**24 nodes per tree)."""


@dataclass(frozen=True)
class PackedTrees:
    """Flat arrays of the trees of several targets (see the module docstring).

    Leaves are self-loops (see :data:`NODE`), so a walk of ``depth[k]`` levels from the root of
    tree ``k`` ends at the right leaf without a branch on "is this a leaf": the kernels walk a
    block of inputs (:data:`LANES`, :data:`SERIAL_LANES`) through a tree at once, branch-free,
    which lets the CPU overlap their memory loads. ``benchmarks/rollout_speed.py`` measures this
    layout and walk against the kernel they replaced (preorder layout, a branch per step).
    """

    nodes: np.ndarray  # (n_nodes,) NODE records, each tree breadth-first, siblings paired
    value: np.ndarray  # (n_nodes,) float64: leaf prediction (same order)
    tree_start: np.ndarray  # (n_trees + 1,) int64
    depth: np.ndarray  # (n_trees,) int64
    target_start: np.ndarray  # (n_targets + 1,) int64

    @property
    def n_targets(self) -> int:
        return int(self.target_start.size - 1)

    @property
    def n_nodes(self) -> int:
        return int(self.nodes.size)


def tree_list(estimator) -> list | None:
    """The fitted sklearn trees behind ``estimator``, or None if it is not a tree model."""
    if isinstance(estimator, DecisionTreeRegressor | DecisionTreeClassifier):
        return [estimator]
    if isinstance(estimator, RandomForestRegressor | ExtraTreesRegressor):
        return list(estimator.estimators_)
    return None


def digest(fitted) -> str | None:
    """SHA-256 of a fitted tree model's node arrays (every field its trees hold), or None if it
    is not one: an exact-builder :class:`~fml.models.cart.GrownTree`, or an sklearn tree,
    forest or extra trees (:func:`tree_list`). Two models with one digest predict alike; a
    checkpoint keeps the digest of a model it leaves out, to check the one grown again."""
    h = hashlib.sha256()
    arrays: list[tuple[Any, ...]]
    if isinstance(fitted, GrownTree):
        arrays = [(fitted.left, fitted.right, fitted.feature, fitted.threshold, fitted.impurity,
                   fitted.n_node_samples, fitted.value, fitted.missing_go_to_left)]  # fmt: skip
    else:
        members = tree_list(fitted)
        if members is None:
            return None
        arrays = [(t.children_left, t.children_right, t.feature, t.threshold, t.impurity,
                   t.n_node_samples, t.weighted_n_node_samples, t.value, t.missing_go_to_left)
                  for t in (m.tree_ for m in members)]  # fmt: skip
    for group in arrays:
        for a in group:
            h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def is_packable(estimator) -> bool:
    """True for single-output tree regressors/forests, binary tree classifiers and the exact
    builder's :class:`~fml.models.cart.GrownTree`."""
    if isinstance(estimator, GrownTree):
        return estimator.n_features < 1 << FEATURE_BITS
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


@numba.njit(cache=True)
def _fill(left, right, feat, thr, val, nodes, value):
    """One tree's nodes (sklearn's arrays, any numbering with the root at 0) into the packed
    arrays in the breadth-first sibling-pair order of :data:`NODE`. Returns False if the tree
    does not fit :data:`NODE` (too many nodes)."""
    n = left.shape[0]
    if n >= 1 << (31 - FEATURE_BITS):
        return False
    new = np.empty(n, dtype=np.int64)  # packed index of each sklearn node
    order = np.empty(n, dtype=np.int64)  # sklearn node at each packed index
    new[0] = 0
    order[0] = 0
    head = 0
    tail = 1
    while head < tail:
        i = order[head]
        head += 1
        if left[i] != -1:
            new[left[i]] = tail
            new[right[i]] = tail + 1
            order[tail] = left[i]
            order[tail + 1] = right[i]
            tail += 2
    for k in range(n):
        i = order[k]
        value[k] = val[i]
        if left[i] == -1:
            nodes[k].threshold = np.inf
            nodes[k].link = k << FEATURE_BITS
        else:
            t = np.float32(thr[i])
            if np.float64(t) > thr[i]:  # rounded up: step down to the float32 below
                t = np.nextafter(t, np.float32(-np.inf))
            nodes[k].threshold = t
            nodes[k].link = (new[left[i]] << FEATURE_BITS) | feat[i]
    return True


def pack(estimators: list) -> PackedTrees:
    """Pack fitted tree estimators (one per target) into :class:`PackedTrees`.

    An entry may also be a :class:`fml.models.cart.GrownTree` (the exact builder's arrays,
    packed without building a sklearn estimator)."""
    # per target: its trees as (left, right, feature, threshold, leaf value, depth)
    per_target = []
    for est in estimators:
        if isinstance(est, GrownTree):
            if est.n_features >= 1 << FEATURE_BITS:
                raise TypeError(f"cannot pack trees over {est.n_features} features")
            per_target.append([(est.left, est.right, est.feature, est.threshold, est.value,
                                est.max_depth)])  # fmt: skip
            continue
        trees = tree_list(est)
        if trees is None or not is_packable(est):
            raise TypeError(f"cannot pack {type(est).__name__}")
        if trees[0].n_features_in_ >= 1 << FEATURE_BITS:
            raise TypeError(f"cannot pack trees over {trees[0].n_features_in_} features")
        per_target.append([(t.tree_.children_left, t.tree_.children_right, t.tree_.feature,
                            t.tree_.threshold, _leaf_values(t), t.tree_.max_depth)
                           for t in trees])  # fmt: skip
    total = sum(len(tr[0]) for trees in per_target for tr in trees)
    value = np.empty(total, dtype=np.float64)
    nodes = np.empty(total, dtype=NODE)
    tree_start, target_start, depths = [0], [0], []
    for trees in per_target:
        for left, right, feat, thr, val, depth in trees:
            a, b = tree_start[-1], tree_start[-1] + len(left)
            if not _fill(left, right, feat, thr, val, nodes[a:b], value[a:b]):
                raise TypeError(f"cannot pack a tree of {len(left)} nodes")
            depths.append(int(depth))
            tree_start.append(b)
        target_start.append(target_start[-1] + len(trees))
    return PackedTrees(
        nodes=nodes,
        value=value,
        tree_start=np.asarray(tree_start, dtype=np.int64),
        depth=np.asarray(depths, dtype=np.int64),
        target_start=np.asarray(target_start, dtype=np.int64),
    )


LANES = 16
"""Inputs walked through a tree together by the kernels (a block of plans of the threaded
rollout, and of batch prediction)."""
SERIAL_LANES = 128
"""Plans walked through a tree together by the single-threaded rollout: a planner's whole
population at once (100 plans: one block), so each tree's upper levels are loaded once for all
of them. Each plan's walk is its own, so the results do not depend on the width; measured
against 16 on 5-member ensembles at 20k rows, 1.2-1.5x faster (``benchmarks/rollout_speed.py``,
``--lanes 16``)."""
_U = numba.uint64
_FEATURE_MASK = (1 << FEATURE_BITS) - 1


@numba.njit(cache=True, inline="always")
def _walk(xT, nb, root, levels, nodes, node):
    """Walk the first ``nb`` columns of ``xT (n_features, lanes)`` from the root of the tree at
    ``root`` down ``levels`` levels (its depth); ``node[b]`` ends at lane ``b``'s leaf.

    Each step is arithmetic (see :data:`NODE`): a conditional ``right if x > t else left``
    compiles to a branch that the data decides, mispredicted about half the time. Indices are
    unsigned, so numba emits no negative-index wraparound."""
    for b in range(nb):
        node[b] = 0  # (index within the tree)
    for _ in range(levels):
        moved = 0
        for b in range(nb):
            nd = node[b]
            rec = nodes[_U(root + nd)]
            link = np.int64(rec.link)
            # sklearn: left when float32(x) <= threshold (in float64; see NODE)
            go = np.int64(xT[_U(link & _FEATURE_MASK), _U(b)] > rec.threshold)
            nxt = (link >> FEATURE_BITS) + go
            moved |= nxt ^ nd
            node[b] = nxt
        if moved == 0:  # every lane sits at a leaf
            break


@numba.njit(cache=True)
def _block_target(xT, nb, j, nodes, value, tree_start, depth, target_start, node, out):
    """Target ``j`` for the first ``nb`` columns of ``xT (n_features, lanes)`` into ``out``: the
    mean of its trees' predictions, summed in order, as sklearn's forests take it."""
    t0 = target_start[j]
    t1 = target_start[j + 1]
    for b in range(nb):
        out[b] = 0.0
    for k in range(t0, t1):
        root = tree_start[k]
        _walk(xT, nb, root, depth[k], nodes, node)
        for b in range(nb):
            out[b] += value[_U(root + node[b])]
    if t1 - t0 > 1:
        for b in range(nb):
            out[b] /= t1 - t0


@numba.njit(cache=True)
def _block_target_spread(xT, nb, j, nodes, value, tree_start, depth, target_start, node, out,
                         spread):  # fmt: skip
    """:func:`_block_target` (the same ``out``, bit for bit), and in ``spread`` the standard
    deviation of the trees' predictions around it (0 for a single tree): the ensemble's
    disagreement on target ``j``."""
    t0 = target_start[j]
    t1 = target_start[j + 1]
    for b in range(nb):
        out[b] = 0.0
        spread[b] = 0.0
    for k in range(t0, t1):
        root = tree_start[k]
        _walk(xT, nb, root, depth[k], nodes, node)
        for b in range(nb):
            v = value[_U(root + node[b])]
            out[b] += v
            spread[b] += v * v
    m = t1 - t0
    if m > 1:
        for b in range(nb):
            out[b] /= m
            spread[b] = np.sqrt(max(spread[b] / m - out[b] * out[b], 0.0))
    else:
        for b in range(nb):
            spread[b] = 0.0


@numba.njit(cache=True)
def _block_target_member(xT, nb, j, nodes, value, tree_start, depth, target_start, member, roots,
                         node, out):  # fmt: skip
    """Target ``j`` for the first ``nb`` columns of ``xT`` as one member predicts it: lane ``b``
    walks only tree ``member[b] % K`` of the target's ``K`` trees (trajectory sampling: each plan
    follows one member; a single tree serves every member)."""
    t0 = target_start[j]
    m = target_start[j + 1] - t0
    levels = 0
    for b in range(nb):
        k = t0 + member[b] % m
        roots[b] = tree_start[k]
        node[b] = 0
        if depth[k] > levels:
            levels = depth[k]
    for _ in range(levels):
        moved = 0
        for b in range(nb):
            nd = node[b]
            rec = nodes[_U(roots[b] + nd)]
            link = np.int64(rec.link)
            go = np.int64(xT[_U(link & _FEATURE_MASK), _U(b)] > rec.threshold)
            nxt = (link >> FEATURE_BITS) + go
            moved |= nxt ^ nd
            node[b] = nxt
        if moved == 0:
            break
    for b in range(nb):
        out[b] = value[_U(roots[b] + node[b])]


@numba.njit(cache=True, inline="always")
def _block_target_either(xT, nb, j, nodes, value, tree_start, depth, target_start, sampled, member,
                         roots, node, out):  # fmt: skip
    """Target ``j`` for the first ``nb`` columns of ``xT``: as each lane's member predicts it if
    ``sampled`` (:func:`_block_target_member`), else as the mean of the target's trees."""
    if sampled:
        _block_target_member(xT, nb, j, nodes, value, tree_start, depth, target_start, member,
                             roots, node, out)  # fmt: skip
    else:
        _block_target(xT, nb, j, nodes, value, tree_start, depth, target_start, node, out)


@numba.njit(cache=True)
def _predict(X, nodes, value, tree_start, depth, target_start, out):
    n, n_feat = X.shape
    n_targets = target_start.shape[0] - 1
    x32 = np.empty((n_feat, LANES), dtype=np.float32)
    node = np.empty(LANES, dtype=np.int64)
    col = np.empty(LANES, dtype=np.float64)
    for i0 in range(0, n, LANES):
        nb = min(LANES, n - i0)
        for b in range(nb):
            for f in range(n_feat):
                x32[f, b] = X[i0 + b, f]
        for j in range(n_targets):
            _block_target(x32, nb, j, nodes, value, tree_start, depth, target_start, node, col)  # fmt: skip
            for b in range(nb):
                out[i0 + b, j] = col[b]


def _arrays(p: PackedTrees) -> tuple:
    return (p.nodes, p.value, p.tree_start, p.depth, p.target_start)


def predict(packed: PackedTrees, X: np.ndarray) -> np.ndarray:
    """Predictions ``(n, n_targets)`` of every packed target for inputs ``X (n, n_features)``."""
    X = np.ascontiguousarray(X, dtype=np.float64)
    out = np.empty((X.shape[0], packed.n_targets), dtype=np.float64)
    _predict(X, *_arrays(packed), out)
    return out


@numba.njit(cache=True)
def _rollout_block(
    p0,  # first plan of the block
    obs_hist,  # (pop, m, D) float64
    act_hist,  # (pop, m - 1, A) float64
    plans,  # (pop, H, A) float64
    nodes,
    value,
    tree_start,
    depth,
    target_start,
    absolute,  # bool: targets are next states, not changes
    reward_target,  # index of the reward target
    term_target,  # index of the termination target, or -1
    states,  # out (pop, H, D)
    rewards,  # out (pop, H)
    terminated,  # out (pop, H) bool
    scale,  # (D,) float64: per-dimension scale of the disagreement
    spread,  # out (pop, H) float64: the disagreement, if want_spread
    want_spread,  # bool
    members,  # (pop,) int64: each plan's member, if sampled
    sampled,  # bool: each plan follows its member (else the members' mean)
    lanes,  # plans of the block (from p0), walked through each tree together
    reward_after,  # bool: the reward from the inputs and the step's predicted change of state
):
    pop, m, D = obs_hist.shape
    H = plans.shape[1]
    A = plans.shape[2]
    n_feat = m * D + m * A
    # inputs of the block, transposed (then the step's predicted change, for the reward)
    x32 = np.zeros((n_feat + (D if reward_after else 0), lanes), dtype=np.float32)
    node = np.empty(lanes, dtype=np.int64)
    col = np.empty(lanes, dtype=np.float64)
    rew = np.empty(lanes, dtype=np.float64)
    term = np.zeros(lanes, dtype=np.bool_)
    o = np.empty((lanes, m, D), dtype=np.float64)
    a = np.empty((lanes, m, A), dtype=np.float64)
    done = np.zeros(lanes, dtype=np.bool_)
    sd = np.empty(lanes, dtype=np.float64)
    dis = np.zeros(lanes, dtype=np.float64)
    memb = np.zeros(lanes, dtype=np.int64)
    roots = np.zeros(lanes, dtype=np.int64)
    nb = min(lanes, pop - p0)
    for b in range(nb):
        done[b] = False
        if sampled:
            memb[b] = members[p0 + b]
        for i in range(m):
            for d in range(D):
                o[b, i, d] = obs_hist[p0 + b, i, d]
        for i in range(m - 1):
            for k in range(A):
                a[b, i, k] = act_hist[p0 + b, i, k]
    for h in range(H):
        # features: the m states (oldest first), then the m actions (oldest first)
        for b in range(nb):
            for k in range(A):
                a[b, m - 1, k] = plans[p0 + b, h, k]
            f = 0
            for i in range(m):
                for d in range(D):
                    x32[f, b] = o[b, i, d]
                    f += 1
            for i in range(m):
                for k in range(A):
                    x32[f, b] = a[b, i, k]
                    f += 1
        if not reward_after:  # else after the state's targets, below
            _block_target_either(x32, nb, reward_target, nodes, value, tree_start, depth,
                                 target_start, sampled, memb, roots, node, rew)  # fmt: skip
        if term_target >= 0:
            _block_target_either(x32, nb, term_target, nodes, value, tree_start, depth,
                                 target_start, sampled, memb, roots, node, col)  # fmt: skip
            for b in range(nb):
                term[b] = col[b] > 0.5
        # slide each live lane's window; o[b, m - 1] keeps the current state for now
        for b in range(nb):
            if not done[b]:
                for i in range(m - 1):
                    for d in range(D):
                        o[b, i, d] = o[b, i + 1, d]
                    for k in range(A):
                        a[b, i, k] = a[b, i + 1, k]
        for b in range(nb):
            dis[b] = 0.0
        for d in range(D):
            if want_spread:  # the members' spread, in units of the dimension's scale
                _block_target_spread(x32, nb, d, nodes, value, tree_start, depth, target_start,
                                     node, col, sd)  # fmt: skip
                for b in range(nb):
                    dis[b] += sd[b] / scale[d]
            if sampled or not want_spread:  # (else col holds the members' mean already)
                _block_target_either(x32, nb, d, nodes, value, tree_start, depth, target_start,
                                     sampled, memb, roots, node, col)  # fmt: skip
            if reward_after:  # the change of dimension d this step (o holds the state before)
                for b in range(nb):
                    x32[n_feat + d, b] = col[b] - o[b, m - 1, d] if absolute else col[b]
            for b in range(nb):
                if not done[b]:
                    if absolute:
                        o[b, m - 1, d] = col[b]
                    else:
                        o[b, m - 1, d] = o[b, m - 1, d] + col[b]
                states[p0 + b, h, d] = o[b, m - 1, d]
        if reward_after:
            _block_target_either(x32, nb, reward_target, nodes, value, tree_start, depth,
                                 target_start, sampled, memb, roots, node, rew)  # fmt: skip
        for b in range(nb):
            if want_spread:  # mean over the dimensions; none once the plan has ended
                spread[p0 + b, h] = 0.0 if done[b] else dis[b] / D
            if done[b]:  # absorbing: the terminal state stays, no reward
                rewards[p0 + b, h] = 0.0
                terminated[p0 + b, h] = True
            else:
                rewards[p0 + b, h] = rew[b]
                terminated[p0 + b, h] = term[b]
                if term_target >= 0 and term[b]:
                    done[b] = True


@numba.njit(cache=True)
def _rollout_serial(obs_hist, act_hist, plans, nodes, value, tree_start,
                    depth, target_start, absolute, reward_target, term_target, states, rewards,
                    terminated, scale, spread, want_spread, members, sampled,
                    lanes, reward_after):  # fmt: skip
    for p0 in range(0, plans.shape[0], lanes):
        _rollout_block(p0, obs_hist, act_hist, plans, nodes, value,
                       tree_start, depth, target_start, absolute, reward_target, term_target,
                       states, rewards, terminated, scale, spread, want_spread, members,
                       sampled, lanes, reward_after)  # fmt: skip


@numba.njit(cache=True, parallel=True)
def _rollout_parallel(obs_hist, act_hist, plans, nodes, value, tree_start,
                      depth, target_start, absolute, reward_target, term_target, states, rewards,
                      terminated, scale, spread, want_spread, members, sampled,
                      lanes, reward_after):  # fmt: skip
    n_blocks = (plans.shape[0] + lanes - 1) // lanes
    for blk in numba.prange(n_blocks):
        _rollout_block(blk * lanes, obs_hist, act_hist, plans, nodes,
                       value, tree_start, depth, target_start, absolute, reward_target,
                       term_target, states, rewards, terminated, scale, spread,
                       want_spread, members, sampled, lanes, reward_after)  # fmt: skip


def rollout(
    packed: PackedTrees,
    obs_hist: np.ndarray,
    act_hist: np.ndarray,
    plans: np.ndarray,
    absolute: bool,
    reward_target: int,
    term_target: int,
    threads: int = 1,
    scale: np.ndarray | None = None,
    members: np.ndarray | None = None,
    lanes: int | None = None,
    reward_after: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Fused rollout: ``states (pop, H, D)``, ``rewards (pop, H)``, ``terminated (pop, H)``,
    and with ``scale (D,)`` the ensemble's disagreement ``(pop, H)`` (else ``None``).

    The disagreement at a step is the mean over state dimensions ``d`` of the standard deviation
    of the members' predictions for ``d`` (the trees of its target, around their mean), divided
    by ``scale[d]``; 0 after a predicted end, and 0 for single trees. It is measured where the
    rollout goes (the members' mean), so it grows along the horizon as the inputs leave the data.
    Asking for it changes no state, reward or termination.

    ``members (pop,)`` (non-negative ints): trajectory sampling: plan ``p`` is predicted by
    member ``members[p] % K`` of each target's ``K`` trees alone (its states, rewards and ends;
    PETS's TS-infinity with one particle per plan), at the cost of one tree per target instead
    of ``K``; ``None``: the members' mean. The disagreement, if asked for, is still measured
    over all members, at the sampled states.

    ``threads > 1`` spreads blocks of plans over that many threads (0: numba's default, all
    cores); each plan's arithmetic is the same either way, so results are identical.
    ``reward_after``: the reward target's trees read, after the inputs, the step's change of
    state as just predicted (their feature ``n_features + d`` is dimension ``d``'s change;
    :attr:`fml.models.decomposed.ModelConfig.reward_from`), so they are walked after the
    state's targets.

    ``lanes``: plans per block, walked through each tree together (default
    :data:`SERIAL_LANES` on one thread, :data:`LANES` per block on several); it changes only
    the speed, never a result.
    """
    pop, H, _ = plans.shape
    D = obs_hist.shape[2]
    states = np.empty((pop, H, D), dtype=np.float64)
    rewards = np.empty((pop, H), dtype=np.float64)
    term = np.zeros((pop, H), dtype=np.bool_)
    want = scale is not None
    if want:
        scale = np.ascontiguousarray(scale, dtype=np.float64)
        if scale.shape != (D,) or not np.all(scale > 0):
            raise ValueError(f"scale must be ({D},) and positive, got {scale!r}")
    else:
        scale = np.ones(D)
    spread = np.zeros((pop, H) if want else (0, 0), dtype=np.float64)
    sampled = members is not None
    if sampled:
        members = np.ascontiguousarray(members, dtype=np.int64)
        if members.shape != (pop,) or (members < 0).any():
            raise ValueError(f"members must be ({pop},) non-negative ints, got {members!r}")
    else:
        members = np.zeros(0, dtype=np.int64)
    if lanes is None:
        lanes = SERIAL_LANES if threads == 1 else LANES
    if lanes < 1:
        raise ValueError(f"lanes must be >= 1, got {lanes}")
    if threads == 1:
        kernel = _rollout_serial
    else:
        kernel = _rollout_parallel
        most = numba.config.NUMBA_NUM_THREADS  # the cores this process may use
        numba.set_num_threads(min(threads, most) if threads > 0 else most)
    kernel(
        np.ascontiguousarray(obs_hist, dtype=np.float64),
        np.ascontiguousarray(act_hist, dtype=np.float64),
        np.ascontiguousarray(plans, dtype=np.float64),
        *_arrays(packed),
        bool(absolute),
        int(reward_target),
        int(term_target),
        states,
        rewards,
        term,
        scale,
        spread,
        want,
        members,
        sampled,
        int(lanes),
        bool(reward_after),
    )
    return states, rewards, term, (spread if want else None)
