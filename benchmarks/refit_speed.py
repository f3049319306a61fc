"""Refit speed: scikit-learn's DecisionTreeRegressor vs fml's exact builder, side by side.

For 5 targets (CartPole: 4 state dims + reward) and 9 targets (LunarLander: 8 + reward) at
10k / 50k / 100k rows of random-play data with the faithful model's inputs, times one refit of all
targets with sklearn sequential, sklearn over 2 threads, and fml's builder (``cart.build_tree``)
with ``order="strict"`` (the default) on 1 and 2 threads (sklearn estimators made from the grown
arrays included; ``grow 1``: the arrays alone, as the agent refits, packing them straight for its
kernels), ``"free"`` (a diagnostic: stop tests
within rounding decided by our own rounding) and ``"replay"`` on 1 thread (fresh sorted inputs
each time). Agreement with sklearn: trees with identical structure, thresholds, counts and values
(``strict``/``free``), trees identical in every field including impurity (``replay``), and the
share of identical predictions on perturbed rows (``free``; the others are identical by
construction).
Estimates the total refit time of a faithful 100,000-step CartPole run (a refit 100 steps after
the last one and one per episode end: 1,078 refits in the seed-0 run; cost taken as linear in rows
up to 100k).
``--real-steps N`` adds the rows of an N-step DFM CartPole run (refit=growing, seed 0): real
trees cost more than random-play ones (see docs/dfm-agent.md).

Incremental refits: at each size, all targets are grown on ``n`` rows, then refitted after 100
new rows in full and from the previous trees (``grow_tree(previous=...)``), interleaved, median
of 3 rounds, the trees checked equal; ``--checkpoint PATH`` adds the rows of a run's checkpoint
(e.g. a paper-sweep DFM run's, ``results/paper/.checkpoints/*``: real-run rows).
Last lines: ``incremental_vs_full_100k=<full / incremental, CartPole random play, 100k rows>``,
``refit_speedup_100k=<sklearn sequential / strict 1 thread, 5 targets, 100k rows>``.
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from sklearn.tree import DecisionTreeRegressor

from fml.agents import make_agent
from fml.envs import make_env
from fml.experiment.train import prepare, run
from fml.models import DecomposedForwardModel, ModelConfig
from fml.models.cart import SortedInputs, build_tree, grow_tree


def random_play(task: str, rows: int) -> tuple[np.ndarray, np.ndarray]:
    env = make_env(task, seed=0)
    agent = make_agent("random", env, 0)
    model = DecomposedForwardModel(
        agent.obs_dim, agent.spec.act_dim, ModelConfig(), np.random.default_rng(0)
    )
    obs, _ = env.reset(seed=0)
    prev = obs
    while model.n < rows:
        a = agent.act(obs)
        nxt, r, term, trunc, _ = env.step(agent.spec.to_env(a))
        model.add(np.concatenate([prev, obs, np.zeros(agent.spec.act_dim), a]), obs, nxt, r, term,
                  term or trunc)  # fmt: skip
        prev, obs = (obs, nxt) if not (term or trunc) else (None, None)
        if term or trunc:
            obs, _ = env.reset()
            prev = obs
    return model.X.copy(), model.Y.copy()


def dfm_run(task: str, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """The model data of a faithful DFM run (seed 0) with ``refit=growing`` (fewer refits, so
    the data comes faster; the trees are the faithful model's)."""
    res = run(prepare("dfm", task, steps, 0, {"refit": "growing", "fit_threads": 1}),
              keep_agent=True)  # fmt: skip
    model = res.agent.model
    return model.X.copy(), model.Y.copy()


def checkpoint_rows(path: str) -> tuple[str, np.ndarray, np.ndarray]:
    """The task and the model rows of a DFM run's checkpoint."""
    from pathlib import Path

    from fml.experiment import checkpoint as ck

    found = ck.latest(Path(path)) if Path(path).is_dir() else (Path(path), *ck.read(Path(path)))
    if found is None:
        raise SystemExit(f"no checkpoint in {path}")
    _, header, payload = found
    task = header["run_id"].split("__")[0]  # (run ids start with the task)
    state = ck.loads(payload, make_env(task))
    agents = [v for v in (state.values() if isinstance(state, dict) else [state])
              if hasattr(v, "model")]  # fmt: skip
    model = agents[0].model
    return task, model.X.copy(), model.Y.copy()


def incremental_refit(X, Y, n, rounds=3):
    """Seconds of a refit of every target after 100 new rows (``n`` to ``n + 100``): in full and
    from the previous trees (median of interleaved rounds), the share of nodes reused."""
    old_inputs = SortedInputs()
    old_inputs.update(X[:n])
    old = [grow_tree(old_inputs, Y[:n, j], j, reusable=True) for j in range(Y.shape[1])]
    inputs = SortedInputs()
    inputs.update(X[: n + 100])
    full_t, inc_t = [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        full = [grow_tree(inputs, Y[: n + 100, j], j) for j in range(Y.shape[1])]
        t1 = time.perf_counter()
        inc = [grow_tree(inputs, Y[: n + 100, j], j, previous=old[j], reusable=True)
               for j in range(Y.shape[1])]  # fmt: skip
        t2 = time.perf_counter()
        full_t.append(t1 - t0)
        inc_t.append(t2 - t1)
    for a, b in zip(full, inc, strict=True):
        for k in ("left", "feature", "threshold", "n_node_samples", "value"):
            assert np.array_equal(getattr(a, k), getattr(b, k)), "incremental != full"
    reused = sum(t.reused for t in inc) / sum(t.node_count for t in inc)
    return float(np.median(full_t)), float(np.median(inc_t)), reused


def sklearn_fit(X, Y, threads):
    def one(j):
        return DecisionTreeRegressor(random_state=j).fit(X, Y[:, j])

    if threads == 1:
        return [one(j) for j in range(Y.shape[1])]
    with ThreadPoolExecutor(threads) as pool:
        return list(pool.map(one, range(Y.shape[1])))


def exact_fit(X, Y, threads, order="strict", grow_only=False):
    inputs = SortedInputs()
    inputs.update(X)

    def one(j):
        if grow_only:
            return grow_tree(inputs, Y[:, j], j, order=order)
        return build_tree(inputs, Y[:, j], j, order=order)

    if threads == 1:
        return [one(j) for j in range(Y.shape[1])]
    with ThreadPoolExecutor(threads) as pool:
        return list(pool.map(one, range(Y.shape[1])))


STRUCTURE = ("children_left", "children_right", "feature", "threshold", "value", "n_node_samples")


def same(a, b, fields=STRUCTURE) -> bool:
    ta, tb = a.tree_, b.tree_
    return ta.node_count == tb.node_count and all(
        np.array_equal(getattr(ta, k), getattr(tb, k)) for k in fields
    )


BUILDERS = [  # name, function, threads, order
    ("sk seq", sklearn_fit, 1, None),
    ("sk 2thr", sklearn_fit, 2, None),
    ("strict 1", exact_fit, 1, "strict"),
    ("strict 2", exact_fit, 2, "strict"),
    ("grow 1", lambda X, Y, th, order: exact_fit(X, Y, th, order, grow_only=True), 1, "strict"),
    ("free 1", exact_fit, 1, "free"),
    ("replay 1", exact_fit, 1, "replay"),
]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", nargs="*", type=int, default=[10_000, 50_000, 100_000])
    p.add_argument("--tasks", nargs="*", default=["CartPole-v1", "LunarLander-v3"])
    p.add_argument("--real-steps", type=int, default=0,
                   help="also time the data of a DFM CartPole run of this many steps (its rows)")  # fmt: skip
    p.add_argument("--incremental-only", action="store_true",
                   help="only the incremental-refit section (no builder comparison)")  # fmt: skip
    p.add_argument("--checkpoint", action="append", default=[],
                   help="also time incremental refits on the rows of this run checkpoint")  # fmt: skip
    args = p.parse_args(argv)
    from fml.experiment.provenance import machine_report

    print(machine_report())
    for order in ("strict", "replay"):  # compile (cached after the first run)
        exact_fit(*random_play("CartPole-v1", 500), 1, order)
    head = "".join(f"{b[0]:>10}" for b in BUILDERS)
    print(f"{'task':<16}{'targets':>8}{'rows':>8}{head}{'speedup':>9}"
          f"{'strict':>8}{'free':>7}{'replay':>7}{'free pred':>10}")  # fmt: skip
    per_size = {}
    datasets = [(task, lambda t=task: random_play(t, max(args.sizes)), args.sizes)
                for task in args.tasks]  # fmt: skip
    if args.incremental_only:
        datasets = []
    elif args.real_steps:
        datasets.append(("CartPole DFM run", lambda: dfm_run("CartPole-v1", args.real_steps),
                         [args.real_steps]))  # fmt: skip
    for task, make_data, sizes in datasets:
        X_all, Y_all = make_data()
        for n in sizes:
            X, Y = X_all[:n], Y_all[:n]
            times, fits = {}, {}
            for name, fn, th, order in BUILDERS:
                t0 = time.perf_counter()
                fits[name] = fn(X, Y, th) if order is None else fn(X, Y, th, order)
                times[name] = time.perf_counter() - t0
            k = Y.shape[1]
            ref = fits["sk seq"]
            free = sum(same(a, b) for a, b in zip(fits["free 1"], ref, strict=True))
            strict = sum(same(a, b) for a, b in zip(fits["strict 1"], ref, strict=True))
            replay = sum(
                same(a, b, STRUCTURE + ("impurity",))
                for a, b in zip(fits["replay 1"], ref, strict=True)
            )
            rows = X[: min(n, 5000)] + np.random.default_rng(1).normal(
                0, 0.01, (min(n, 5000), X.shape[1])
            )
            pred = np.mean([np.mean(a.predict(rows) == b.predict(rows))
                            for a, b in zip(fits["free 1"], ref, strict=True)])  # fmt: skip
            speed = times["sk seq"] / times["strict 1"]
            if task == "CartPole-v1":
                per_size[n] = times
            cells = "".join(f"{times[b[0]]:>10.2f}" for b in BUILDERS)
            print(f"{task:<16}{k:>8}{n:>8}{cells}{speed:>8.2f}x{strict:>5}/{k:<2}{free:>4}/{k:<2}"
                  f"{replay:>4}/{k:<2}{pred:>10.4f}", flush=True)  # fmt: skip
    print("\nincremental refits: 100 new rows, all targets, one thread (s; trees checked equal)")
    print(f"{'rows of':<26}{'targets':>8}{'rows':>8}{'full':>8}{'incr.':>8}{'ratio':>7}"
          f"{'reused':>8}")  # fmt: skip
    inc_ratio = {}
    inc_sets = [(f"{task} random play", lambda t=task: random_play(t, max(args.sizes) + 100),
                 args.sizes) for task in args.tasks]  # fmt: skip
    for path in args.checkpoint:
        task, Xc, Yc = checkpoint_rows(path)
        sizes = [s_ for s_ in args.sizes if s_ + 100 <= Xc.shape[0]] or [Xc.shape[0] - 100]
        inc_sets.append((f"{task} run", lambda a=(Xc, Yc): a, sizes))
    for label, make_data, sizes in inc_sets:
        X_all, Y_all = make_data()
        for n in sizes:
            full_s, inc_s, reused = incremental_refit(X_all, Y_all, n)
            if label == "CartPole-v1 random play":
                inc_ratio[n] = full_s / inc_s
            print(f"{label:<26}{Y_all.shape[1]:>8}{n:>8}{full_s:>8.2f}{inc_s:>8.2f}"
                  f"{full_s / inc_s:>7.2f}{reused:>8.2f}", flush=True)  # fmt: skip
    if 100_000 in per_size:
        t = per_size[100_000]["strict 1"]
        print(f"default builder at 100k rows, one thread: {t:.2f} s a refit of 5 trees "
              f"({1e3 * t / 5:.0f} ms a tree, {1e9 * t / 5 / 100_000:.0f} ns a row and tree)")  # fmt: skip
        print(machine_report())
        # ~1,080 refits (1,078 in the seed-0 run) spread over 0..100k rows, whose cost grows
        # about linearly with rows: total ~ 1,080 x cost(100k) / 2
        for name in ("sk seq", "strict 1", "strict 2", "grow 1", "replay 1"):
            est = 1080 * per_size[100_000][name] / 2 / 60
            print(
                f"estimated refit time of a faithful 100k-step CartPole run, {name}: {est:.0f} min"
            )
    if 100_000 in inc_ratio:
        print(f"incremental_vs_full_100k={inc_ratio[100_000]:.2f}")
    if 100_000 in per_size:
        print(
            f"refit_speedup_100k={per_size[100_000]['sk seq'] / per_size[100_000]['strict 1']:.2f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
