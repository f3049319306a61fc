"""What the builder returns (:class:`GrownTree`) and its entry points (:func:`grow_tree`,
:func:`build_tree`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.tree import DecisionTreeRegressor
from sklearn.tree._tree import NODE_DTYPE, Tree

from fml.models.cart._builder import _build
from fml.models.cart._common import RAND_R_MAX
from fml.models.cart._sorted_inputs import SortedInputs

ORDERS = ("strict", "free", "replay")
"""How :func:`grow_tree` treats sklearn's sample order (see there)."""


@dataclass(frozen=True, eq=False)  # (arrays: no field-wise ==)
class GrownTree:
    """A tree grown by the exact builder as sklearn's node arrays, ``(node_count,)`` each
    (views; nodes in depth-first preorder, as sklearn numbers them).

    :meth:`estimator` wraps it as a fitted ``DecisionTreeRegressor``; the decomposed model packs
    it for its kernels straight from these arrays (:func:`fml.models.trees.pack`) and builds
    the estimator only when someone asks for it.
    """

    left: np.ndarray  # children_left (int64, -1 at a leaf)
    right: np.ndarray  # children_right
    feature: np.ndarray  # split feature (int64, -2 at a leaf)
    threshold: np.ndarray  # split threshold (float64, -2 at a leaf)
    impurity: np.ndarray  # float64
    n_node_samples: np.ndarray  # int64
    value: np.ndarray  # mean target (float64)
    missing_go_to_left: np.ndarray  # uint8
    max_depth: int  # depth of the deepest leaf
    n_features: int  # columns of the input matrix
    random_state: int  # the estimator's random_state
    replayed: int  # nodes grown replayed
    uncertain: int  # tests decided by our rounding (0 unless order="free")
    recovered: int  # tests for which sklearn's order was recovered

    @property
    def node_count(self) -> int:
        return int(self.left.shape[0])

    def estimator(self) -> DecisionTreeRegressor:
        """A fitted ``DecisionTreeRegressor(random_state=random_state)`` holding this tree."""
        count = self.node_count
        nodes = np.zeros(count, dtype=NODE_DTYPE)
        nodes["left_child"] = self.left
        nodes["right_child"] = self.right
        nodes["feature"] = self.feature
        nodes["threshold"] = self.threshold
        nodes["impurity"] = self.impurity
        nodes["n_node_samples"] = self.n_node_samples
        nodes["weighted_n_node_samples"] = self.n_node_samples.astype(np.float64)
        nodes["missing_go_to_left"] = self.missing_go_to_left
        est = DecisionTreeRegressor(random_state=self.random_state)
        tree = Tree(self.n_features, np.array([1], dtype=np.intp), 1)
        tree.__setstate__({"max_depth": self.max_depth, "node_count": count, "nodes": nodes,
                           "values": self.value.reshape(count, 1, 1).copy()})  # fmt: skip
        est.tree_ = tree
        est.n_features_in_ = self.n_features
        est.n_outputs_ = 1
        est.max_features_ = self.n_features
        est.fml_replayed_ = self.replayed
        est.fml_uncertain_ = self.uncertain
        est.fml_recovered_ = self.recovered
        return est


def build_tree(
    inputs: SortedInputs, y: np.ndarray, random_state: int, *, order: str = "strict"
) -> DecisionTreeRegressor:
    """A fitted ``DecisionTreeRegressor(random_state=random_state)`` grown by the exact builder:
    :func:`grow_tree`, then :meth:`GrownTree.estimator` (``predict``, ``plot_tree`` and the
    compiled path all work on it)."""
    return grow_tree(inputs, y, random_state, order=order).estimator()


def grow_tree(
    inputs: SortedInputs, y: np.ndarray, random_state: int, *, order: str = "strict"
) -> GrownTree:
    """The tree ``DecisionTreeRegressor(random_state=random_state)`` grows on ``inputs`` and
    ``y`` (shape ``(n,)``, one target per row of ``inputs``), as node arrays.

    ``order`` says where sklearn's sample order (which decides how its floating-point sums
    round) is reproduced:

    - ``"replay"``: everywhere. Every node field equals sklearn's, bit for bit.
    - ``"strict"`` (default): only in nodes whose sums of targets can round (:func:`_exactness`);
      the rest grow *order-free*, where no order can change a sum, a proxy, a split or a value.
      Structure, thresholds, sample counts and values (so every prediction) equal sklearn's bit
      for bit; ``impurity`` may differ in the last bits (it is not used by ``predict``). Where
      that rounding could flip a leaf or improvement test (a node of near-identical targets whose
      impurity is rounding noise around 2.2e-16, the limit below which sklearn stops), sklearn's
      order there is recovered (:func:`_recover` replays the sorts and partitions of the nodes
      above it, usually one or two) and the test is decided on sklearn's own squared sums.
    - ``"free"`` (a diagnostic, not faithful): such a test is decided by our own rounding and
      counted. One flipped test changes how many random feature draws sklearn makes, so the rest
      of the tree (in depth-first order) breaks feature ties differently and differs as sklearn's
      own trees do between seeds (seen: a third of held-out predictions, by up to 0.5% of the
      target's spread, in one tree of a real run). The tests use it to show that their data
      reaches such tests; it is no faster than ``"strict"``.
    The counts (:class:`GrownTree` ``replayed``, ``recovered``, ``uncertain``) become the
    estimator's attributes ``fml_replayed_``, ``fml_recovered_`` and ``fml_uncertain_``.
    """
    if order not in ORDERS:
        raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
    F, n = inputs.XT.shape
    y = np.ascontiguousarray(y, dtype=np.float64)
    if y.shape[0] != n:
        raise ValueError(f"y has {y.shape[0]} rows, inputs {n}")
    # sklearn's Splitter.init: one draw from RandomState(random_state)
    seed = np.random.RandomState(random_state).randint(0, RAND_R_MAX)
    cap = max(2 * n - 1, 1)
    left = np.empty(cap, np.int64)
    right = np.empty(cap, np.int64)
    feat = np.empty(cap, np.int64)
    thr = np.empty(cap, np.float64)
    imp = np.empty(cap, np.float64)
    nsamp = np.empty(cap, np.int64)
    val = np.empty(cap, np.float64)
    mgl = np.empty(cap, np.uint8)
    mode = {"replay": 0, "strict": 1, "free": 2}[order]
    shared = inputs.shared()
    count, depth, uncertain, replayed, recovered = _build(
        inputs.XT,
        y,
        inputs.order,
        *shared,
        seed,
        mode,
        left,
        right,
        feat,
        thr,
        imp,
        nsamp,
        val,
        mgl,
    )
    return GrownTree(
        left=left[:count],
        right=right[:count],
        feature=feat[:count],
        threshold=thr[:count],
        impurity=imp[:count],
        n_node_samples=nsamp[:count],
        value=val[:count],
        missing_go_to_left=mgl[:count],
        max_depth=int(depth),
        n_features=F,
        random_state=int(random_state),
        replayed=int(replayed),
        uncertain=int(uncertain),
        recovered=int(recovered),
    )
