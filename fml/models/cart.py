"""An exact, faster builder of scikit-learn's ``DecisionTreeRegressor()`` for the decomposed model.

The trees are the ones scikit-learn builds with default settings (CART, squared error, best split
over all features, fully grown, ``min_samples_leaf=1``) and the same ``random_state``: the same
structure, thresholds and leaf values, bit for bit (tested against sklearn; the rules followed are
those of the pinned version, :data:`SKLEARN_VERSION`). The builder replays sklearn's algorithm
step by step — its xorshift feature draws and Fisher-Yates feature order with constant-feature
bookkeeping, its scan of split positions with the 1e-7 feature threshold, its incremental
left/right sums (forward, or backward from the node total when that is shorter), its in-place
partition of the sample order, its leaf rules — so every floating-point sum is taken over the same
samples in the same order as sklearn's.

What makes it faster is what this workload has and sklearn cannot assume:

- every target of the decomposed model shares one input matrix, so each feature is sorted once
  per refit (:class:`SortedInputs`), and as data only grows, the sorted orders of a refit are the
  previous ones merged with the new rows;
- down the tree, each feature's sorted order is split stably into the children, so a node
  never sorts a feature whose values are distinct there (a sort's result is then unique, so the
  node's sample order equals sklearn's). Only where a feature has tied values in a node — the
  discrete action columns, mostly — is sklearn's introsort replayed, on the node's current sample
  order, to reproduce the order of the ties exactly.

Inputs must be finite (no missing values); the model falls back to sklearn otherwise.
"""

from __future__ import annotations

import numba
import numpy as np
from sklearn.tree import DecisionTreeRegressor
from sklearn.tree._tree import NODE_DTYPE, Tree

SKLEARN_VERSION = "1.9.1"
"""The scikit-learn release whose tree-building rules this module reproduces."""

FEATURE_THRESHOLD = np.float32(1e-7)
EPSILON = np.finfo(np.float64).eps
RAND_R_MAX = 2147483647
TREE_LEAF = -1
TREE_UNDEFINED = -2


# -- sklearn's sorting (sklearn/utils/_sorting.pyx, three-way variant), replayed ----------------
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


@numba.njit(cache=True)
def _introsort(v, s, lo, n, maxd):
    while n > 15:
        if maxd <= 0:
            _heapsort(v, s, lo, n)
            return
        maxd -= 1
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


@numba.njit(cache=True, inline="always")
def _rand_int(low, high, state):
    # sklearn's our_rand_r (xorshift on uint32), then modulo
    x = state[0]
    if x == 0:
        x = np.uint32(1)
    x ^= np.uint32(x << np.uint32(13))
    x ^= np.uint32(x >> np.uint32(17))
    x ^= np.uint32(x << np.uint32(5))
    state[0] = x
    r = np.int64(x % np.uint32(2147483648))
    return low + r % (high - low)


# -- the builder --------------------------------------------------------------------------------
@numba.njit(cache=True, nogil=True, inline="always")
def _next_split(vals, p, end):
    """sklearn's next_p: the next split position after ``p``, skipping values within 1e-7
    (float32) of their predecessor; ``end`` when there is none."""
    p += 1
    while p < end and vals[p] <= vals[p - 1] + FEATURE_THRESHOLD:
        p += 1
    return p


@numba.njit(cache=True, nogil=True)
def _replay(XT, S, samples, fv, lazy, pending, n_pending, start, end):
    """Bring samples[start:end] to the order sklearn's sorts left: the unique sorted order of
    feature ``lazy`` (if >= 0), then sklearn's introsort for each pending tied feature in turn."""
    if lazy >= 0:
        for q in range(start, end):
            samples[q] = S[lazy, q]
    for k in range(n_pending):
        g = pending[k]
        for q in range(start, end):
            fv[q] = XT[g, samples[q]]
        _sort(fv, samples, start, end - start)


@numba.njit(cache=True, nogil=True)
def _tied_upper_bound(vals, yv, start, end, sum_total, w_node, abs_total):
    """An upper bound of a feature's best proxy improvement whatever the order of its ties.

    Sums over the same samples in two orders differ by at most (n - 1) eps sum|y| each; the bound
    widens every candidate's proxy by what such a difference (four times over) can change.
    """
    n = end - start
    delta = 4.0 * n * EPSILON * abs_total
    best = -np.inf
    sum_left = 0.0
    w_left = 0.0
    pos = start
    p = start
    while p < end:
        p = _next_split(vals, p, end)
        if p == end:
            continue
        for q in range(pos, p):
            sum_left += yv[q]
            w_left += 1.0
        pos = p
        w_right = w_node - w_left
        sum_right = sum_total - sum_left
        proxy = sum_left * sum_left / w_left + sum_right * sum_right / w_right
        slack = (2.0 * (abs(sum_left) / w_left + abs(sum_right) / w_right) * delta
                 + 2.0 * delta * delta + 8.0 * EPSILON * abs(proxy))  # fmt: skip
        if proxy + slack > best:
            best = proxy + slack
    return best


@numba.njit(cache=True, nogil=True)
def _build(XT, y, root_sorted, seed, left, right, feat, thr, imp, nsamp, val, mgl):
    """Grow one tree; fills the node arrays, returns (node_count, max_depth)."""
    F, n = XT.shape
    S = root_sorted.copy()  # per-feature sorted sample order, split stably down the tree
    SV = np.empty((F, n), dtype=np.float32)  # the feature's values in that order
    SY = np.empty((F, n), dtype=np.float64)  # the target in that order
    for f in range(F):
        for q in range(n):
            SV[f, q] = XT[f, S[f, q]]
            SY[f, q] = y[S[f, q]]
    tmpv = np.empty(n, dtype=np.float32)
    tmpy = np.empty(n, dtype=np.float64)
    ys = np.empty(n, dtype=np.float64)  # y in the order of the feature being scanned
    pending = np.empty(F, dtype=np.int64)
    samples = np.arange(n)  # sklearn's sample order, replayed
    has_ties = np.zeros(F, dtype=np.bool_)  # a feature without equal values never ties in a node
    # Integer targets (e.g. CartPole's 0/1 reward) sum exactly in any order, so the order of ties
    # cannot change a single bit of the tree: no tie needs replaying.
    int_y = True
    abs_sum = 0.0
    for q in range(n):
        abs_sum += abs(y[q])
        if y[q] != np.floor(y[q]):
            int_y = False
            break
    if int_y and abs_sum * abs_sum >= 2.0**52:
        int_y = False
    if not int_y:
        for f in range(F):
            for q in range(1, n):
                if SV[f, q] == SV[f, q - 1]:
                    has_ties[f] = True
                    break
    features = np.arange(F)
    constant_features = np.zeros(F, dtype=np.int64)
    fv = np.empty(n, dtype=np.float32)
    tmp = np.empty(n, dtype=np.int64)
    goes_left = np.zeros(n, dtype=np.bool_)
    state = np.empty(1, dtype=np.uint32)
    state[0] = np.uint32(seed)
    # stack of (start, end, depth, parent, is_left, impurity, n_constant)
    st_i = np.empty((n + 1, 6), dtype=np.int64)
    st_f = np.empty(n + 1, dtype=np.float64)
    top = 0
    st_i[0, 0], st_i[0, 1], st_i[0, 2], st_i[0, 3], st_i[0, 4], st_i[0, 5] = 0, n, 0, -2, 0, 0
    st_f[0] = np.inf
    top = 1
    w_total = float(n)
    node_count = 0
    max_depth = 0
    first = True
    while top > 0:
        top -= 1
        start, end, depth, parent, is_left, n_known = (
            st_i[top, 0],
            st_i[top, 1],
            st_i[top, 2],
            st_i[top, 3],
            st_i[top, 4],
            st_i[top, 5],
        )
        impurity = st_f[top]
        n_node = end - start
        # criterion.init: sums in the node's sample order
        sum_total = 0.0
        sq_total = 0.0
        w_node = 0.0
        for q in range(start, end):
            yi = y[samples[q]]
            sum_total += 1.0 * yi
            sq_total += (1.0 * yi) * yi
            w_node += 1.0
        is_leaf = n_node < 2
        if first:
            impurity = sq_total / w_node - (sum_total / w_node) ** 2
            first = False
        is_leaf = is_leaf or impurity <= EPSILON
        best_pos = end
        best_f = 0
        best_thr = 0.0
        best_mgl = False
        imp_left = np.inf
        imp_right = np.inf
        improvement = -np.inf
        n_total = n_known
        if not is_leaf:
            lazy = -1  # feature whose sorted order samples[start:end] should hold, if any
            n_pending = 0  # tied features sorted since then (replayed in order when needed)
            abs_total = 0.0
            for q in range(start, end):
                abs_total += abs(y[samples[q]])
            best_proxy = -np.inf
            f_i = F
            n_visited = 0
            n_found = 0
            n_drawn = 0
            while f_i > n_total and (n_visited < F or n_visited <= n_found + n_drawn):
                n_visited += 1
                f_j = _rand_int(n_drawn, f_i - n_found, state)
                if f_j < n_known:
                    features[n_drawn], features[f_j] = features[f_j], features[n_drawn]
                    n_drawn += 1
                    continue
                f_j += n_found
                f = features[f_j]
                # sort samples[start:end] by feature f, as sklearn would
                tied = False
                if has_ties[f]:
                    for q in range(start + 1, end):
                        if SV[f, q] == SV[f, q - 1]:
                            tied = True
                            break
                if tied:
                    # sklearn's sort of tied values depends on the order it starts from: defer
                    # the replay until the exact order is needed (below, or after the loop)
                    if SV[f, end - 1] != SV[f, start]:  # an all-equal sort changes nothing
                        pending[n_pending] = f
                        n_pending += 1
                else:  # distinct values: the sorted order is unique (kept lazily)
                    lazy = f
                    n_pending = 0
                vals = SV[f]
                yv = SY[f]
                if vals[end - 1] <= vals[start] + FEATURE_THRESHOLD:
                    features[f_j], features[n_total] = features[n_total], features[f_j]
                    n_found += 1
                    n_total += 1
                    continue
                f_i -= 1
                features[f_i], features[f_j] = features[f_j], features[f_i]
                if tied:
                    # Bound this feature's proxies from sums in our (stable) tie order: if even
                    # the bound cannot beat the best, the exact sums cannot either.
                    upper = _tied_upper_bound(
                        SV[f], SY[f], start, end, sum_total, w_node, abs_total
                    )
                    if not (upper > best_proxy):
                        continue
                    # replay sklearn's sorts since the last unique order, this one last
                    _replay(XT, S, samples, fv, lazy, pending, n_pending, start, end)
                    lazy = -1
                    n_pending = 0
                    for q in range(start, end):
                        ys[q] = y[samples[q]]
                    vals = fv
                    yv = ys
                # criterion.reset, then scan the split positions
                sum_left = 0.0
                w_left = 0.0
                pos = start
                p = start
                while p < end:
                    p = _next_split(vals, p, end)
                    p_prev = p - 1
                    if p == end:
                        continue
                    # criterion.update(p)
                    if (p - pos) <= (end - p):
                        for q in range(pos, p):
                            sum_left += 1.0 * yv[q]
                            w_left += 1.0
                    else:
                        sum_left = sum_total
                        w_left = w_node
                        for q in range(end - 1, p - 1, -1):
                            sum_left -= 1.0 * yv[q]
                            w_left -= 1.0
                    w_right = w_node - w_left
                    sum_right = sum_total - sum_left
                    pos = p
                    proxy = sum_left * sum_left / w_left + sum_right * sum_right / w_right
                    if proxy > best_proxy:
                        best_proxy = proxy
                        best_pos = p
                        best_f = f
                        best_thr = np.float64(vals[p_prev]) / 2.0 + np.float64(vals[p]) / 2.0
                        best_mgl = (p - start) > (end - p)
            # the order the last sorts left
            _replay(XT, S, samples, fv, lazy, pending, n_pending, start, end)
            lazy = -1
            n_pending = 0
            if best_pos < end:
                # partition_samples_final
                ps = start
                pe = end
                while ps < pe:
                    if np.float64(XT[best_f, samples[ps]]) <= best_thr:
                        ps += 1
                    else:
                        pe -= 1
                        samples[ps], samples[pe] = samples[pe], samples[ps]
                # reset + update(best_pos) on the partitioned order, children impurity
                if (best_pos - start) <= (end - best_pos):
                    sum_left = 0.0
                    w_left = 0.0
                    for q in range(start, best_pos):
                        sum_left += 1.0 * y[samples[q]]
                        w_left += 1.0
                else:
                    sum_left = sum_total
                    w_left = w_node
                    for q in range(end - 1, best_pos - 1, -1):
                        sum_left -= 1.0 * y[samples[q]]
                        w_left -= 1.0
                w_right = w_node - w_left
                sum_right = sum_total - sum_left
                sq_left = 0.0
                for q in range(start, best_pos):
                    yi = y[samples[q]]
                    sq_left += 1.0 * yi * yi
                sq_right = sq_total - sq_left
                imp_left = sq_left / w_left - (sum_left / w_left) ** 2
                imp_right = sq_right / w_right - (sum_right / w_right) ** 2
                improvement = (w_node / w_total) * (
                    impurity - (w_right / w_node * imp_right) - (w_left / w_node * imp_left)
                )
            # constant-feature bookkeeping
            for k in range(n_known):
                features[k] = constant_features[k]
            for k in range(n_found):
                constant_features[n_known + k] = features[n_known + k]
            is_leaf = best_pos >= end or improvement + EPSILON < 0.0
        # add the node
        node = node_count
        node_count += 1
        if parent >= 0:
            if is_left:
                left[parent] = node
            else:
                right[parent] = node
        imp[node] = impurity
        nsamp[node] = n_node
        val[node] = sum_total / w_node
        if depth > max_depth:
            max_depth = depth
        if is_leaf:
            left[node] = TREE_LEAF
            right[node] = TREE_LEAF
            feat[node] = TREE_UNDEFINED
            thr[node] = TREE_UNDEFINED
            mgl[node] = 0
            continue
        feat[node] = best_f
        thr[node] = best_thr
        mgl[node] = 1 if best_mgl else 0
        # split every feature's sorted order stably into the two children
        for q in range(start, end):
            goes_left[samples[q]] = q < best_pos
        for f in range(F):
            a = start
            b = 0
            for q in range(start, end):
                s_ = S[f, q]
                if goes_left[s_]:
                    S[f, a] = s_
                    SV[f, a] = SV[f, q]
                    SY[f, a] = SY[f, q]
                    a += 1
                else:
                    tmp[b] = s_
                    tmpv[b] = SV[f, q]
                    tmpy[b] = SY[f, q]
                    b += 1
            for q in range(b):
                S[f, a + q] = tmp[q]
                SV[f, a + q] = tmpv[q]
                SY[f, a + q] = tmpy[q]
        # push right, then left (popped first)
        st_i[top, 0], st_i[top, 1], st_i[top, 2] = best_pos, end, depth + 1
        st_i[top, 3], st_i[top, 4], st_i[top, 5] = node, 0, n_total
        st_f[top] = imp_right
        top += 1
        st_i[top, 0], st_i[top, 1], st_i[top, 2] = start, best_pos, depth + 1
        st_i[top, 3], st_i[top, 4], st_i[top, 5] = node, 1, n_total
        st_f[top] = imp_left
        top += 1
    return node_count, max_depth


class SortedInputs:
    """An input matrix as sklearn sees it (float32) with each feature's sorted sample order.

    :meth:`update` takes the grown matrix: rows already seen keep their sorted orders, and the new
    rows are merged in (``O(n)`` per feature rather than a fresh ``O(n log n)`` sort).
    """

    def __init__(self) -> None:
        self.XT = np.empty((0, 0), dtype=np.float32)
        self.order = np.empty((0, 0), dtype=np.int64)

    @property
    def n(self) -> int:
        return int(self.XT.shape[1])

    def update(self, X: np.ndarray) -> None:
        X32 = np.asarray(X, dtype=np.float32)
        n_old = self.n
        XT = np.ascontiguousarray(X32.T)
        if (
            n_old == 0
            or XT.shape[0] != self.XT.shape[0]
            or n_old > XT.shape[1]
            or not np.array_equal(XT[:, :n_old], self.XT)
        ):
            self.XT = XT
            self.order = np.argsort(XT, axis=1, kind="stable").astype(np.int64)
            return
        new = np.arange(n_old, XT.shape[1])
        order = np.empty((XT.shape[0], XT.shape[1]), dtype=np.int64)
        for f in range(XT.shape[0]):
            new_sorted = new[np.argsort(XT[f, new], kind="stable")]
            old_vals = XT[f, self.order[f]]
            at = np.searchsorted(old_vals, XT[f, new_sorted], side="right")
            order[f] = np.insert(self.order[f], at, new_sorted)
        self.XT = XT
        self.order = order


def build_tree(inputs: SortedInputs, y: np.ndarray, random_state: int) -> DecisionTreeRegressor:
    """A fitted ``DecisionTreeRegressor(random_state=random_state)`` grown by the exact builder.

    The returned estimator is a genuine sklearn estimator (its ``tree_`` set from the grown
    arrays): ``predict``, ``plot_tree`` and the compiled path all work on it.
    """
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
    count, depth = _build(inputs.XT, y, inputs.order, seed, left, right, feat, thr, imp, nsamp,
                          val, mgl)  # fmt: skip
    nodes = np.zeros(count, dtype=NODE_DTYPE)
    nodes["left_child"] = left[:count]
    nodes["right_child"] = right[:count]
    nodes["feature"] = feat[:count]
    nodes["threshold"] = thr[:count]
    nodes["impurity"] = imp[:count]
    nodes["n_node_samples"] = nsamp[:count]
    nodes["weighted_n_node_samples"] = nsamp[:count].astype(np.float64)
    nodes["missing_go_to_left"] = mgl[:count]
    est = DecisionTreeRegressor(random_state=random_state)
    tree = Tree(F, np.array([1], dtype=np.intp), 1)
    tree.__setstate__({"max_depth": int(depth), "node_count": int(count), "nodes": nodes,
                       "values": val[:count].reshape(count, 1, 1).copy()})  # fmt: skip
    est.tree_ = tree
    est.n_features_in_ = F
    est.n_outputs_ = 1
    est.max_features_ = F
    return est
