"""scikit-learn's sort of a node's feature values (``sklearn/utils/_sorting.pyx``: introsort,
three-way partition, heapsort below a depth limit), replayed exactly; and the replay of those
sorts where tied values make sklearn's sample order matter (:func:`_sort_ties`, :func:`_replay`)."""

from __future__ import annotations

import numba
import numpy as np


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
