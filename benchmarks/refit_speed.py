"""Refit speed: scikit-learn's DecisionTreeRegressor vs fml's exact builder, side by side.

For 5 targets (CartPole: 4 state dims + reward) and 9 targets (LunarLander: 8 + reward) at
10k / 50k / 100k rows of random-play data with the faithful model's inputs, times one refit of all
targets with sklearn sequential, sklearn over 2 threads, and the exact builder on 1 and 2 threads
(fresh sorted inputs each time), checks that every tree is identical, and estimates the total
refit time of a faithful 100,000-step CartPole run (a refit every 100 steps plus one per episode
end, ~1,250 refits, cost taken as linear in rows between the measured sizes).
Last line: ``refit_speedup_100k=<sklearn sequential / exact 1 thread, 5 targets, 100k rows>``.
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
from fml.models import DecomposedForwardModel, ModelConfig
from fml.models.cart import SortedInputs, build_tree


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


def sklearn_fit(X, Y, threads):
    def one(j):
        return DecisionTreeRegressor(random_state=j).fit(X, Y[:, j])

    if threads == 1:
        return [one(j) for j in range(Y.shape[1])]
    with ThreadPoolExecutor(threads) as pool:
        return list(pool.map(one, range(Y.shape[1])))


def exact_fit(X, Y, threads):
    inputs = SortedInputs()
    inputs.update(X)

    def one(j):
        return build_tree(inputs, Y[:, j], j)

    if threads == 1:
        return [one(j) for j in range(Y.shape[1])]
    with ThreadPoolExecutor(threads) as pool:
        return list(pool.map(one, range(Y.shape[1])))


def same(a, b) -> bool:
    ta, tb = a.tree_, b.tree_
    return ta.node_count == tb.node_count and all(
        np.array_equal(getattr(ta, k), getattr(tb, k))
        for k in ("children_left", "children_right", "feature", "threshold", "value")
    )


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", nargs="*", type=int, default=[10_000, 50_000, 100_000])
    args = p.parse_args(argv)
    exact_fit(*random_play("CartPole-v1", 500), 1)  # compile (cached after the first run)
    print(f"{'task':<16}{'targets':>8}{'rows':>8}{'sk seq':>9}{'sk 2thr':>9}{'exact 1':>9}"
          f"{'exact 2':>9}{'speedup':>9}{'identical':>11}")  # fmt: skip
    per_size = {}
    for task in ("CartPole-v1", "LunarLander-v3"):
        X_all, Y_all = random_play(task, max(args.sizes))
        for n in args.sizes:
            X, Y = X_all[:n], Y_all[:n]
            times = {}
            fits = {}
            for name, fn, th in [("sk1", sklearn_fit, 1), ("sk2", sklearn_fit, 2),
                                 ("ex1", exact_fit, 1), ("ex2", exact_fit, 2)]:  # fmt: skip
                t0 = time.perf_counter()
                fits[name] = fn(X, Y, th)
                times[name] = time.perf_counter() - t0
            ident = sum(same(a, b) for a, b in zip(fits["ex1"], fits["sk1"], strict=True))
            speed = times["sk1"] / times["ex1"]
            if task == "CartPole-v1":
                per_size[n] = times
            print(f"{task:<16}{Y.shape[1]:>8}{n:>8}{times['sk1']:>9.2f}{times['sk2']:>9.2f}"
                  f"{times['ex1']:>9.2f}{times['ex2']:>9.2f}{speed:>8.2f}x{ident:>6}/{Y.shape[1]}")  # fmt: skip
    if 100_000 in per_size:
        # refits at 100, 200, ..., 100k rows plus ~250 at episode ends: ~1,250 refits whose cost
        # grows about linearly with rows: total ~ 1,250 x cost(100k) / 2
        for name in ("sk1", "ex1", "ex2"):
            est = 1250 * per_size[100_000][name] / 2 / 60
            print(
                f"estimated refit time of a faithful 100k-step CartPole run, {name}: {est:.0f} min"
            )
        print(f"refit_speedup_100k={per_size[100_000]['sk1'] / per_size[100_000]['ex1']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
