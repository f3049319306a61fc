"""Sorted inputs shared by every tree of a refit, merged with the new rows as data grows."""

from __future__ import annotations

import numba
import numpy as np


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
        self.kept = 0  # rows the last update kept from the one before (0: sorted afresh)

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
            kept = 0
            old = np.empty((F, 0), dtype=np.int32)
            old_vals = np.empty((F, 0), dtype=np.float32)
            new_sorted = np.argsort(XT, axis=1, kind="stable").astype(np.int32)
        else:
            kept = n_old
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
        self.kept = kept
