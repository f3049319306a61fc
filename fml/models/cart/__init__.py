"""An exact, faster builder of scikit-learn's ``DecisionTreeRegressor()`` for the decomposed model.

The trees are the ones scikit-learn builds with default settings and the same ``random_state``:
the same structure, thresholds, sample counts and leaf values, bit for bit (tested against
sklearn; the rules followed are those of the pinned version, :data:`SKLEARN_VERSION`). Why it is
faster and how it stays exact: ``docs/tree-builder.md``.

The package is laid out like scikit-learn's own tree code, so that it can be read against it:

- :mod:`._sorting` sklearn's introsort of feature values, and its replay where ties matter;
- :mod:`._criterion` the squared-error sums, and when they are exact in any order;
- :mod:`._splitter` the random feature draws and the scans of split positions;
- :mod:`._partition` the partition of a node's samples at its split;
- :mod:`._recovery` sklearn's sample order, recovered locally where rounding could decide;
- :mod:`._builder` depth-first growth node by node;
- :mod:`._sorted_inputs` the sorted inputs shared by a refit's trees;
- :mod:`._grown` the grown tree's arrays and the entry points :func:`grow_tree`,
  :func:`build_tree`.

Inputs must be finite (no missing values); the model falls back to sklearn otherwise.
"""

from fml.models.cart._common import (
    EPSILON,
    FEATURE_THRESHOLD,
    RAND_R_MAX,
    SKLEARN_VERSION,
    TREE_LEAF,
    TREE_UNDEFINED,
)
from fml.models.cart._criterion import _exactness, _low_bit
from fml.models.cart._grown import ORDERS, GrownTree, build_tree, grow_tree
from fml.models.cart._sorted_inputs import SortedInputs
from fml.models.cart._sorting import _sort, _sort_ties
from fml.models.cart._splitter import _scan_blocks, _scan_order_free

# pickles (checkpoints) name the public module, whichever file the classes live in
GrownTree.__module__ = __name__
SortedInputs.__module__ = __name__

__all__ = [
    "EPSILON",
    "FEATURE_THRESHOLD",
    "ORDERS",
    "RAND_R_MAX",
    "SKLEARN_VERSION",
    "TREE_LEAF",
    "TREE_UNDEFINED",
    "GrownTree",
    "SortedInputs",
    "_exactness",
    "_low_bit",
    "_scan_blocks",
    "_scan_order_free",
    "_sort",
    "_sort_ties",
    "build_tree",
    "grow_tree",
]
