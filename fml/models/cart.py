"""An exact, faster builder of scikit-learn's ``DecisionTreeRegressor()`` for the decomposed model.

The trees are the ones scikit-learn builds with default settings (CART, squared error, best split
over all features, fully grown, ``min_samples_leaf=1``) and the same ``random_state``: the same
structure, thresholds, sample counts and leaf values, bit for bit (tested against sklearn; the
rules followed are those of the pinned version, :data:`SKLEARN_VERSION`). The builder replays
sklearn's algorithm step by step — its xorshift feature draws and Fisher-Yates feature order with
constant-feature bookkeeping, its scan of split positions with the 1e-7 feature threshold, its
incremental left/right sums, its in-place partition of the sample order, its leaf rules.

What makes it faster is what this workload has and sklearn cannot assume:

- every target of the decomposed model shares one input matrix, so each feature is sorted once
  per refit (:class:`SortedInputs`), and as data only grows, the sorted orders of a refit are the
  previous ones merged with the new rows;
- down the tree, each feature's sorted order is split stably into the children: no node sorts;
- the targets are differences of float32 states (and integer rewards), so in most nodes every
  sum of targets is exact whatever the order of its terms (:func:`_exactness`). sklearn's sample
  order — which depends on how its introsort permuted tied values, and which the builder would
  otherwise have to replay node by node — then cannot change a single sum, proxy, split or
  value: such nodes grow *order-free*. Only nodes whose sums can round (continuous float64
  rewards, mostly near the root) replay sklearn's sorts of tied features;
- where the rounding of squared sums (which order-free nodes take in their own order) could
  decide a stop test, sklearn's order is recovered locally (:func:`_recover`) instead;
- large nodes skip blocks of split positions that a bound shows cannot win
  (:func:`_scan_blocks`), and the best feature's sorted order is never split;
- :func:`grow_tree` returns the node arrays (:class:`GrownTree`), which the model packs for its
  kernels as they are; :func:`build_tree` wraps them as a sklearn estimator.

What can differ from sklearn, and the knob that removes it, is in :func:`grow_tree`.
Inputs must be finite (no missing values); the model falls back to sklearn otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from sklearn.tree import DecisionTreeRegressor
from sklearn.tree._tree import NODE_DTYPE, Tree

SKLEARN_VERSION = "1.9.1"
"""The scikit-learn release whose tree-building rules this module reproduces."""

FEATURE_THRESHOLD = np.float32(1e-7)
EPSILON = np.finfo(np.float64).eps
RAND_R_MAX = 2147483647
TREE_LEAF = -1
TREE_UNDEFINED = -2


# -- sklearn's sorting (sklearn/utils/_sorting.pyx, three-way variant), replayed ----------------
@numba.njit(cache=True, inline="always")
def _swap(v, s, i, j):
    v[i], v[j] = v[j], v[i]
    s[i], s[j] = s[j], s[i]


@numba.njit(cache=True)
def _median3(v, lo, n):
    a = v[lo]
    b = v[lo + n // 2]
    c = v[lo + n - 1]
    if a < b:
        if b < c:
            return b
        elif a < c:
            return c
        return a
    elif b < c:
        if a < c:
            return a
        return c
    return b


@numba.njit(cache=True)
def _insertion_sort(v, s, lo, n):
    for i in range(1, n):
        tv = v[lo + i]
        ts = s[lo + i]
        j = i
        while j > 0 and v[lo + j - 1] > tv:
            v[lo + j] = v[lo + j - 1]
            s[lo + j] = s[lo + j - 1]
            j -= 1
        v[lo + j] = tv
        s[lo + j] = ts


@numba.njit(cache=True)
def _sift_down(v, s, lo, start, end):
    root = start
    while True:
        child = root * 2 + 1
        maxind = root
        if child < end and v[lo + maxind] < v[lo + child]:
            maxind = child
        if child + 1 < end and v[lo + maxind] < v[lo + child + 1]:
            maxind = child + 1
        if maxind == root:
            break
        _swap(v, s, lo + root, lo + maxind)
        root = maxind


@numba.njit(cache=True)
def _heapsort(v, s, lo, n):
    start = (n - 2) // 2
    end = n
    while True:
        _sift_down(v, s, lo, start, end)
        if start == 0:
            break
        start -= 1
    end = n - 1
    while end > 0:
        _swap(v, s, lo, lo + end)
        _sift_down(v, s, lo, 0, end)
        end -= 1


@numba.njit(cache=True, inline="always")
def _partition3(v, s, lo, n):
    """sklearn's three-way partition of v[lo:lo+n] around its median of three (carrying ``s``):
    returns (left, r) with v < pivot in [0, left), == pivot in [left, r), > pivot in [r, n)."""
    pivot = _median3(v, lo, n)
    i = 0
    left = 0
    r = n
    while i < r:
        if v[lo + i] < pivot:
            _swap(v, s, lo + i, lo + left)
            i += 1
            left += 1
        elif v[lo + i] > pivot:
            r -= 1
            _swap(v, s, lo + i, lo + r)
        else:
            i += 1
    return left, r


@numba.njit(cache=True)
def _introsort(v, s, lo, n, maxd):
    while n > 15:
        if maxd <= 0:
            _heapsort(v, s, lo, n)
            return
        maxd -= 1
        left, r = _partition3(v, s, lo, n)
        _introsort(v, s, lo, left, maxd)
        lo += r
        n -= r
    _insertion_sort(v, s, lo, n)


@numba.njit(cache=True)
def _sort(v, s, lo, n):
    if n == 0:
        return
    maxd = 2 * int(np.log2(n))
    _introsort(v, s, lo, n, maxd)


@numba.njit(cache=True, inline="always")
def _rand_int(low, high, state):
    # sklearn's our_rand_r (xorshift on uint32), then modulo
    x = state[0]
    if x == 0:
        x = np.uint32(1)
    x ^= np.uint32(x << np.uint32(13))
    x ^= np.uint32(x >> np.uint32(17))
    x ^= np.uint32(x << np.uint32(5))
    state[0] = x
    r = np.int64(x % np.uint32(2147483648))
    return low + r % (high - low)


# -- the builder --------------------------------------------------------------------------------
@numba.njit(cache=True, nogil=True, inline="always")
def _next_split(vals, p, end):
    """sklearn's next_p: the next split position after ``p``, skipping values within 1e-7
    (float32) of their predecessor; ``end`` when there is none."""
    p += 1
    while p < end and vals[p] <= vals[p - 1] + FEATURE_THRESHOLD:
        p += 1
    return p


@numba.njit(cache=True, nogil=True)
def _sort_ties(v, s, lo0, n0, x, sorted_s, ties):
    """sklearn's introsort of ``v[lo0:lo0+n0]`` (carrying ``s``), partitioning only where ties are.

    The result equals :func:`_sort`'s. A sub-array the partitions leave holds exactly the values
    between two pivots, so it occupies the same positions as in any sorted order; if it has no two
    equal values its sorted arrangement is unique, and it is copied from ``sorted_s`` (the same
    samples in a sorted order; ``x[i]`` is sample i's value) instead of being sorted. ``ties[q]`` counts the positions
    ``lo0 < q' <= q`` whose value equals the one before, in sorted order.
    """
    if n0 == 0:
        return
    maxd0 = 2 * int(np.log2(n0))
    stk = np.empty((128, 3), dtype=np.int64)
    stk[0, 0], stk[0, 1], stk[0, 2] = lo0, n0, maxd0
    top = 1
    while top > 0:
        top -= 1
        lo, n, maxd = stk[top, 0], stk[top, 1], stk[top, 2]
        while n > 1:
            if ties[lo + n - 1] == ties[lo]:  # no two equal values here: the order is unique
                for q in range(lo, lo + n):
                    s[q] = sorted_s[q]
                    v[q] = x[sorted_s[q]]
                break
            if n <= 15:
                _insertion_sort(v, s, lo, n)
                break
            if maxd <= 0:
                _heapsort(v, s, lo, n)
                break
            maxd -= 1
            left, r = _partition3(v, s, lo, n)
            stk[top, 0], stk[top, 1], stk[top, 2] = lo, left, maxd
            top += 1
            lo += r
            n -= r


@numba.njit(cache=True, nogil=True)
def _replay(XT, S, samples, fv, lazy, pending, n_pending, start, end, ties):
    """Bring samples[start:end] to the order sklearn's sorts left: the unique sorted order of
    feature ``lazy`` (if >= 0), then sklearn's introsort for each pending tied feature in turn
    (``S[g, start:end]`` is the node's samples in feature g's sorted order)."""
    if lazy >= 0:
        for q in range(start, end):
            samples[q] = S[lazy, q]
    for k in range(n_pending):
        g = pending[k]
        for q in range(start, end):
            fv[q] = XT[g, samples[q]]
        ties[start] = 0
        for q in range(start + 1, end):
            ties[q] = ties[q - 1] + (XT[g, S[g, q]] == XT[g, S[g, q - 1]])
        _sort_ties(fv, samples, start, end - start, XT[g], S[g], ties)


@numba.njit(cache=True, nogil=True)
def _tied_upper_bound(vals, y, iv, start, end, sum_total, w_node, abs_total):
    """An upper bound of a feature's best proxy improvement whatever the order of its ties.

    Sums over the same samples in two orders differ by at most (n - 1) eps sum|y| each; the bound
    widens every candidate's proxy by what such a difference (four times over) can change.
    """
    n = end - start
    delta = 4.0 * n * EPSILON * abs_total
    best = -np.inf
    sum_left = 0.0
    w_left = 0.0
    pos = start
    p = start
    while p < end:
        p = _next_split(vals, p, end)
        if p == end:
            continue
        for q in range(pos, p):
            sum_left += y[iv[q]]
            w_left += 1.0
        pos = p
        w_right = w_node - w_left
        sum_right = sum_total - sum_left
        proxy = sum_left * sum_left / w_left + sum_right * sum_right / w_right
        slack = (2.0 * (abs(sum_left) / w_left + abs(sum_right) / w_right) * delta
                 + 2.0 * delta * delta + 8.0 * EPSILON * abs(proxy))  # fmt: skip
        if proxy + slack > best:
            best = proxy + slack
    return best


@numba.njit(cache=True, nogil=True)
def _low_bit(v):
    """(exponent of the lowest set bit, significant bits) of a float64; (32767, 0) for 0."""
    if v == 0.0 or not np.isfinite(v):
        return np.int16(32767 if v == 0.0 else -32768), np.int16(0 if v == 0.0 else 99)
    m, ex = math.frexp(abs(v))  # |v| = m 2**ex, 0.5 <= m < 1
    mi = np.int64(m * 9007199254740992.0)  # m 2**53: an integer of 53 bits
    tz = math.frexp(float(mi & -mi))[1] - 1  # its trailing zero bits
    return np.int16(ex - 53 + tz), np.int16(53 - tz)


@numba.njit(cache=True, nogil=True)
def _exactness(y, low, bits, order, start, end):
    """Whether sums of the targets ``y[order[start:end]]`` are exact in every order: (sums,
    squared sums).

    Every target is a multiple of 2**e, e the smallest exponent of their lowest set bits. A
    partial sum of any of them in any order (sklearn's running sums, its ``total - partial``
    updates, a right child's ``total - left``) is the exact sum of some subset, so it is a
    multiple of 2**e between ``-sum(y < 0)`` and ``sum(y > 0)``: exactly representable while
    both are below 2**(53 + e). Then no addition rounds and no order can matter. Differences of
    float32 states (the decomposed model's targets) and integer rewards usually pass once a node
    is small enough; continuous float64 rewards rarely do. Squared sums pass likewise when every
    y*y is exact (at most 26 significant bits) and sum y*y < 2**(53 + 2e).
    """
    e_min = 32767
    max_bits = 0
    pos_sum = 0.0
    neg_sum = 0.0
    sq_sum = 0.0
    for q in range(start, end):
        i = order[q]
        if low[i] < e_min:
            e_min = low[i]
        if bits[i] > max_bits:
            max_bits = bits[i]
        if y[i] > 0.0:
            pos_sum += y[i]
        else:
            neg_sum -= y[i]
        sq_sum += y[i] * y[i]
    if e_min == 32767:
        return True, True  # all zero
    if e_min < -1000:
        return False, False  # not finite
    # the float sums above round too (relative error below (n - 1) eps): widen them by that
    widen = 1.0 + 1.01 * (end - start) * EPSILON
    sums = max(pos_sum, neg_sum) * widen < math.ldexp(1.0, 53 + e_min)
    sq = sums and max_bits <= 26 and sq_sum * widen < math.ldexp(1.0, 53 + 2 * e_min)
    return sums, sq


@numba.njit(cache=True, nogil=True, inline="always")
def _order_err(m, total):
    """A bound on how much sequential sums of the same ``m`` terms >= 0 (total ``total``) can
    differ between two orders: 2 gamma_(m-1) total, none for one or two terms."""
    if m <= 2.0:
        return 0.0
    return 1.01 * (m - 1.0) * EPSILON * total


@numba.njit(cache=True, nogil=True, inline="always")
def _quotient_err(e_sum, w, sq, impurity):
    """Bound on |impurity - sklearn's| when its squared sum is off by at most ``e_sum``."""
    if e_sum == 0.0:
        return 0.0
    return e_sum / w + 2.0 * EPSILON * (abs(sq) / w + abs(impurity))


@numba.njit(cache=True, nogil=True)
def _scan_order_free(x, y, iv, start, end, sum_total, w_node, best_proxy, inv):
    """sklearn's scan of one feature's split positions when sums are exact in any order.

    ``x[iv[q]]`` and ``y[iv[q]]`` are the feature's value and the target at sorted position
    ``q``. sklearn updates its left sums forward, or backward from the node total after
    a long jump; with exact sums both give the same value, so one forward pass does. Returns the
    best proxy and its position (``end`` when no position beats ``best_proxy``), and whether two
    samples share a value (then sklearn's sort of the feature depends on the order it starts from).

    sklearn's proxy is computed (two divisions) only where a cheap estimate with reciprocals
    ``inv[k] = 1/k`` (off by a few ulps) says it could beat the best so far.
    """
    sum_left, best_proxy, best_pos, tied = _scan_range(
        x, y, iv, start, end, start, end - 1, 0.0, sum_total, w_node, best_proxy, end, inv
    )
    return best_proxy, best_pos, tied


@numba.njit(cache=True, nogil=True, inline="always")
def _scan_range(x, y, iv, start, end, q0, q1, sum_left, sum_total, w_node, best_proxy, best_pos,
                inv):  # fmt: skip
    """The positions after ``q0 .. q1 - 1`` of :func:`_scan_order_free` (``sum_left``: the sum
    before ``q0``): returns the sum after them, the best proxy and position, the tie flag."""
    cut = best_proxy - 1e-12 * abs(best_proxy)
    tied = False
    v = x[iv[q0]]
    for q in range(q0, q1):
        sum_left += 1.0 * y[iv[q]]
        v_next = x[iv[q + 1]]
        above = v_next > v + FEATURE_THRESHOLD
        tied |= v_next == v
        v = v_next
        if above:
            k = q + 1 - start
            sum_right = sum_total - sum_left
            guess = sum_left * sum_left * inv[k] + sum_right * sum_right * inv[end - start - k]
            if guess >= cut:
                w_left = float(k)
                w_right = w_node - w_left
                proxy = sum_left * sum_left / w_left + sum_right * sum_right / w_right
                if proxy > best_proxy:
                    best_proxy = proxy
                    best_pos = q + 1
                    cut = best_proxy - 1e-12 * abs(best_proxy)
    return sum_left, best_proxy, best_pos, tied


BLOCK = 32
"""Split positions a block-pruned scan (:func:`_scan_blocks`) bounds at once."""
BLOCK_MIN = 128
"""Nodes at least this large are scanned block-pruned."""


@numba.njit(cache=True, nogil=True)
def _scan_blocks(x, y, iv, start, end, sum_total, w_node, best_proxy, inv, may_tie):
    """:func:`_scan_order_free`, skipping blocks of positions that cannot beat ``best_proxy``.

    With ``k`` samples left, sklearn's proxy is ``S**2/m + m D**2 / (k (m - k))`` in exact
    arithmetic, ``D`` the left sum's deviation from ``k`` times the node mean. Over a block of
    positions a first pass (sums only) bounds ``|D|`` and ``k (m - k)``; if the bound (widened
    far beyond rounding) stays below the best so far, no position in the block can beat it and
    the block's values are never read. Otherwise the block is scanned exactly as
    :func:`_scan_order_free` does. Same result; the tie flag is ``may_tie`` where a block was
    skipped (unknown, so "tied": the safe answer for the replays that read it).
    """
    m = w_node
    mean = sum_total / w_node
    base = sum_total * sum_total / w_node
    cut = best_proxy - 1e-12 * abs(best_proxy)
    best_pos = end
    sum_left = 0.0
    tied = False
    skipped = False
    q = start
    last = end - 1
    while q < last:
        qb = min(q + BLOCK, last)
        # pass 1: the block's left sums, and the range of their deviations from the mean line
        s_ = sum_left
        d_lo = np.inf
        d_hi = -np.inf
        for t in range(q, qb):
            s_ += 1.0 * y[iv[t]]
            d = s_ - (t + 1 - start) * mean
            d_lo = min(d_lo, d)
            d_hi = max(d_hi, d)
        k0 = float(q + 1 - start)
        k1 = float(qb - start)
        kk = min(k0 * (m - k0), k1 * (m - k1))  # k (m - k) is concave: least at an end
        dm = max(-d_lo, d_hi)
        dm += 1e-10 * (dm + abs(sum_total))
        bound = (base + m * dm * dm / kk) * (1.0 + 1e-9)
        if bound < cut:
            sum_left = s_
            skipped = True
            q = qb
            continue
        # pass 2: the block exactly as _scan_order_free scans it
        sum_left, best_proxy, best_pos, t_ = _scan_range(
            x, y, iv, start, end, q, qb, sum_left, sum_total, w_node, best_proxy, best_pos, inv
        )
        tied |= t_
        cut = best_proxy - 1e-12 * abs(best_proxy)
        q = qb
    if skipped:
        tied = may_tie
    return best_proxy, best_pos, tied


@numba.njit(cache=True, nogil=True, inline="always")
def _partition_final(XT, samples, f, threshold, start, end):
    """sklearn's partition_samples_final: samples[start:end] split in place (unstably) at
    ``threshold`` of feature ``f``."""
    ps = start
    pe = end
    while ps < pe:
        if np.float64(XT[f, samples[ps]]) <= threshold:
            ps += 1
        else:
            pe -= 1
            samples[ps], samples[pe] = samples[pe], samples[ps]


@numba.njit(cache=True, nogil=True)
def _invalidate(x, side, npar, nside, nE, nPL, nPR):
    """The samples[] region below node ``x``'s child on ``side`` (1 left) was rewritten: no
    ancestor's claim on that branch holds any more."""
    while x >= 0:
        if side:
            nPL[x] = False
        else:
            nPR[x] = False
        nE[x] = False
        side = nside[x]
        x = npar[x]


@numba.njit(cache=True, nogil=True)
def _recover(XT, y, S, samples, fv, x, need_entry, path, nstart, nsamp, nsplit, npar, nside, nE,
             nPL, nPR, nanch, nmode, nseq, ntie, nlen, feat, thr, cimp, cexl, cexr, root_sorted,
             stamp, RS, ties):  # fmt: skip
    """Bring sklearn's sample order for the children of node ``x`` into ``samples``, and their
    impurities as sklearn computed them into ``cimp[x]`` (``cexl``/``cexr``: where exact).

    What ``samples[start:end]`` of a node holds: its own entry order (``nE``, or its parent's
    ``nPL``/``nPR`` for its side), or its children's, after its partition (``nPL``/``nPR``).
    The children's order comes from replaying the node's sorts (``nseq``: the features sklearn
    sorted there, in its order) and partition. A node whose sorts include a feature without
    ties (``nanch``) needs no entry order: from that feature on, whose sorted order is unique,
    the starting order does not matter. Otherwise its entry order is recovered first, from its
    parent (up to the root, whose entry order is 0..n-1). ``need_entry``: ``x``'s own entry order
    is needed too (for the squared sum behind its right child's impurity).
    Large nodes' sorted orders (``RS``) are read off the root's (``root_sorted``) and split down
    the chain, and their sorts are tie-pruned (:func:`_sort_ties`); small nodes sort outright.
    """
    F, n = root_sorted.shape
    k = 0
    have_entry = False
    while True:
        path[k] = x
        k += 1
        p = npar[x]
        if nE[x] or (p >= 0 and (nPL[p] if nside[x] else nPR[p])):
            have_entry = True
            break
        if nanch[x] and not (k == 1 and need_entry):
            break
        if p < 0:  # the root, its order lost: 0..n-1 (every claim inside is replayed below)
            for q in range(n):
                samples[q] = q
            have_entry = True
            break
        x = p
    top = path[k - 1]
    s0 = nstart[top]
    e0 = s0 + nsamp[top]
    if not have_entry:  # its samples, in some order (feature feat[top] was split all the way)
        for q in range(s0, e0):
            samples[q] = S[feat[top], q]
    presorted = 64 * nsamp[top] >= n
    if presorted:  # the top node's samples in every feature's sorted order
        stamp[0] += 1
        token = stamp[0]
        for q in range(s0, e0):
            stamp[1 + samples[q]] = token
        for g in range(F):
            w = s0
            for i in range(n):
                s_ = root_sorted[g, i]
                if stamp[1 + s_] == token:
                    RS[g, w] = s_
                    w += 1
                    if w == e0:
                        break
    for step in range(k - 1, -1, -1):
        x = path[step]
        s0 = nstart[x]
        e0 = s0 + nsamp[x]
        m = e0 - s0
        pos = nsplit[x]
        entry = have_entry or step < k - 1  # below the top, the parent's partition was replayed
        sum_total = 0.0
        sq_total = 0.0
        for q in range(s0, e0):
            yi = y[samples[q]]
            sum_total += 1.0 * yi
            sq_total += (1.0 * yi) * yi
        j0 = 0
        if nanch[x]:
            for j in range(nlen[x]):
                if not ntie[x, j]:
                    j0 = j
        for j in range(j0, nlen[x]):
            g = nseq[x, j]
            xg = XT[g]
            if not presorted:
                for q in range(s0, e0):
                    fv[q] = xg[samples[q]]
                _sort(fv, samples, s0, m)
            elif not ntie[x, j]:  # no ties: the order is the sorted one
                for q in range(s0, e0):
                    samples[q] = RS[g, q]
            else:
                ties[s0] = 0
                for q in range(s0 + 1, e0):
                    ties[q] = ties[q - 1] + (xg[RS[g, q]] == xg[RS[g, q - 1]])
                for q in range(s0, e0):
                    fv[q] = xg[samples[q]]
                _sort_ties(fv, samples, s0, m, xg, RS[g], ties)
        _partition_final(XT, samples, feat[x], thr[x], s0, e0)
        sum_left = 0.0
        sq_left = 0.0
        for q in range(s0, pos):
            yi = y[samples[q]]
            sum_left += 1.0 * yi
            sq_left += 1.0 * yi * yi
        w_left = float(pos - s0)
        w_right = float(e0 - pos)
        sum_right = sum_total - sum_left
        sq_right = sq_total - sq_left
        cimp[x, 0] = sq_left / w_left - (sum_left / w_left) ** 2
        cimp[x, 1] = sq_right / w_right - (sum_right / w_right) ** 2
        cexl[x] = nmode[x] != 0  # (sums exact, so no summation order or direction matters)
        cexr[x] = cexl[x] and entry
        nPL[x] = True
        nPR[x] = True
        nE[x] = False
        if presorted and step > 0:  # keep the next node's part of each sorted order, stably
            c0 = nstart[path[step - 1]]
            c1 = c0 + nsamp[path[step - 1]]
            stamp[0] += 1
            token = stamp[0]
            for q in range(c0, c1):
                stamp[1 + samples[q]] = token
            for g in range(F):
                if c0 == s0:
                    w = s0
                    for q in range(s0, e0):
                        s_ = RS[g, q]
                        if stamp[1 + s_] == token:
                            RS[g, w] = s_
                            w += 1
                else:
                    w = e0 - 1
                    for q in range(e0 - 1, s0 - 1, -1):
                        s_ = RS[g, q]
                        if stamp[1 + s_] == token:
                            RS[g, w] = s_
                            w -= 1
    _invalidate(npar[top], nside[top], npar, nside, nE, nPL, nPR)


@numba.njit(cache=True, nogil=True)
def _build(XT, y, root_sorted, has_ties, inv, seed, mode, left, right, feat, thr, imp,
           nsamp, val, mgl):  # fmt: skip
    """Grow one tree; fills the node arrays, returns (node_count, max_depth, n_uncertain,
    n_replayed, n_recovered): ``n_replayed`` nodes replayed sklearn's sample order.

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
    # per node, to recover sklearn's order where a test needs it (_recover): region, split
    # position, parent and side, what samples[] holds there (nE, nPL, nPR), the features sorted
    # there and their ties (nseq, ntie, nlen; nanch: one without ties), children's impurities
    cap = left.shape[0]
    nstart = np.empty(cap, dtype=np.int64)
    nsplit = np.empty(cap, dtype=np.int64)
    npar = np.empty(cap, dtype=np.int64)
    nside = np.empty(cap, dtype=np.bool_)
    nmode = np.empty(cap, dtype=np.int8)
    nE = np.empty(cap, dtype=np.bool_)
    nPL = np.empty(cap, dtype=np.bool_)
    nPR = np.empty(cap, dtype=np.bool_)
    nanch = np.empty(cap, dtype=np.bool_)
    nseq = np.empty((cap, F), dtype=np.int16)
    ntie = np.empty((cap, F), dtype=np.bool_)
    nlen = np.zeros(cap, dtype=np.int64)
    cimp = np.empty((cap, 2), dtype=np.float64)
    cexl = np.empty(cap, dtype=np.bool_)
    cexr = np.empty(cap, dtype=np.bool_)
    path = np.empty(n + 1, dtype=np.int64)
    stamp = np.zeros(n + 1, dtype=np.int64)  # _recover's marks: stamp[0] the last token used
    RS = np.empty((F, n), dtype=np.int32)  # _recover's sorted orders (allocated untouched)
    free = mode == 2
    n_recovered = 0
    # stack of (start, end, depth, parent, is_left, n_constant, f_ord, parent's node mode),
    # impurity and its error bound
    st_i = np.empty((n + 1, 8), dtype=np.int64)
    st_f = np.empty(n + 1, dtype=np.float64)
    st_e = np.zeros(n + 1, dtype=np.float64)  # mode 1: bound on |impurity - sklearn's impurity|
    top = 0
    st_i[0, 0], st_i[0, 1], st_i[0, 2], st_i[0, 3], st_i[0, 4], st_i[0, 5] = 0, n, 0, -2, 0, 0
    st_i[0, 6] = 0
    st_i[0, 7] = -1  # the root: its sample order is sklearn's (0..n-1)
    st_f[0] = np.inf
    top = 1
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
        n_node = end - start
        # this node's mode: 0 replayed, 1 order-free (squared sums may round), 2 exact throughout
        # samples[start:end] holds sklearn's order: the root's, or the parent's partition done
        entry_exact = parent < 0 or (nPL[parent] if is_left else nPR[parent])
        if parent >= 0 and (cexl[parent] if is_left else cexr[parent]):  # recovered (_recover)
            impurity = cimp[parent, 0 if is_left else 1]
            imp_err = 0.0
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
        sum_total = 0.0
        sq_total = 0.0
        w_node = 0.0
        if entry_exact:
            for q in range(start, end):
                yi = y[samples[q]]
                sum_total += 1.0 * yi
                sq_total += (1.0 * yi) * yi
                w_node += 1.0
        else:
            for q in range(start, end):
                yi = y[S[f_ord, q]]
                sum_total += 1.0 * yi
                sq_total += (1.0 * yi) * yi
                w_node += 1.0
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
                        proxy, p, tied = _scan_blocks(Xf, y, iv, start, end, sum_total, w_node,
                                                      best_proxy, inv, has_ties[f])  # fmt: skip
                    else:
                        proxy, p, tied = _scan_order_free(Xf, y, iv, start, end, sum_total,
                                                          w_node, best_proxy, inv)  # fmt: skip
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
                    # criterion.update(p)
                    if (p - pos) <= (end - p):
                        for q in range(pos, p):
                            sum_left += 1.0 * y[iv[q]]
                            w_left += 1.0
                    else:
                        sum_left = sum_total
                        w_left = w_node
                        for q in range(end - 1, p - 1, -1):
                            sum_left -= 1.0 * y[iv[q]]
                            w_left -= 1.0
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
            nlen[node_count] = n_rec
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
                    # Our squared sums run in another order than sklearn's (the node's total
                    # excepted where its order is sklearn's): bound the difference, and where
                    # it could flip the improvement test or a child's leaf test, replay
                    # sklearn's order here if it is known, else count the test.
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
                            4.0
                            * EPSILON
                            * (w_node / w_total)
                            * (abs(impurity) + abs(imp_right) + abs(imp_left))
                        )
                    unsure = (
                        (err_imp > 0.0 and abs(improvement + EPSILON) <= err_imp)
                        or (w_left >= 2.0 and err_left > 0.0
                            and abs(imp_left - EPSILON) <= err_left)
                        or (w_right >= 2.0 and err_right > 0.0
                            and abs(imp_right - EPSILON) <= err_right)
                    )  # fmt: skip
                    if unsure:
                        if entry_exact and imp_err == 0.0:
                            replay_now = True
                        elif free:
                            n_uncertain += 1
                        else:
                            # recover sklearn's order here (and its impurity), then replay
                            _recover(XT, y, S, samples, fv, parent, not is_left, path, nstart,
                                     nsamp, nsplit, npar, nside, nE, nPL, nPR, nanch, nmode,
                                     nseq, ntie, nlen, feat, thr, cimp, cexl, cexr, root_sorted,
                                     stamp, RS, ties)  # fmt: skip
                            impurity = cimp[parent, 0 if is_left else 1]
                            sq_total = 0.0  # criterion.init's, in sklearn's order
                            for q in range(start, end):
                                yi = y[samples[q]]
                                sq_total += (1.0 * yi) * yi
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
                if (best_pos - start) <= (end - best_pos):
                    sum_left = 0.0
                    w_left = 0.0
                    for q in range(start, best_pos):
                        sum_left += 1.0 * y[samples[q]]
                        w_left += 1.0
                else:
                    sum_left = sum_total
                    w_left = w_node
                    for q in range(end - 1, best_pos - 1, -1):
                        sum_left -= 1.0 * y[samples[q]]
                        w_left -= 1.0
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
            # constant-feature bookkeeping
            for k in range(n_known):
                features[k] = constant_features[k]
            for k in range(n_found):
                constant_features[n_known + k] = features[n_known + k]
            is_leaf = best_pos >= end or improvement + EPSILON < 0.0
        # add the node
        node = node_count
        node_count += 1
        if parent >= 0:
            if is_left:
                left[parent] = node
            else:
                right[parent] = node
        imp[node] = impurity
        nsamp[node] = n_node
        nstart[node] = start
        npar[node] = parent
        nside[node] = is_left == 1
        nsplit[node] = best_pos
        nmode[node] = node_mode
        cexl[node] = False
        cexr[node] = False
        nanch[node] = False
        for j in range(nlen[node]):
            nanch[node] |= not ntie[node, j]
        if rewritten:  # samples[start:end] now holds the children's orders
            nE[node] = False
            nPL[node] = True
            nPR[node] = True
            if mode != 0 and parent >= 0:
                _invalidate(parent, is_left == 1, npar, nside, nE, nPL, nPR)
        else:
            nE[node] = entry_exact
            nPL[node] = False
            nPR[node] = False
        val[node] = sum_total / w_node
        if depth > max_depth:
            max_depth = depth
        if is_leaf:
            left[node] = TREE_LEAF
            right[node] = TREE_LEAF
            feat[node] = TREE_UNDEFINED
            thr[node] = TREE_UNDEFINED
            mgl[node] = 0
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
        # a lopsided split is predictable: branch; a balanced one is not: write both ways
        lopsided = 8 * min(best_pos - start, end - best_pos) < end - start
        # features constant here stay constant below and are never read again: not split; the
        # best feature's order is split already (its first best_pos samples go left)
        for k in range(n_total):
            skip[constant_features[k]] = True
        skip[best_f] = True
        for f in range(F):
            if skip[f]:
                skip[f] = False
                continue
            a = start
            b = 0
            if lopsided:
                for q in range(start, end):
                    s_ = S[f, q]
                    if goes_left[s_]:
                        S[f, a] = s_
                        a += 1
                    else:
                        tmp[b] = s_
                        b += 1
            else:
                for q in range(start, end):
                    s_ = S[f, q]
                    g = np.int64(goes_left[s_])
                    S[f, a] = s_
                    tmp[b] = s_
                    a += g
                    b += 1 - g  # type: ignore[assignment]
            for q in range(b):
                S[f, a + q] = tmp[q]
        # push right, then left (popped first)
        st_i[top, 0], st_i[top, 1], st_i[top, 2] = best_pos, end, depth + 1
        st_i[top, 3], st_i[top, 4], st_i[top, 5] = node, 0, n_total
        st_i[top, 6] = best_f
        st_i[top, 7] = 0 if replay_now else node_mode
        st_f[top] = imp_right
        st_e[top] = err_right
        top += 1
        st_i[top, 0], st_i[top, 1], st_i[top, 2] = start, best_pos, depth + 1
        st_i[top, 3], st_i[top, 4], st_i[top, 5] = node, 1, n_total
        st_i[top, 6] = best_f
        st_i[top, 7] = 0 if replay_now else node_mode
        st_f[top] = imp_left
        st_e[top] = err_left
        top += 1
    return node_count, max_depth, n_uncertain, n_replayed, n_recovered


@numba.njit(cache=True, nogil=True)
def _merge_orders(XT, old, old_vals, new_sorted, order, vals, has_ties):
    """Merge each feature's sorted old rows ``old (F, n_old)`` (their values ``old_vals``) with
    its sorted new rows ``new_sorted (F, k)`` (indices above every old one) into ``order``
    ``(F, n)`` and their values ``vals``, as a stable sort of all rows would order
    them (equal values: old rows first); ``has_ties (F,)``: whether two rows share a value."""
    F, n_old = old.shape
    k = new_sorted.shape[1]
    for f in range(F):
        x = XT[f]
        i = 0
        j = 0
        tie = False
        for q in range(n_old + k):
            if j >= k or (i < n_old and old_vals[f, i] <= x[new_sorted[f, j]]):
                s = old[f, i]
                v = old_vals[f, i]
                i += 1
            else:
                s = new_sorted[f, j]
                v = x[s]
                j += 1
            if q > 0 and v == vals[f, q - 1]:
                tie = True
            order[f, q] = s
            vals[f, q] = v
        has_ties[f] = tie


class SortedInputs:
    """An input matrix as sklearn sees it (float32) with each feature's sorted sample order.

    :meth:`update` takes the grown matrix: rows already seen keep their sorted orders, and the new
    rows are merged in (``O(n)`` per feature rather than a fresh ``O(n log n)`` sort, compiled).
    """

    def __init__(self) -> None:
        self.XT = np.empty((0, 0), dtype=np.float32)
        self.order = np.empty((0, 0), dtype=np.int32)  # (F, n): each feature's sorted rows
        self._vals = np.empty((0, 0), dtype=np.float32)  # XT's values in each sorted order
        self._has_ties = np.zeros(0, dtype=np.bool_)
        self._inv = np.zeros(1, dtype=np.float64)

    def shared(self) -> tuple:
        """What every tree of a refit reads besides :attr:`order`: whether each feature has two
        equal values ``(F,)`` (one without never ties in a node), and ``1/k`` for ``k = 0..n``
        (0 for 0; the scans' cheap estimates)."""
        return self._has_ties, self._inv[: self.n + 1]

    @property
    def n(self) -> int:
        return int(self.XT.shape[1])

    def update(self, X: np.ndarray) -> None:
        X32 = np.asarray(X, dtype=np.float32)
        n_old = self.n
        XT = np.ascontiguousarray(X32.T)
        F, n = XT.shape
        if (
            n_old == 0
            or F != self.XT.shape[0]
            or n_old > n
            or not np.array_equal(XT[:, :n_old], self.XT)
        ):
            old = np.empty((F, 0), dtype=np.int32)
            old_vals = np.empty((F, 0), dtype=np.float32)
            new_sorted = np.argsort(XT, axis=1, kind="stable").astype(np.int32)
        else:
            old = self.order
            old_vals = self._vals
            new = np.arange(n_old, n)
            new_sorted = new[np.argsort(XT[:, n_old:], axis=1, kind="stable")].astype(np.int32)
        order = np.empty((F, n), dtype=np.int32)
        vals = np.empty((F, n), dtype=np.float32)
        has_ties = np.zeros(F, dtype=np.bool_)
        _merge_orders(XT, old, old_vals, np.ascontiguousarray(new_sorted), order, vals,
                      has_ties)  # fmt: skip
        inv = self._inv
        if inv.shape[0] < n + 1:  # grown by doubling, so computed O(log n) times a run
            cap = max(n + 1, 2 * inv.shape[0])
            inv = np.zeros(cap, dtype=np.float64)
            inv[1:] = 1.0 / np.arange(1, cap)
        # published only once complete: the trees of a refit read them from several threads
        self.XT, self.order, self._vals, self._has_ties, self._inv = XT, order, vals, has_ties, inv


ORDERS = ("strict", "free", "replay")
"""How :func:`grow_tree` treats sklearn's sample order (see there)."""


@dataclass(frozen=True, eq=False)  # (arrays: no field-wise ==)
class GrownTree:
    """A tree grown by the exact builder as sklearn's node arrays, ``(node_count,)`` each
    (views; nodes in depth-first preorder, as sklearn numbers them).

    :meth:`estimator` wraps it as a fitted ``DecisionTreeRegressor``; the decomposed model packs
    it for its kernels straight from these arrays (:func:`fml.models.trees.pack`) and builds
    the estimator only when someone asks for it.
    """

    left: np.ndarray  # children_left (int64, -1 at a leaf)
    right: np.ndarray  # children_right
    feature: np.ndarray  # split feature (int64, -2 at a leaf)
    threshold: np.ndarray  # split threshold (float64, -2 at a leaf)
    impurity: np.ndarray  # float64
    n_node_samples: np.ndarray  # int64
    value: np.ndarray  # mean target (float64)
    missing_go_to_left: np.ndarray  # uint8
    max_depth: int  # depth of the deepest leaf
    n_features: int  # columns of the input matrix
    random_state: int  # the estimator's random_state
    replayed: int  # nodes grown replayed
    uncertain: int  # tests decided by our rounding (0 unless order="free")
    recovered: int  # tests for which sklearn's order was recovered

    @property
    def node_count(self) -> int:
        return int(self.left.shape[0])

    def estimator(self) -> DecisionTreeRegressor:
        """A fitted ``DecisionTreeRegressor(random_state=random_state)`` holding this tree."""
        count = self.node_count
        nodes = np.zeros(count, dtype=NODE_DTYPE)
        nodes["left_child"] = self.left
        nodes["right_child"] = self.right
        nodes["feature"] = self.feature
        nodes["threshold"] = self.threshold
        nodes["impurity"] = self.impurity
        nodes["n_node_samples"] = self.n_node_samples
        nodes["weighted_n_node_samples"] = self.n_node_samples.astype(np.float64)
        nodes["missing_go_to_left"] = self.missing_go_to_left
        est = DecisionTreeRegressor(random_state=self.random_state)
        tree = Tree(self.n_features, np.array([1], dtype=np.intp), 1)
        tree.__setstate__({"max_depth": self.max_depth, "node_count": count, "nodes": nodes,
                           "values": self.value.reshape(count, 1, 1).copy()})  # fmt: skip
        est.tree_ = tree
        est.n_features_in_ = self.n_features
        est.n_outputs_ = 1
        est.max_features_ = self.n_features
        est.fml_replayed_ = self.replayed
        est.fml_uncertain_ = self.uncertain
        est.fml_recovered_ = self.recovered
        return est


def build_tree(
    inputs: SortedInputs, y: np.ndarray, random_state: int, *, order: str = "strict"
) -> DecisionTreeRegressor:
    """A fitted ``DecisionTreeRegressor(random_state=random_state)`` grown by the exact builder:
    :func:`grow_tree`, then :meth:`GrownTree.estimator` (``predict``, ``plot_tree`` and the
    compiled path all work on it)."""
    return grow_tree(inputs, y, random_state, order=order).estimator()


def grow_tree(
    inputs: SortedInputs, y: np.ndarray, random_state: int, *, order: str = "strict"
) -> GrownTree:
    """The tree ``DecisionTreeRegressor(random_state=random_state)`` grows on ``inputs`` and
    ``y`` (shape ``(n,)``, one target per row of ``inputs``), as node arrays.

    ``order`` says where sklearn's sample order (which decides how its floating-point sums
    round) is reproduced:

    - ``"replay"``: everywhere. Every node field equals sklearn's, bit for bit.
    - ``"strict"`` (default): only in nodes whose sums of targets can round (:func:`_exactness`);
      the rest grow *order-free*, where no order can change a sum, a proxy, a split or a value.
      Structure, thresholds, sample counts and values (so every prediction) equal sklearn's bit
      for bit; ``impurity`` may differ in the last bits (it is not used by ``predict``). Where
      that rounding could flip a leaf or improvement test (a node of near-identical targets whose
      impurity is rounding noise around 2.2e-16, the limit below which sklearn stops), sklearn's
      order there is recovered (:func:`_recover` replays the sorts and partitions of the nodes
      above it, usually one or two) and the test is decided on sklearn's own squared sums.
    - ``"free"`` (a diagnostic, not faithful): such a test is decided by our own rounding and
      counted. One flipped test changes how many random feature draws sklearn makes, so the rest
      of the tree (in depth-first order) breaks feature ties differently and differs as sklearn's
      own trees do between seeds (seen: a third of held-out predictions, by up to 0.5% of the
      target's spread, in one tree of a real run). The tests use it to show that their data
      reaches such tests; it is no faster than ``"strict"``.
    The counts (:class:`GrownTree` ``replayed``, ``recovered``, ``uncertain``) become the
    estimator's attributes ``fml_replayed_``, ``fml_recovered_`` and ``fml_uncertain_``.
    """
    if order not in ORDERS:
        raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
    F, n = inputs.XT.shape
    y = np.ascontiguousarray(y, dtype=np.float64)
    if y.shape[0] != n:
        raise ValueError(f"y has {y.shape[0]} rows, inputs {n}")
    # sklearn's Splitter.init: one draw from RandomState(random_state)
    seed = np.random.RandomState(random_state).randint(0, RAND_R_MAX)
    cap = max(2 * n - 1, 1)
    left = np.empty(cap, np.int64)
    right = np.empty(cap, np.int64)
    feat = np.empty(cap, np.int64)
    thr = np.empty(cap, np.float64)
    imp = np.empty(cap, np.float64)
    nsamp = np.empty(cap, np.int64)
    val = np.empty(cap, np.float64)
    mgl = np.empty(cap, np.uint8)
    mode = {"replay": 0, "strict": 1, "free": 2}[order]
    shared = inputs.shared()
    count, depth, uncertain, replayed, recovered = _build(
        inputs.XT,
        y,
        inputs.order,
        *shared,
        seed,
        mode,
        left,
        right,
        feat,
        thr,
        imp,
        nsamp,
        val,
        mgl,
    )
    return GrownTree(
        left=left[:count],
        right=right[:count],
        feature=feat[:count],
        threshold=thr[:count],
        impurity=imp[:count],
        n_node_samples=nsamp[:count],
        value=val[:count],
        missing_go_to_left=mgl[:count],
        max_depth=int(depth),
        n_features=F,
        random_state=int(random_state),
        replayed=int(replayed),
        uncertain=int(uncertain),
        recovered=int(recovered),
    )
