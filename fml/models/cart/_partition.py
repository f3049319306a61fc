"""sklearn's in-place partition of a node's samples at the chosen split."""

from __future__ import annotations

import numba
import numpy as np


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
def _split_sorted(S, tmp, goes_left, skip, constant_features, n_total, best_f, start, best_pos,
                  end):  # fmt: skip
    """Split every feature's sorted order ``S[f, start:end]`` stably into the two children
    (``goes_left[s]``: row ``s`` goes left), but for the node's ``n_total`` constant features
    (never read again below) and ``best_f`` (split already: its first ``best_pos`` go left);
    ``tmp``, ``skip`` (all False on entry and on return) are scratch."""
    F = S.shape[0]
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
