"""Local recovery of sklearn's sample order where the rounding of a sum could decide a stop test."""

from __future__ import annotations

import numba

from fml.models.cart._partition import _partition_final
from fml.models.cart._sorting import _sort, _sort_ties


@numba.njit(cache=True, nogil=True)
def _invalidate(x, side, ns):
    """The samples[] region below node ``x``'s child on ``side`` (1 left) was rewritten: no
    ancestor's claim on that branch holds any more."""
    while x >= 0:
        if side:
            ns[x].part_left = False
        else:
            ns[x].part_right = False
        ns[x].entry = False
        side = ns[x].side
        x = ns[x].parent


@numba.njit(cache=True, nogil=True)
def _recover(XT, y, S, samples, fv, x, need_entry, path, ns, nsamp, nseq, ntie, feat, thr,
             root_sorted, stamp, RS, ties):  # fmt: skip
    """Bring sklearn's sample order for the children of node ``x`` into ``samples``, and their
    impurities as sklearn computed them into ``ns[x].imp_left`` / ``imp_right``
    (``exact_left`` / ``exact_right``: where exact; ``ns`` holds each node's
    :data:`~fml.models.cart._builder.NODE_STATE`).

    What ``samples[start:end]`` of a node holds: its own entry order (``entry``, or its parent's
    ``part_left``/``part_right`` for its side), or its children's, after its partition
    (``part_left``/``part_right``).
    The children's order comes from replaying the node's sorts (``nseq``: the features sklearn
    sorted there, in its order) and partition. A node whose sorts include a feature without
    ties (``anchored``) needs no entry order: from that feature on, whose sorted order is unique,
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
        p = ns[x].parent
        if ns[x].entry or (p >= 0 and (ns[p].part_left if ns[x].side else ns[p].part_right)):
            have_entry = True
            break
        if ns[x].anchored and not (k == 1 and need_entry):
            break
        if p < 0:  # the root, its order lost: 0..n-1 (every claim inside is replayed below)
            for q in range(n):
                samples[q] = q
            have_entry = True
            break
        x = p
    top = path[k - 1]
    s0 = ns[top].start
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
        s0 = ns[x].start
        e0 = s0 + nsamp[x]
        m = e0 - s0
        pos = ns[x].split
        entry = have_entry or step < k - 1  # below the top, the parent's partition was replayed
        sum_total = 0.0
        sq_total = 0.0
        for q in range(s0, e0):
            yi = y[samples[q]]
            sum_total += 1.0 * yi
            sq_total += (1.0 * yi) * yi
        j0 = 0
        if ns[x].anchored:
            for j in range(ns[x].n_sorted):
                if not ntie[x, j]:
                    j0 = j
        for j in range(j0, ns[x].n_sorted):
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
        ns[x].imp_left = sq_left / w_left - (sum_left / w_left) ** 2
        ns[x].imp_right = sq_right / w_right - (sum_right / w_right) ** 2
        ns[x].exact_left = (
            ns[x].mode != 0
        )  # (sums exact, so no summation order or direction matters)
        ns[x].exact_right = ns[x].exact_left and entry
        ns[x].part_left = True
        ns[x].part_right = True
        ns[x].entry = False
        if presorted and step > 0:  # keep the next node's part of each sorted order, stably
            c0 = ns[path[step - 1]].start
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
    _invalidate(ns[top].parent, ns[top].side, ns)
