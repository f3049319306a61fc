"""What the builder returns (:class:`GrownTree`) and its entry points (:func:`grow_tree`,
:func:`build_tree`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.tree import DecisionTreeRegressor
from sklearn.tree._tree import NODE_DTYPE, Tree

from fml.models.cart._builder import _build
from fml.models.cart._common import RAND_R_MAX
from fml.models.cart._incremental import CACHE, OK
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
    reused: int = 0  # nodes copied from the previous tree (an incremental refit)
    cache: np.ndarray | None = None  # per node: what a later refit needs to reuse it (CACHE)
    ties: tuple | None = (
        None  # the nodes' tie lists (feature, threshold, split class 0/1/2), CACHE's t0
    )

    def __getstate__(self) -> dict:
        """Pickled without :attr:`cache` (a checkpoint's next refit grows its trees in full)."""
        state = self.__dict__.copy()
        state["cache"] = None
        state["ties"] = None
        return state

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
    inputs: SortedInputs,
    y: np.ndarray,
    random_state: int,
    *,
    order: str = "strict",
    previous: GrownTree | None = None,
    reusable: bool = False,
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

    ``previous``: the tree grown (by this function, any ``random_state``) on the first
    ``previous.n_node_samples[0]`` rows of these same inputs and targets — the caller vouches
    for that (the decomposed model's rows only grow). Its subtrees that none of the new rows
    reach are copied instead of grown where sklearn would grow them again unchanged (an
    *incremental refit*; ``reused`` counts the nodes): the same tree as without ``previous``
    (structure, thresholds, counts and values; ``impurity`` within its last bits, as above).
    ``reusable``: record in the tree what a later refit needs to reuse it (:attr:`GrownTree.cache`,
    :attr:`GrownTree.ties`; about 90 bytes a node); without, ``previous`` cannot be this tree.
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
    # (the reuse bookkeeping holds per-feature bit masks: at most 62 features; strict order)
    reusable = reusable and mode == 1 and F <= 62
    o_ties: tuple = (np.zeros(0, np.int64), np.zeros(0, np.float64), np.zeros(0, np.uint8))
    if (
        previous is not None
        and previous.cache is not None
        and previous.ties is not None
        and mode == 1
        and F <= 62
    ):
        n_old = int(previous.n_node_samples[0])
        if n_old > n or previous.n_features != F:
            raise ValueError(f"previous was grown on {n_old} rows of {previous.n_features} "
                             f"features, these inputs have {n} of {F}")  # fmt: skip
        old_i = np.stack([previous.left, previous.right, previous.feature,
                          previous.n_node_samples,
                          previous.missing_go_to_left.astype(np.int64)])  # fmt: skip
        old_f = np.stack([previous.threshold, previous.impurity, previous.value])
        o_cache = previous.cache
        o_ties = previous.ties
        o_ids = np.flatnonzero(o_cache["flag"] & OK)
        o_ids = o_ids[np.argsort(o_cache["key1"][o_ids], kind="stable")]
        o_keys = np.ascontiguousarray(o_cache["key1"][o_ids])
    else:
        n_old = 0
        old_i = np.zeros((5, 0), np.int64)
        old_f = np.zeros((3, 0), np.float64)
        o_cache = np.zeros(0, CACHE)
        o_ids = np.zeros(0, np.int64)
        o_keys = np.zeros(0, np.uint64)
    # the reuse bookkeeping (written where it is kept, or where the builder copies nodes)
    c_cap = cap if reusable or n_old > 0 else 0
    cache = np.zeros(c_cap, CACHE)
    ties = (np.empty(c_cap * F, np.int64), np.empty(c_cap * F, np.float64),
            np.empty(c_cap * F, np.uint8))  # fmt: skip
    shared = inputs.shared()
    count, depth, uncertain, replayed, recovered, reused, n_ties = _build(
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
        cache,
        *ties,
        old_i,
        old_f,
        o_cache,
        *o_ties,
        o_keys,
        o_ids,
        n_old,
        reusable,
    )
    cache = cache[:count].copy()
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
        reused=int(reused),
        cache=cache if reusable else None,
        ties=tuple(a[:n_ties].copy() for a in ties) if reusable else None,
    )
