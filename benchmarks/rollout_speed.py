"""Rollout speed: the compiled model rollout against the kernel it replaced, side by side.

The reference is the packing and rollout kernel as they were before 2026-12-17 (copied below
unchanged): nodes in depth-first preorder (a node's left child next to it, the right one
anywhere in the tree's ~1 MB), and ``next = right if x > threshold else left``, which compiles
to a conditional branch that the data decides, mispredicted about half the time. The current
kernel (``fml.models.trees``) numbers nodes breadth-first with siblings side by side (the levels
every walk passes through share a few cache lines) and steps arithmetically (``left + (x >
threshold)``), on inputs stored transposed. Both pack the same fitted trees.

For CartPole-v1 (5 trees) and LunarLander-v3 (9 trees), a faithful model is fitted on 2,000 and
100,000 rows of random play; a population shaped like RHEA's (100 plans x 40 steps: a random base
plan, each step resampled with probability 0.7) is rolled out from a stored situation by both
kernels, interleaved over several rounds (median). Outputs must be identical (checked). Prints
the machine, ms per decision of each and their ratio; last line ``rollout_speedup_100k=<smallest
ratio at 100k rows>``.

``--ensemble K`` fits K extra trees per target instead (the ensemble's members' mean);
``--lanes N`` also times the current kernel at a block width of N plans (16: the width before
the single-threaded rollout walked the whole population together, ``trees.SERIAL_LANES``) and
checks that it gives the same outputs.

    python benchmarks/rollout_speed.py [--rows 2000 100000] [--tasks CartPole-v1 LunarLander-v3]
        [--ensemble 5] [--lanes 16]
"""

from __future__ import annotations

import argparse
import sys
import time

import numba
import numpy as np

from fml.agents import make_agent
from fml.envs import make_env
from fml.models import DecomposedForwardModel, trees
from fml.models import trees as _trees  # (the reference's own variables are called trees)
from fml.models.trees import FEATURE_BITS, LANES, NODE
from fml.planners.rhea import RHEA

# ---- the reference: the layout and kernel before this change, verbatim ---------------------


@numba.njit(cache=True)
def _ref_fill(left, right, feat, thr, val, nodes, value, preorder):
    """One tree's nodes into the packed arrays, in depth-first preorder (sklearn's own order
    for its depth-first builder; relabelled otherwise, unless ``preorder`` says the nodes are
    in it already). Returns False if the tree does not fit :data:`NODE` (too many nodes)."""
    n = left.shape[0]
    if n >= 1 << (31 - FEATURE_BITS):
        return False
    if preorder:  # the labels are the preorder indices already
        new = np.empty(0, dtype=np.int64)
        order = np.empty(0, dtype=np.int64)
    else:
        new = np.empty(n, dtype=np.int64)  # preorder index of each sklearn node
        order = np.empty(n, dtype=np.int64)
        stack = np.empty(n + 1, dtype=np.int64)
        top = 1
        stack[0] = 0
        k = 0
        while top > 0:
            top -= 1
            i = stack[top]
            new[i] = k
            order[k] = i
            k += 1
            if left[i] != -1:
                stack[top] = right[i]
                stack[top + 1] = left[i]
                top += 2
    for k in range(n):
        i = k if preorder else order[k]
        value[k] = val[i]
        if left[i] == -1:
            nodes[k].threshold = -np.inf
            nodes[k].link = k << FEATURE_BITS
        else:
            t = np.float32(thr[i])
            if np.float64(t) > thr[i]:  # rounded up: step down to the float32 below
                t = np.nextafter(t, np.float32(-np.inf))
            nodes[k].threshold = t
            r = right[i] if preorder else new[right[i]]
            nodes[k].link = (r << FEATURE_BITS) | feat[i]
    return True


def _ref_pack(estimators: list) -> _trees.PackedTrees:
    """Pack fitted tree estimators (one per target) into :class:`PackedTrees`.

    An entry may also be a :class:`fml.models.cart.GrownTree` (the exact builder's arrays,
    packed without building a sklearn estimator)."""
    # per target: its trees as (left, right, feature, threshold, leaf value, depth, preorder)
    per_target = []
    for est in estimators:
        if isinstance(est, _trees.GrownTree):
            if est.n_features >= 1 << FEATURE_BITS:
                raise TypeError(f"cannot pack trees over {est.n_features} features")
            per_target.append([(est.left, est.right, est.feature, est.threshold, est.value,
                                est.max_depth, True)])  # fmt: skip
            continue
        trees = _trees.tree_list(est)
        if trees is None or not _trees.is_packable(est):
            raise TypeError(f"cannot pack {type(est).__name__}")
        if trees[0].n_features_in_ >= 1 << FEATURE_BITS:
            raise TypeError(f"cannot pack trees over {trees[0].n_features_in_} features")
        per_target.append([(t.tree_.children_left, t.tree_.children_right, t.tree_.feature,
                            t.tree_.threshold, _trees._leaf_values(t), t.tree_.max_depth, False)
                           for t in trees])  # fmt: skip
    total = sum(len(tr[0]) for trees in per_target for tr in trees)
    value = np.empty(total, dtype=np.float64)
    nodes = np.empty(total, dtype=NODE)
    tree_start, target_start, depths = [0], [0], []
    for trees in per_target:
        for left, right, feat, thr, val, depth, preorder in trees:
            a, b = tree_start[-1], tree_start[-1] + len(left)
            if not _ref_fill(left, right, feat, thr, val, nodes[a:b], value[a:b], preorder):
                raise TypeError(f"cannot pack a tree of {len(left)} nodes")
            depths.append(int(depth))
            tree_start.append(b)
        target_start.append(target_start[-1] + len(trees))
    return _trees.PackedTrees(
        nodes=nodes,
        value=value,
        tree_start=np.asarray(tree_start, dtype=np.int64),
        depth=np.asarray(depths, dtype=np.int64),
        target_start=np.asarray(target_start, dtype=np.int64),
    )


@numba.njit(cache=True)
def _ref_block_target(x32, nb, j, nodes, value, tree_start, depth, target_start, node, out):
    """Target ``j`` for the first ``nb`` rows of ``x32 (LANES, n_features)`` into ``out``."""
    t0 = target_start[j]
    t1 = target_start[j + 1]
    for b in range(nb):
        out[b] = 0.0
    for k in range(t0, t1):
        root = tree_start[k]
        for b in range(nb):
            node[b] = 0  # (index within the tree)
        for _ in range(depth[k]):
            moved = False
            for b in range(nb):
                nd = node[b]
                rec = nodes[root + nd]
                # sklearn: left when float32(x) <= threshold (in float64; see NODE)
                f = rec.link & ((1 << FEATURE_BITS) - 1)
                nxt = (rec.link >> FEATURE_BITS) if x32[b, f] > rec.threshold else nd + 1
                moved |= nxt != nd
                node[b] = nxt
            if not moved:  # every lane sits at a leaf
                break
        for b in range(nb):
            out[b] += value[root + node[b]]
    if t1 - t0 > 1:
        for b in range(nb):
            out[b] /= t1 - t0


@numba.njit(cache=True)
def _ref_rollout_block(
    p0,  # first plan of the block
    obs_hist,  # (pop, m, D) float64
    act_hist,  # (pop, m - 1, A) float64
    plans,  # (pop, H, A) float64
    nodes,
    value,
    tree_start,
    depth,
    target_start,
    absolute,  # bool: targets are next states, not changes
    reward_target,  # index of the reward target
    term_target,  # index of the termination target, or -1
    states,  # out (pop, H, D)
    rewards,  # out (pop, H)
    terminated,  # out (pop, H) bool
):
    pop, m, D = obs_hist.shape
    H = plans.shape[1]
    A = plans.shape[2]
    n_feat = m * D + m * A
    x32 = np.empty((LANES, n_feat), dtype=np.float32)
    node = np.empty(LANES, dtype=np.int64)
    col = np.empty(LANES, dtype=np.float64)
    rew = np.empty(LANES, dtype=np.float64)
    term = np.zeros(LANES, dtype=np.bool_)
    o = np.empty((LANES, m, D), dtype=np.float64)
    a = np.empty((LANES, m, A), dtype=np.float64)
    done = np.zeros(LANES, dtype=np.bool_)
    nb = min(LANES, pop - p0)
    for b in range(nb):
        done[b] = False
        for i in range(m):
            for d in range(D):
                o[b, i, d] = obs_hist[p0 + b, i, d]
        for i in range(m - 1):
            for k in range(A):
                a[b, i, k] = act_hist[p0 + b, i, k]
    for h in range(H):
        # features: the m states (oldest first), then the m actions (oldest first)
        for b in range(nb):
            for k in range(A):
                a[b, m - 1, k] = plans[p0 + b, h, k]
            f = 0
            for i in range(m):
                for d in range(D):
                    x32[b, f] = o[b, i, d]
                    f += 1
            for i in range(m):
                for k in range(A):
                    x32[b, f] = a[b, i, k]
                    f += 1
        _ref_block_target(x32, nb, reward_target, nodes, value,
                      tree_start, depth, target_start, node, rew)  # fmt: skip
        if term_target >= 0:
            _ref_block_target(x32, nb, term_target, nodes, value,
                          tree_start, depth, target_start, node, col)  # fmt: skip
            for b in range(nb):
                term[b] = col[b] > 0.5
        # slide each live lane's window; o[b, m - 1] keeps the current state for now
        for b in range(nb):
            if not done[b]:
                for i in range(m - 1):
                    for d in range(D):
                        o[b, i, d] = o[b, i + 1, d]
                    for k in range(A):
                        a[b, i, k] = a[b, i + 1, k]
        for d in range(D):
            _ref_block_target(x32, nb, d, nodes, value, tree_start,
                          depth, target_start, node, col)  # fmt: skip
            for b in range(nb):
                if not done[b]:
                    if absolute:
                        o[b, m - 1, d] = col[b]
                    else:
                        o[b, m - 1, d] = o[b, m - 1, d] + col[b]
                states[p0 + b, h, d] = o[b, m - 1, d]
        for b in range(nb):
            if done[b]:  # absorbing: the terminal state stays, no reward
                rewards[p0 + b, h] = 0.0
                terminated[p0 + b, h] = True
            else:
                rewards[p0 + b, h] = rew[b]
                terminated[p0 + b, h] = term[b]
                if term_target >= 0 and term[b]:
                    done[b] = True


@numba.njit(cache=True)
def _ref_rollout_serial(obs_hist, act_hist, plans, nodes, value, tree_start,
                    depth, target_start, absolute, reward_target, term_target, states, rewards,
                    terminated):  # fmt: skip
    for p0 in range(0, plans.shape[0], LANES):
        _ref_rollout_block(p0, obs_hist, act_hist, plans, nodes, value,
                       tree_start, depth, target_start, absolute, reward_target, term_target,
                       states, rewards, terminated)  # fmt: skip


# ---- the benchmark ------------------------------------------------------------------------


def fitted_model(task: str, rows: int, ensemble: int = 0) -> tuple[DecomposedForwardModel, object]:
    """A faithful model (or ``ensemble`` extra trees per target) fitted on ``rows`` rows of
    random play, and its action spec."""
    env = make_env(task, seed=0)
    agent = make_agent("random", env, 0)
    params = ({"regressor": "extra_trees", "regressor_params": {"n_estimators": ensemble}}
              if ensemble else None)  # fmt: skip
    cfg = make_agent("dfm", make_env(task), 0, params).config.model
    model = DecomposedForwardModel(agent.obs_dim, agent.spec.act_dim, cfg, np.random.default_rng(0))
    obs, _ = env.reset(seed=0)
    prev = obs
    while model.n < rows:
        a = agent.act(obs)
        nxt, r, term, trunc, _ = env.step(agent.spec.to_env(a))
        model.add(np.concatenate([prev, obs, np.zeros(agent.spec.act_dim), a]), obs, nxt, r, term,
                  term or trunc)  # fmt: skip
        prev, obs = obs, nxt
        if term or trunc:
            obs, _ = env.reset()
            prev = obs
    model.fit()
    return model, agent.spec


def situation(model: DecomposedForwardModel, spec, rng: np.random.Generator):
    """``(obs_hist (pop, 2, D), act_hist (pop, 1, A), plans (pop, 40, A))``: one stored situation
    repeated, and an RHEA-shaped population."""
    D, A = model.obs_dim, model.act_dim
    row = model.X[rng.integers(model.n)]
    pop = 100
    obs_hist = np.repeat(np.stack([row[:D], row[D : 2 * D]])[None], pop, axis=0)
    act_hist = np.repeat(row[2 * D + A : 2 * D + 2 * A][None, None], pop, axis=0)
    rhea = RHEA(spec)
    base = rhea._base(rng)
    plans = rhea._mutate(np.repeat(base[None], pop, axis=0), rng)
    return obs_hist, act_hist, np.ascontiguousarray(plans, dtype=np.float64)


def reference_rollout(packed, obs_hist, act_hist, plans, term_target: int):
    pop, H, _ = plans.shape
    D = obs_hist.shape[2]
    states = np.empty((pop, H, D))
    rewards = np.empty((pop, H))
    term = np.zeros((pop, H), dtype=np.bool_)
    _ref_rollout_serial(obs_hist, act_hist, plans, packed.nodes, packed.value, packed.tree_start,
                        packed.depth, packed.target_start, False, D, term_target, states, rewards,
                        term)  # fmt: skip
    return states, rewards, term


def current_rollout(packed, obs_hist, act_hist, plans, term_target: int, lanes=None):
    D = obs_hist.shape[2]
    return trees.rollout(packed, obs_hist, act_hist, plans, False, D, term_target,
                         lanes=lanes)[:3]  # fmt: skip


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="*", default=["CartPole-v1", "LunarLander-v3"])
    p.add_argument("--rows", nargs="*", type=int, default=[2_000, 100_000])
    p.add_argument("--decisions", type=int, default=30, help="decisions per round and kernel")
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--lanes", type=int, default=0,
                   help="also time the current kernel at this block width (e.g. 16, the width "
                        "before SERIAL_LANES): column 'at N', ratio 'N/cur'")  # fmt: skip
    p.add_argument(
        "--ensemble",
        type=int,
        default=0,
        help="fit K extra trees per target instead of the faithful tree",
    )
    args = p.parse_args(argv)

    from fml.experiment.provenance import machine_report

    print(machine_report())
    print("ms per decision (100 plans x 40 steps through every tree), median of interleaved rounds")
    at = f"at {args.lanes}" if args.lanes else ""
    print(f"{'task':<16}{'rows':>8}{'trees':>6}{'nodes':>9}{'reference':>11}{'current':>9}"
          f"{'ratio':>7}{'identical':>10}" + (f"{at:>9}{f'{args.lanes}/cur':>8}" if at else ""))  # fmt: skip
    at_most = {}
    for task in args.tasks:
        for rows in args.rows:
            model, spec = fitted_model(task, rows, args.ensemble)
            packed = model.packed
            ref_packed = _ref_pack(model._fitted)
            term_target = model.obs_dim + 1 if model.learned_termination else -1
            rng = np.random.default_rng(rows)
            cases = [situation(model, spec, rng) for _ in range(args.decisions)]
            a = [reference_rollout(ref_packed, *c, term_target) for c in cases]
            b = [current_rollout(packed, *c, term_target) for c in cases]
            same = all(
                np.array_equal(x, y)
                for u, v in zip(a, b, strict=True)
                for x, y in zip(u, v, strict=True)
            )
            kernels = [("reference", reference_rollout, ref_packed, {}),
                       ("current", current_rollout, packed, {})]  # fmt: skip
            if args.lanes:
                kernels.append(("lanes", current_rollout, packed, {"lanes": args.lanes}))
                same &= all(
                    np.array_equal(x, y)
                    for c, v in zip(cases, b, strict=True)
                    for x, y in zip(
                        current_rollout(packed, *c, term_target, args.lanes), v, strict=True
                    )  # fmt: skip
                )
            times = {name: [] for name, *_ in kernels}
            for _ in range(args.rounds):
                for name, fn, pk, kw in kernels:
                    t0 = time.perf_counter()
                    for c in cases:
                        fn(pk, *c, term_target, **kw)
                    times[name].append((time.perf_counter() - t0) / len(cases))
            r, c = (float(np.median(times[k])) for k in ("reference", "current"))
            extra = ""
            if args.lanes:
                n = float(np.median(times["lanes"]))
                extra = f"{1e3 * n:>9.3f}{n / c:>8.2f}"
            print(f"{task:<16}{model.n:>8}{packed.target_start[-1]:>6}{packed.n_nodes:>9}"
                  f"{1e3 * r:>11.3f}{1e3 * c:>9.3f}{r / c:>7.2f}{str(same):>10}" + extra)  # fmt: skip
            if not same:
                print("outputs differ: the current kernel is wrong", file=sys.stderr)
                return 1
            if rows == max(args.rows):
                at_most[task] = r / c
    print(machine_report())
    print(f"rollout_speedup_{max(args.rows) // 1000}k={min(at_most.values()):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
