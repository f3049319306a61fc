"""The builder: sklearn's depth-first tree growth, node by node, on presorted inputs."""

from __future__ import annotations

import numba
import numpy as np

from fml.models.cart._common import EPSILON, FEATURE_THRESHOLD, TREE_LEAF, TREE_UNDEFINED
from fml.models.cart._criterion import (
    _exactness,
    _low_bit,
    _order_err,
    _quotient_err,
    _tied_upper_bound,
    _update,
)
from fml.models.cart._incremental import DREW, MODE2, OK, _copy_split, _copy_ties, _lookup, _set_key
from fml.models.cart._partition import _partition_final, _split_sorted
from fml.models.cart._recovery import _invalidate, _recover
from fml.models.cart._sorting import _replay
from fml.models.cart._splitter import (
    BLOCK_MIN,
    _next_split,
    _rand_int,
    _scan_blocks,
    _scan_order_free,
)

NODE_STATE = np.dtype(
    [
        ("start", np.int64),  # first position of the node's samples in samples[] / S
        ("split", np.int64),  # its split position (start + samples going left)
        ("parent", np.int64),  # parent node (-1: the root)
        ("n_sorted", np.int64),  # features sklearn sorted there (the row of nseq / ntie)
        ("imp_left", np.float64),  # children's impurities as sklearn computed them (_recover)
        ("imp_right", np.float64),
        ("mode", np.int8),  # 0 replayed, 1 order-free, 2 order-free with exact squared sums
        ("side", np.bool_),  # the node is its parent's left child
        ("entry", np.bool_),  # samples[start:end] holds the node's entry order
        ("part_left", np.bool_),  # ... or its left child's region holds its partitioned order
        ("part_right", np.bool_),  # ... and its right child's
        ("anchored", np.bool_),  # one of its sorted features had no ties (entry order moot)
        ("exact_left", np.bool_),  # imp_left is sklearn's (recovered)
        ("exact_right", np.bool_),  # imp_right is sklearn's
    ]
)
"""One node's state in the builder, as :func:`_recover` needs it to bring back sklearn's
sample order: one record per node instead of parallel arrays."""


@numba.njit(cache=True, nogil=True, inline="always")
def _add_node(node, parent, is_left, impurity, n_node, start, left, right, imp, nsamp, ns):
    """Add node ``node`` under ``parent`` (on the left if ``is_left``): its link, impurity,
    sample count and place in the builder's records; returns it."""
    if parent >= 0:
        if is_left:
            left[parent] = node
        else:
            right[parent] = node
    imp[node] = impurity
    nsamp[node] = n_node
    ns[node].start = start
    ns[node].parent = parent
    ns[node].side = is_left == 1
    return node


@numba.njit(cache=True, nogil=True, inline="always")
def _mark_leaf(node, left, right, feat, thr, mgl):
    """Make ``node`` a leaf, as sklearn marks one."""
    left[node] = TREE_LEAF
    right[node] = TREE_LEAF
    feat[node] = TREE_UNDEFINED
    thr[node] = TREE_UNDEFINED
    mgl[node] = 0


@numba.njit(cache=True, nogil=True, inline="always")
def _push(st_i, st_f, st_e, st_a, st_h, top, start, end, depth, parent, is_left, n_const, f_ord,
          parent_mode, n_new, previous, key1, key2, impurity, err, err_any):  # fmt: skip
    """Push a node onto the builder's stack (the fields its loop pops); returns the new top."""
    st_i[top, 0], st_i[top, 1], st_i[top, 2] = start, end, depth
    st_i[top, 3], st_i[top, 4], st_i[top, 5] = parent, is_left, n_const
    st_i[top, 6], st_i[top, 7] = f_ord, parent_mode
    st_i[top, 8], st_i[top, 9] = n_new, previous
    st_h[top, 0], st_h[top, 1] = key1, key2
    st_f[top] = impurity
    st_e[top] = err
    st_a[top] = err_any
    return top + 1


@numba.njit(cache=True, nogil=True, inline="always")
def _sums(y, order, start, end):
    """criterion.init's sums over ``y[order[start:end]]``, in that order: (sum, sum of squares,
    weight)."""
    s = 0.0
    sq = 0.0
    w = 0.0
    for q in range(start, end):
        yi = y[order[q]]
        s += 1.0 * yi
        sq += (1.0 * yi) * yi
        w += 1.0
    return s, sq, w


@numba.njit(cache=True, nogil=True, inline="always")
def _order_bounds(entry_exact, w_node, w_total, sq_total, impurity, imp_err, w_left, sq_left,
                  w_right, sq_right, imp_left, imp_right, improvement):  # fmt: skip
    """An order-free node's rounding bounds (mode 1: squared sums taken in another order than
    sklearn's; the node's total excepted where its order is sklearn's, ``entry_exact``).

    Returns the bounds on the children's impurities (this refit's order, and any order, as a
    later refit reusing the node needs), whether the children's leaf tests hold in any order,
    and whether a test (improvement, or a child's leaf test) could flip within the bounds here.
    """
    e_tot = 0.0 if entry_exact else _order_err(w_node, sq_total)
    e_l = _order_err(w_left, sq_left)
    e_r = e_tot + e_l
    if e_r > 0.0:
        e_r += EPSILON * abs(sq_right)
    err_left = _quotient_err(e_l, w_left, sq_left, imp_left)
    err_right = _quotient_err(e_r, w_right, sq_right, imp_right)
    err_imp = (w_node / w_total) * (
        imp_err + w_right / w_node * err_right + w_left / w_node * err_left
    )
    if err_imp > 0.0:
        err_imp += (
            4.0 * EPSILON * (w_node / w_total) * (abs(impurity) + abs(imp_right) + abs(imp_left))
        )
    # the same bounds for any sample order (a later refit reusing this node)
    err_left_any = err_left
    e_r = _order_err(w_node, sq_total) + e_l
    if e_r > 0.0:
        e_r += EPSILON * abs(sq_right)
    err_right_any = _quotient_err(e_r, w_right, sq_right, imp_right)
    sure_any = not (
        (w_left >= 2.0 and err_left_any > 0.0 and abs(imp_left - EPSILON) <= err_left_any)
        or (w_right >= 2.0 and err_right_any > 0.0 and abs(imp_right - EPSILON) <= err_right_any)
    )
    unsure = (
        (err_imp > 0.0 and abs(improvement + EPSILON) <= err_imp)
        or (w_left >= 2.0 and err_left > 0.0 and abs(imp_left - EPSILON) <= err_left)
        or (w_right >= 2.0 and err_right > 0.0 and abs(imp_right - EPSILON) <= err_right)
    )
    return err_left, err_right, err_left_any, err_right_any, sure_any, unsure


@numba.njit(cache=True, nogil=True, inline="always")
def _record_ties(XT, S, tie_f, tie_p, n_tie, best_f, start, best_pos, end, key1, key2, ties_f,
                 ties_t, ties_same, t):  # fmt: skip
    """Write a node's tie list from entry ``t`` on: every feature reaching the best proxy, its
    threshold, and whether it splits the samples as the winner ``best_f`` does (1), mirrored
    (2: left and right swapped) or otherwise (0). Where it comes first in a later refit, 1 and 2
    keep the children's subtrees. Returns the next free entry."""
    kw1, kw2 = _set_key(S[best_f], start, best_pos)
    for c in range(n_tie):
        fc = tie_f[c]
        pc = tie_p[c]
        ivc = S[fc]
        ties_f[t] = fc
        ties_t[t] = np.float64(XT[fc, ivc[pc - 1]]) / 2.0 + np.float64(XT[fc, ivc[pc]]) / 2.0
        same = 0
        if pc == best_pos:
            kc1, kc2 = _set_key(ivc, start, pc)
            if kc1 == kw1 and kc2 == kw2:
                same = 1
        elif pc - start == end - best_pos:
            kc1, kc2 = _set_key(ivc, start, pc)
            if kc1 == key1 - kw1 and kc2 == key2 - kw2:
                same = 2
        ties_same[t] = same
        t += 1
    return t


@numba.njit(cache=True, nogil=True, inline="always")
def _children_keys(S, best_f, start, best_pos, end, key1, key2, n_new, n_old):
    """The children's sample-set keys and new-row counts, summed over the smaller child (the
    other's are the node's less it): (left key1, key2, new rows, right key1, key2, new rows)."""
    small_left = best_pos - start <= end - best_pos
    a_, b_ = (start, best_pos) if small_left else (best_pos, end)
    ks1, ks2 = _set_key(S[best_f], a_, b_)
    new_s = 0
    for q in range(a_, b_):
        new_s += S[best_f, q] >= n_old
    ko1, ko2, new_o = key1 - ks1, key2 - ks2, n_new - new_s
    if small_left:
        return ks1, ks2, new_s, ko1, ko2, new_o
    return ko1, ko2, new_o, ks1, ks2, new_s


@numba.njit(cache=True, nogil=True, inline="always")
def _sort_masks(nseq, ntie, node, n_sorted, drew, constant_features, n_known, F):
    """A node's sorts as :data:`CACHE` keeps them: bit masks of the features sklearn sorted there
    (``nseq[node, :n_sorted]``), of those with ties, and of those it never sorted (neither
    sorted nor known constant; nothing where it drew no feature)."""
    c_sorted = np.int64(0)
    c_tied = np.int64(0)
    c_known = np.int64(0)
    if drew:
        for j in range(n_sorted):
            c_sorted |= np.int64(1) << nseq[node, j]
            if ntie[node, j]:
                c_tied |= np.int64(1) << nseq[node, j]
        for k in range(n_known):
            c_known |= np.int64(1) << constant_features[k]
    return c_sorted, c_tied, ((np.int64(1) << F) - 1) & ~c_known & ~c_sorted


@numba.njit(cache=True, nogil=True, inline="always")
def _replayed_sorts(o_cache, o, visit, n_visit, nseq, ntie, node):
    """A reused node's sorts as sklearn makes them in this refit: the features its replayed draws
    visited (``visit[:n_visit]``), each with its tie flag from the previous node ``o``'s cache
    (all-equal features skipped: a sort without effect). Writes ``nseq``/``ntie[node]``;
    returns how many, and whether one had no ties."""
    n_rec = 0
    anchored = False
    for i in range(n_visit):
        f = visit[i]
        if (o_cache[o].sorted >> f) & 1:
            tied = (o_cache[o].tied >> f) & 1 != 0
        elif (o_cache[o].unsorted >> f) & 1:
            continue  # all its values equal: a sort without effect
        else:
            tied = True  # (known constant before: unknown, "tied" is safe)
        nseq[node, n_rec] = f
        ntie[node, n_rec] = tied
        anchored |= not tied
        n_rec += 1
    return n_rec, anchored


@numba.njit(cache=True, nogil=True)
def _build(XT, y, root_sorted, has_ties, inv, seed, mode, left, right, feat, thr, imp,
           nsamp, val, mgl, cache, ties_f, ties_t, ties_same, old_i, old_f, o_cache, o_ties_f,
           o_ties_t, o_ties_same, o_keys, o_ids, n_old, keep):  # fmt: skip
    """Grow one tree; fills the node arrays and ``cache`` (:data:`CACHE`, what a later refit
    needs to reuse the node), returns (node_count, max_depth, n_uncertain, n_replayed,
    n_recovered, n_reused): ``n_replayed`` nodes replayed sklearn's sample order, ``n_reused``
    were copied from the previous tree.

    ``old_i`` ``(5, m)``: the previous tree's left, right, feature, n_node_samples,
    missing_go_to_left; ``old_f`` ``(3, m)`` its threshold, impurity, value; ``o_cache`` its
    :data:`CACHE`, ``o_ties_*`` its tie lists, grown on the first ``n_old`` rows of these inputs
    and targets (``m = 0``: none); ``o_keys`` the sample-set keys of its reusable nodes, sorted,
    ``o_ids`` those nodes. A node none of whose samples is new, whose sample set a previous
    node had (by key, :func:`_set_key`) and whose decisions there hold in any sample order, is
    decided from it without its data (:func:`_copy_split`, which replays sklearn's random draws)
    instead of scanned; its children's counterparts are that node's children. ``keep``: fill
    ``cache`` and the tie lists (else they are left as they are).

    A node is grown *replayed* (sklearn's sample order reproduced, ties included, so every sum
    is taken in sklearn's order) or *order-free*: where every sum of its targets is exact in any
    order (:func:`_exactness`), no order can change a sum, a proxy, a split or a value, so no tie
    is replayed. Order-freedom passes to every descendant (their sums are sub-sums), and a
    replayed node's parent is replayed, so replayed nodes always know sklearn's order.
    Squared sums may still round in order-free nodes: impurities may then differ from sklearn's
    in the last bits. Where a leaf or improvement test falls within that rounding (sklearn's
    summation order could decide either way), sklearn's order at the node is recovered
    (:func:`_recover`; counted in ``n_recovered``) and the node replayed; mode 2 instead decides
    it with our value and counts it in ``n_uncertain``.

    ``mode``: 0 replays every node; 1 grows order-free wherever sums are exact; 2 as 1 without
    recovery (a diagnostic). Node modes: 0 replayed, 1 order-free, 2 order-free with exact
    squared sums (nothing can differ below).
    """
    F, n = XT.shape
    S = root_sorted.copy()  # per-feature sorted sample order (int32), split stably down the tree
    gv = np.empty(n, dtype=np.float32)  # a feature's values in its sorted order (replayed nodes)
    ties = np.empty(n, dtype=np.int64)  # scratch of _replay
    pending = np.empty(F, dtype=np.int64)
    samples = np.arange(n).astype(np.int32)  # sklearn's sample order, replayed (mode 0)
    low = np.empty(n, dtype=np.int16)  # per target: exponent of its lowest set bit
    bits = np.empty(n, dtype=np.int16)  # and its significant bits
    for q in range(n):
        low[q], bits[q] = _low_bit(y[q])
    features = np.arange(F)
    constant_features = np.zeros(F, dtype=np.int64)
    fv = np.empty(n, dtype=np.float32)
    tmp = np.empty(n, dtype=np.int32)
    goes_left = np.zeros(n, dtype=np.uint8)
    skip = np.zeros(F, dtype=np.bool_)
    state = np.empty(1, dtype=np.uint32)
    state[0] = np.uint32(seed)
    # per node, to recover sklearn's order where a test needs it (_recover): NODE_STATE, and
    # the features sorted there with their ties (nseq, ntie; the first n_sorted of each row)
    cap = left.shape[0]
    ns = np.zeros(cap, dtype=NODE_STATE)  # per node: what _recover needs (see NODE_STATE)
    nseq = np.empty((cap, F), dtype=np.int16)
    ntie = np.empty((cap, F), dtype=np.bool_)
    path = np.empty(n + 1, dtype=np.int64)
    stamp = np.zeros(n + 1, dtype=np.int64)  # _recover's marks: stamp[0] the last token used
    RS = np.empty((F, n), dtype=np.int32)  # _recover's sorted orders (allocated untouched)
    free = mode == 2
    n_recovered = 0
    # stack of (start, end, depth, parent, is_left, n_constant, f_ord, parent's node mode,
    # new rows in the node, previous counterpart), impurity and its error bounds, the node's
    # sample-set key
    st_i = np.empty((n + 1, 10), dtype=np.int64)
    st_f = np.empty(n + 1, dtype=np.float64)
    st_e = np.zeros(n + 1, dtype=np.float64)  # mode 1: bound on |impurity - sklearn's impurity|
    st_a = np.zeros(n + 1, dtype=np.float64)  # ... in any sample order (CACHE's err)
    st_h = np.zeros((n + 1, 2), dtype=np.uint64)
    f_save = np.empty(2 * F, dtype=np.int64)
    visit = np.empty(F, dtype=np.int64)  # _copy_split's: the features its draws visited
    tie_f = np.empty(F, dtype=np.int64)  # a node's features reaching its best proxy
    tie_p = np.empty(F, dtype=np.int64)  # ... and their first positions reaching it
    n_ties = np.zeros(1, dtype=np.int64)  # entries written to ties_f / ties_t / ties_same
    n_reused = 0
    r1, r2 = _set_key(samples, 0, n)  # the root (parent -2; its sample order sklearn's, mode -1)
    top = _push(st_i, st_f, st_e, st_a, st_h, 0, 0, n, 0, -2, 0, 0, 0, -1, n - n_old, -1, r1, r2,
                np.inf, 0.0, 0.0)  # fmt: skip
    w_total = float(n)
    node_count = 0
    max_depth = 0
    n_uncertain = 0
    n_replayed = 0
    first = True
    while top > 0:
        top -= 1
        start, end, depth, parent, is_left, n_known = (
            st_i[top, 0],
            st_i[top, 1],
            st_i[top, 2],
            st_i[top, 3],
            st_i[top, 4],
            st_i[top, 5],
        )
        f_ord = st_i[top, 6]  # a feature whose order S[f_ord, start:end] holds the node's samples
        parent_mode = st_i[top, 7]
        impurity = st_f[top]
        imp_err = st_e[top]
        err_any = st_a[top]
        n_new = st_i[top, 8]
        key1 = st_h[top, 0]
        key2 = st_h[top, 1]
        n_node = end - start
        # this node's mode: 0 replayed, 1 order-free (squared sums may round), 2 exact throughout
        # samples[start:end] holds sklearn's order: the root's, or the parent's partition done
        entry_exact = parent < 0 or (ns[parent].part_left if is_left else ns[parent].part_right)
        if parent >= 0 and (
            ns[parent].exact_left if is_left else ns[parent].exact_right
        ):  # recovered (_recover)
            impurity = ns[parent].imp_left if is_left else ns[parent].imp_right
            imp_err = 0.0
        # an incremental refit: a node without new rows whose sample set a previous node had
        # (passed down from a copied parent, or found by its key) is decided from that node,
        # without its data, where sklearn decides it the same (_copy_split)
        o = st_i[top, 9]
        if o < 0 and n_new == 0 and not first and o_keys.shape[0] > 0:
            o = _lookup(o_keys, o_ids, o_cache, key1, key2)
        status = 0
        if o >= 0 and n_node == old_i[3, o] and o_cache[o].flag & OK:
            status, c_f, c_thr, c_mgl, c_swap, c_total, n_visit = _copy_split(
                o,
                old_i,
                old_f,
                o_cache,
                o_ties_f,
                o_ties_t,
                o_ties_same,
                state,
                features,
                constant_features,
                n_known,
                n_node,
                impurity,
                imp_err,
                w_total,
                f_save,
                visit,
            )
        if status > 0:
            node = _add_node(node_count, parent, is_left, impurity, n_node, start, left, right,
                             imp, nsamp, ns)  # fmt: skip
            node_count += 1
            n_reused += 1
            val[node] = old_f[2, o]
            ns[node].split = end
            c_mode = 2 if o_cache[o].flag & MODE2 else 1
            ns[node].mode = c_mode
            ns[node].entry = False
            ns[node].part_left = False
            ns[node].part_right = False
            n_rec, anchored = 0, False
            if c_mode == 1:  # sklearn's sorts here, in the replayed order (for _recover below)
                n_rec, anchored = _replayed_sorts(o_cache, o, visit, n_visit, nseq, ntie, node)
            ns[node].n_sorted = n_rec
            ns[node].anchored = anchored
            ns[node].exact_left = False
            ns[node].exact_right = False
            cache[node] = o_cache[o]
            cache[node].err = err_any
            _copy_ties(o_cache[o].t0, o_cache[o].tn, o_ties_f, o_ties_t, o_ties_same, c_swap,
                       ties_f, ties_t, ties_same, n_ties)  # fmt: skip
            cache[node].t0 = n_ties[0] - o_cache[o].tn
            if depth > max_depth:
                max_depth = depth
            if status == 1:
                _mark_leaf(node, left, right, feat, thr, mgl)
                continue
            o_a = old_i[1, o] if c_swap else old_i[0, o]  # the previous children, new left first
            o_b = old_i[0, o] if c_swap else old_i[1, o]
            best_pos = start + old_i[3, o_a]
            ns[node].split = best_pos
            feat[node] = c_f
            thr[node] = c_thr
            mgl[node] = c_mgl
            for q in range(start, end):
                goes_left[S[c_f, q]] = 1 if q < best_pos else 0
            _split_sorted(S, tmp, goes_left, skip, constant_features, c_total, c_f, start,
                          best_pos, end)  # fmt: skip
            for side in range(2):  # push right, then left (popped first)
                oc = o_b if side == 0 else o_a
                top = _push(st_i, st_f, st_e, st_a, st_h, top, best_pos if side == 0 else start,
                            end if side == 0 else best_pos, depth + 1, node, side, c_total, c_f,
                            c_mode, 0, oc, o_cache[oc].key1, o_cache[oc].key2, old_f[1, oc],
                            o_cache[oc].err, o_cache[oc].err)  # fmt: skip
            continue
        if mode == 0:
            node_mode = 0
        elif parent_mode == 2:
            node_mode = 2
        else:
            sums_ok, sq_ok = _exactness(y, low, bits, S[f_ord] if not entry_exact else samples,
                                        start, end)  # fmt: skip
            node_mode = 2 if sq_ok else 1 if sums_ok else 0
            if parent_mode == 1 and node_mode == 0:
                node_mode = 1  # (sums stay exact below an order-free node)
        if node_mode == 0:
            n_replayed += 1
        # criterion.init: sums in the node's sample order (order-free: any order; sklearn's where
        # it is known, for exact squared sums)
        sum_total, sq_total, w_node = _sums(y, samples if entry_exact else S[f_ord], start, end)
        is_leaf = n_node < 2
        if first:
            impurity = sq_total / w_node - (sum_total / w_node) ** 2
            first = False
        is_leaf = is_leaf or impurity <= EPSILON
        best_pos = end
        best_f = 0
        best_thr = 0.0
        best_mgl = False
        imp_left = np.inf
        imp_right = np.inf
        err_left = 0.0
        err_right = 0.0
        improvement = -np.inf
        n_total = n_known
        replay_now = node_mode == 0
        rewritten = False
        drew = not is_leaf
        tie_mask = np.int64(0)
        n_tie = 0
        const_mask = np.int64(0)
        err_left_any = 0.0
        err_right_any = 0.0
        sure_any = True  # the children's leaf tests hold in any sample order
        if not is_leaf:
            lazy = -1  # feature whose sorted order samples[start:end] should hold, if any
            n_pending = 0  # tied features sorted since then (replayed in order when needed)
            abs_total = 0.0
            if node_mode == 0:
                for q in range(start, end):
                    abs_total += abs(y[samples[q]])
            best_proxy = -np.inf
            n_rec = 0  # the sorts recorded (order-free nodes)
            f_i = F
            n_visited = 0
            n_found = 0
            n_drawn = 0
            while f_i > n_total and (n_visited < F or n_visited <= n_found + n_drawn):
                n_visited += 1
                f_j = _rand_int(n_drawn, f_i - n_found, state)
                if f_j < n_known:
                    features[n_drawn], features[f_j] = features[f_j], features[n_drawn]
                    n_drawn += 1
                    continue
                f_j += n_found
                f = features[f_j]
                # sort samples[start:end] by feature f, as sklearn would
                Xf = XT[f]
                iv = S[f]  # the sorted order: Xf[iv[q]], y[iv[q]] at position q
                tied = False
                if node_mode == 0:
                    if has_ties[f]:
                        for q in range(start + 1, end):
                            if Xf[iv[q]] == Xf[iv[q - 1]]:
                                tied = True
                                break
                    if tied:
                        # sklearn's sort of tied values depends on the order it starts from:
                        # defer the replay until the exact order is needed (below, or after the
                        # loop); an all-equal sort changes nothing
                        if Xf[iv[end - 1]] != Xf[iv[start]]:
                            pending[n_pending] = f
                            n_pending += 1
                    else:  # distinct values: the sorted order is unique (kept lazily)
                        lazy = f
                        n_pending = 0
                    if Xf[iv[end - 1]] != Xf[iv[start]]:  # record the sort, for _recover
                        nseq[node_count, n_rec] = f
                        ntie[node_count, n_rec] = tied
                        n_rec += 1
                if Xf[iv[end - 1]] <= Xf[iv[start]] + FEATURE_THRESHOLD:
                    if node_mode == 1 and Xf[iv[end - 1]] != Xf[iv[start]]:
                        # sklearn sorted it (no effect when all values are equal): record it
                        if has_ties[f]:
                            for q in range(start + 1, end):
                                if Xf[iv[q]] == Xf[iv[q - 1]]:
                                    tied = True
                                    break
                        nseq[node_count, n_rec] = f
                        ntie[node_count, n_rec] = tied
                        n_rec += 1
                    features[f_j], features[n_total] = features[n_total], features[f_j]
                    n_found += 1
                    n_total += 1
                    continue
                f_i -= 1
                features[f_i], features[f_j] = features[f_j], features[f_i]
                if node_mode == 0:
                    for q in range(start, end):
                        gv[q] = Xf[iv[q]]
                    vals = gv
                if tied and node_mode == 0:
                    # Bound this feature's proxies from sums in our (stable) tie order: if even
                    # the bound cannot beat the best, the exact sums cannot either.
                    upper = _tied_upper_bound(gv, y, iv, start, end, sum_total, w_node, abs_total)
                    if not (upper > best_proxy):
                        continue
                    # replay sklearn's sorts since the last unique order, this one last
                    _replay(XT, S, samples, fv, lazy, pending, n_pending, start, end, ties)
                    lazy = -1
                    n_pending = 0
                    vals = fv
                    iv = samples
                if node_mode != 0:
                    if n_node >= BLOCK_MIN:
                        proxy, p, tied, p_eq = _scan_blocks(Xf, y, iv, start, end, sum_total,
                                                            w_node, best_proxy, inv,
                                                            has_ties[f])  # fmt: skip
                    else:
                        proxy, p, tied, p_eq = _scan_order_free(Xf, y, iv, start, end, sum_total,
                                                                w_node, best_proxy, inv)  # fmt: skip
                    # the features reaching the best proxy, and where (sklearn keeps the first)
                    if p < end:
                        tie_mask = np.int64(1) << f
                        tie_f[0] = f
                        tie_p[0] = p
                        n_tie = 1
                    elif p_eq < end:
                        tie_mask |= np.int64(1) << f
                        tie_f[n_tie] = f
                        tie_p[n_tie] = p_eq
                        n_tie += 1
                    if node_mode == 1:  # record the sort, for _recover
                        nseq[node_count, n_rec] = f
                        ntie[node_count, n_rec] = tied
                        n_rec += 1
                    if p < end:
                        best_proxy = proxy
                        best_pos = p
                        best_f = f
                        best_thr = np.float64(Xf[iv[p - 1]]) / 2.0 + np.float64(Xf[iv[p]]) / 2.0
                        best_mgl = (p - start) > (end - p)
                    continue
                # criterion.reset, then scan the split positions
                sum_left = 0.0
                w_left = 0.0
                pos = start
                p = start
                while p < end:
                    p = _next_split(vals, p, end)
                    p_prev = p - 1
                    if p == end:
                        continue
                    sum_left, w_left = _update(y, iv, pos, p, end, sum_left, w_left, sum_total,
                                               w_node)  # fmt: skip
                    w_right = w_node - w_left
                    sum_right = sum_total - sum_left
                    pos = p
                    proxy = sum_left * sum_left / w_left + sum_right * sum_right / w_right
                    if proxy > best_proxy:
                        best_proxy = proxy
                        best_pos = p
                        best_f = f
                        best_thr = np.float64(vals[p_prev]) / 2.0 + np.float64(vals[p]) / 2.0
                        best_mgl = (p - start) > (end - p)
            ns[node_count].n_sorted = n_rec
            if node_mode == 1:
                # what sklearn's sorts left here: a unique order (the last feature without
                # ties), then the tied features sorted since (replayed where needed)
                lazy = -1
                n_pending = 0
                for j in range(n_rec):
                    if ntie[node_count, j]:
                        pending[n_pending] = nseq[node_count, j]
                        n_pending += 1
                    else:
                        lazy = nseq[node_count, j]
                        n_pending = 0
            replay_now = node_mode == 0
            if best_pos < end and node_mode != 0:
                # sums are exact in any order: take the children's from the best feature's order
                sum_left = 0.0
                w_left = 0.0
                sq_left = 0.0
                for q in range(start, best_pos):
                    yi = y[S[best_f, q]]
                    sum_left += 1.0 * yi
                    sq_left += 1.0 * yi * yi
                    w_left += 1.0
                w_right = w_node - w_left
                sum_right = sum_total - sum_left
                sq_right = sq_total - sq_left
                imp_left = sq_left / w_left - (sum_left / w_left) ** 2
                imp_right = sq_right / w_right - (sum_right / w_right) ** 2
                improvement = (w_node / w_total) * (
                    impurity - (w_right / w_node * imp_right) - (w_left / w_node * imp_left)
                )
                if node_mode == 1:
                    # Our squared sums run in another order than sklearn's: where the rounding
                    # could flip the improvement test or a child's leaf test, replay sklearn's
                    # order here if it is known, else count the test.
                    bounds = _order_bounds(entry_exact, w_node, w_total, sq_total, impurity,
                                           imp_err, w_left, sq_left, w_right, sq_right, imp_left,
                                           imp_right, improvement)  # fmt: skip
                    err_left, err_right, err_left_any, err_right_any, sure_any, unsure = bounds
                    if unsure:
                        if entry_exact and imp_err == 0.0:
                            replay_now = True
                        elif free:
                            n_uncertain += 1
                        else:
                            # recover sklearn's order here (and its impurity), then replay
                            _recover(XT, y, S, samples, fv, parent, not is_left, path, ns,
                                     nsamp, nseq, ntie, feat, thr, root_sorted, stamp, RS,
                                     ties)  # fmt: skip
                            impurity = ns[parent].imp_left if is_left else ns[parent].imp_right
                            _, sq_total, _ = _sums(y, samples, start, end)  # sklearn's order
                            entry_exact = True
                            n_recovered += 1
                            replay_now = True
            if replay_now:
                # the order the last sorts left
                _replay(XT, S, samples, fv, lazy, pending, n_pending, start, end, ties)
                rewritten = True
                err_left = 0.0
                err_right = 0.0
            lazy = -1
            n_pending = 0
            if replay_now and best_pos < end:
                _partition_final(XT, samples, best_f, best_thr, start, end)
                # reset + update(best_pos) on the partitioned order, children impurity
                sum_left, w_left = _update(y, samples, start, best_pos, end, 0.0, 0.0, sum_total,
                                           w_node)  # fmt: skip
                w_right = w_node - w_left
                sum_right = sum_total - sum_left
                sq_left = 0.0
                for q in range(start, best_pos):
                    yi = y[samples[q]]
                    sq_left += 1.0 * yi * yi
                sq_right = sq_total - sq_left
                imp_left = sq_left / w_left - (sum_left / w_left) ** 2
                imp_right = sq_right / w_right - (sum_right / w_right) ** 2
                improvement = (w_node / w_total) * (
                    impurity - (w_right / w_node * imp_right) - (w_left / w_node * imp_left)
                )
            for k in range(n_total):
                const_mask |= np.int64(1) << features[k]
            # constant-feature bookkeeping
            for k in range(n_known):
                features[k] = constant_features[k]
            for k in range(n_found):
                constant_features[n_known + k] = features[n_known + k]
            is_leaf = best_pos >= end or improvement + EPSILON < 0.0
        # add the node
        node = _add_node(node_count, parent, is_left, impurity, n_node, start, left, right, imp,
                         nsamp, ns)  # fmt: skip
        node_count += 1
        ns[node].split = best_pos
        ns[node].mode = node_mode
        ns[node].exact_left = False
        ns[node].exact_right = False
        ns[node].anchored = False
        for j in range(ns[node].n_sorted):
            ns[node].anchored |= not ntie[node, j]
        if rewritten:  # samples[start:end] now holds the children's orders
            ns[node].entry = False
            ns[node].part_left = True
            ns[node].part_right = True
            if mode != 0 and parent >= 0:
                _invalidate(parent, is_left == 1, ns)
        else:
            ns[node].entry = entry_exact
            ns[node].part_left = False
            ns[node].part_right = False
        val[node] = sum_total / w_node
        if keep:  # what a later refit needs to reuse the node
            cache[node].const = const_mask
            cache[node].tie = tie_mask
            cache[node].t0 = n_ties[0]
            cache[node].tn = 0
            if n_tie > 1 and best_pos < end and not is_leaf:  # the features reaching the best
                n_ties[0] = _record_ties(XT, S, tie_f, tie_p, n_tie, best_f, start, best_pos, end,
                                         key1, key2, ties_f, ties_t, ties_same, n_ties[0])  # fmt: skip
                cache[node].tn = n_tie
            cache[node].err = err_any
            c_sorted, c_tied, c_unsorted = _sort_masks(nseq, ntie, node, ns[node].n_sorted, drew,
                                                       constant_features, n_known, F)  # fmt: skip
            cache[node].sorted = c_sorted
            cache[node].tied = c_tied
            cache[node].unsorted = c_unsorted
            cache[node].key1 = key1
            cache[node].key2 = key2
            # reusable by a later refit: order-free, decided without sklearn's order, and (a split or
            # a leaf before or without any split) its tests hold in any sample order
            reusable = node_mode != 0 and not replay_now and sure_any
            if drew and is_leaf and n_total < F:
                reusable = False  # a leaf by its improvement test (which depends on n)
            cache[node].flag = (
                (DREW if drew else 0) | (OK if reusable else 0) | (MODE2 if node_mode == 2 else 0)
            )
        if depth > max_depth:
            max_depth = depth
        if is_leaf:
            _mark_leaf(node, left, right, feat, thr, mgl)
            continue
        feat[node] = best_f
        thr[node] = best_thr
        mgl[node] = 1 if best_mgl else 0
        # split every feature's sorted order stably into the two children
        if replay_now:
            for q in range(start, end):
                goes_left[samples[q]] = 1 if q < best_pos else 0
        else:
            for q in range(start, end):
                goes_left[S[best_f, q]] = 1 if q < best_pos else 0
        _split_sorted(S, tmp, goes_left, skip, constant_features, n_total, best_f, start,
                      best_pos, end)  # fmt: skip
        # the children's sample-set keys and new rows, summed over the smaller one
        kl1 = kl2 = kr1 = kr2 = np.uint64(0)
        new_l = new_r = 1
        if keep or n_old > 0:
            kl1, kl2, new_l, kr1, kr2, new_r = _children_keys(S, best_f, start, best_pos, end,
                                                              key1, key2, n_new, n_old)  # fmt: skip
        # push right, then left (popped first)
        c_mode = 0 if replay_now else node_mode
        top = _push(st_i, st_f, st_e, st_a, st_h, top, best_pos, end, depth + 1, node, 0, n_total,
                    best_f, c_mode, new_r, -1, kr1, kr2, imp_right, err_right, err_right_any)  # fmt: skip
        top = _push(st_i, st_f, st_e, st_a, st_h, top, start, best_pos, depth + 1, node, 1, n_total,
                    best_f, c_mode, new_l, -1, kl1, kl2, imp_left, err_left, err_left_any)  # fmt: skip
    return node_count, max_depth, n_uncertain, n_replayed, n_recovered, n_reused, n_ties[0]
