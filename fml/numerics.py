"""Elementwise maths that gives the same bits on every CPU.

numpy computes ``exp``, ``log``, ``power`` and ``arctan2`` of float64 *arrays* with SIMD routines
of its own on CPUs with AVX-512, which differ from the C library's in the last bit for a few
percent of inputs; without AVX-512 (and on numpy scalars everywhere) numpy calls the C library.
A plan's score or a sampling weight that differs in its last bit can flip a comparison, and a
continuous-action run then goes another way from that step on (a Pendulum run of ``dfm_plus``:
from its first episode; docs/reproducibility.md). The planners compute these few values
through the C library, element by element, so that a run is the same on every CPU. They are
small (a horizon's weights, a population's), so the loop costs nothing measurable.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np


def powers(base: float, n: int) -> np.ndarray:
    """``base ** arange(n)`` as float64 ``(n,)``, each by the C library's ``pow``."""
    b = float(base)
    return np.array([math.pow(b, float(k)) for k in range(int(n))], dtype=np.float64)


def exp(x: np.ndarray) -> np.ndarray:
    """``exp(x)`` elementwise (float64, the shape of ``x``) by the C library's ``exp``;
    ``-inf`` gives 0, as numpy's."""
    a = np.asarray(x, dtype=np.float64)
    return np.array([math.exp(v) if v != -math.inf else 0.0 for v in a.ravel().tolist()],
                    dtype=np.float64).reshape(a.shape)  # fmt: skip


def power(x: np.ndarray, exponent: float) -> np.ndarray:
    """``x ** exponent`` for a float64 array and a scalar exponent as numpy computes it without
    AVX-512: numpy's own exact shortcuts for the exponents -1, 0, 0.5, 1 and 2 (reciprocal,
    ones, square root, copy, square), the C library's ``pow`` element by element otherwise."""
    a = np.asarray(x, dtype=np.float64)
    e = float(exponent)
    shortcuts: dict[float, Callable[[np.ndarray], np.ndarray]] = {
        -1.0: np.reciprocal, 0.0: np.ones_like, 0.5: np.sqrt, 1.0: np.copy, 2.0: np.square}  # fmt: skip
    if e in shortcuts:
        return shortcuts[e](a)
    return np.array([math.pow(v, e) for v in a.ravel().tolist()], dtype=np.float64).reshape(
        a.shape)  # fmt: skip


def atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``arctan2(y, x)`` elementwise (float64, broadcast) by the C library's ``atan2``."""
    yb, xb = np.broadcast_arrays(np.asarray(y, dtype=np.float64), np.asarray(x, dtype=np.float64))
    out = [math.atan2(a, b) for a, b in zip(yb.ravel().tolist(), xb.ravel().tolist(), strict=True)]
    return np.array(out, dtype=np.float64).reshape(yb.shape)
