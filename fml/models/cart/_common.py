"""Constants of scikit-learn's tree code that the builder reproduces."""

from __future__ import annotations

import numpy as np

SKLEARN_VERSION = "1.9.1"
"""The scikit-learn release whose tree-building rules this package reproduces."""
FEATURE_THRESHOLD = np.float32(1e-7)
"""A feature is constant in a node when its largest value is within this of its smallest."""
EPSILON = np.finfo(np.float64).eps
"""sklearn's improvement epsilon (a split must improve impurity by more than this)."""
RAND_R_MAX = 2147483647
"""The bound of sklearn's xorshift ``rand_r``."""
TREE_LEAF = -1
"""A leaf's child index."""
TREE_UNDEFINED = -2
"""A leaf's feature and threshold."""
