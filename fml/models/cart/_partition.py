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
