"""The splitter: sklearn's random draws (its xorshift ``rand_int``) and the scans of split
positions over a node's sorted feature values (order-free, by ranges, by bounded blocks)."""

from __future__ import annotations

import numba
import numpy as np

from fml.models.cart._common import FEATURE_THRESHOLD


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
    # (x % RAND_R_MAX) % (high - low), in unsigned 32-bit arithmetic: same value (both operands
    # are below 2**31 and non-negative), one 32-bit division instead of a signed 64-bit one
    r = x & np.uint32(0x7FFFFFFF)
    return low + np.int64(r % np.uint32(high - low))


@numba.njit(cache=True, nogil=True, inline="always")
def _next_split(vals, p, end):
    """sklearn's next_p: the next split position after ``p``, skipping values within 1e-7
    (float32) of their predecessor; ``end`` when there is none."""
    p += 1
    while p < end and vals[p] <= vals[p - 1] + FEATURE_THRESHOLD:
        p += 1
    return p


@numba.njit(cache=True, nogil=True)
def _scan_order_free(x, y, iv, start, end, sum_total, w_node, best_proxy, inv):
    """sklearn's scan of one feature's split positions when sums are exact in any order.

    ``x[iv[q]]`` and ``y[iv[q]]`` are the feature's value and the target at sorted position
    ``q``. sklearn updates its left sums forward, or backward from the node total after
    a long jump; with exact sums both give the same value, so one forward pass does. Returns the
    best proxy and its position (``end`` when no position beats ``best_proxy``), whether two
    samples share a value (then sklearn's sort of the feature depends on the order it starts from),
    and, where no position beats ``best_proxy``, the first position that *equals* it (``end``:
    none; a tie between features: sklearn keeps the one it visits first, which an incremental
    refit needs to know).

    sklearn's proxy is computed (two divisions) only where a cheap estimate with reciprocals
    ``inv[k] = 1/k`` (off by a few ulps) says it could beat the best so far.
    """
    sum_left, best_proxy, best_pos, tied, eq_pos = _scan_range(
        x, y, iv, start, end, start, end - 1, 0.0, sum_total, w_node, best_proxy, end, inv, end
    )
    return best_proxy, best_pos, tied, eq_pos if best_pos == end else end


@numba.njit(cache=True, nogil=True, inline="always")
def _scan_range(x, y, iv, start, end, q0, q1, sum_left, sum_total, w_node, best_proxy, best_pos,
                inv, eq_pos):  # fmt: skip
    """The positions after ``q0 .. q1 - 1`` of :func:`_scan_order_free` (``sum_left``: the sum
    before ``q0``): returns the sum after them, the best proxy and position, the tie flag, and
    ``eq_pos`` or, if that is ``end``, the first position whose proxy equalled the best so far."""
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
                elif proxy == best_proxy and eq_pos == end:
                    eq_pos = q + 1
    return sum_left, best_proxy, best_pos, tied, eq_pos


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
    :func:`_scan_order_free` does. Same result (a skipped block lies below the best, so it can
    neither beat nor equal it); the tie flag is ``may_tie`` where a block was skipped (unknown,
    so "tied": the safe answer for the replays that read it).
    """
    m = w_node
    mean = sum_total / w_node
    base = sum_total * sum_total / w_node
    cut = best_proxy - 1e-12 * abs(best_proxy)
    best_pos = end
    sum_left = 0.0
    best_in = best_proxy
    tied = False
    eq_pos = end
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
        sum_left, best_proxy, best_pos, t_, eq_pos = _scan_range(
            x,
            y,
            iv,
            start,
            end,
            q,
            qb,
            sum_left,
            sum_total,
            w_node,
            best_proxy,
            best_pos,
            inv,
            eq_pos,
        )
        tied |= t_
        cut = best_proxy - 1e-12 * abs(best_proxy)
        q = qb
    if skipped:
        tied = may_tie
    return best_proxy, best_pos, tied, eq_pos if best_proxy == best_in else end
