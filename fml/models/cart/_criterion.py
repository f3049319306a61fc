"""The squared-error criterion's sums, and when they are exact whatever the order of their terms
(exactness bounds of a node's sums, proxies and quotients)."""

from __future__ import annotations

import math

import numba
import numpy as np

from fml.models.cart._common import EPSILON
from fml.models.cart._splitter import _next_split


@numba.njit(cache=True, nogil=True, inline="always")
def _update(y, order, pos, new_pos, end, sum_left, w_left, sum_total, w_node):
    """sklearn's ``RegressionCriterion.update``: the left sum and weight moved from split
    position ``pos`` to ``new_pos`` over the samples ``order[start:end]`` of a node — adding
    the samples in between, or, when fewer lie beyond ``new_pos``, subtracting those from the
    node's totals (the same arithmetic in the same order as sklearn, so the same rounding).
    Returns ``(sum_left, w_left)``; a reset is ``sum_left = w_left = 0`` from ``start``."""
    if (new_pos - pos) <= (end - new_pos):
        for q in range(pos, new_pos):
            sum_left += 1.0 * y[order[q]]
            w_left += 1.0
    else:
        sum_left = sum_total
        w_left = w_node
        for q in range(end - 1, new_pos - 1, -1):
            sum_left -= 1.0 * y[order[q]]
            w_left -= 1.0
    return sum_left, w_left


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
