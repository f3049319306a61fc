"""What an ensemble's rollout costs: one exact tree, one extra tree, 5 extra trees through the
members' mean (``ensemble_rollout="mean"``, every member walked at every step) and 5 extra trees
with trajectory sampling (``"sample"``, each plan through one member), side by side in one run.

For each task a DFM agent of each kind learns ``--train-steps`` steps of the same seed; then the
same 100 plans x 40 steps (the paper's budget) are rolled out from its current window, the
kinds interleaved, best of ``--repeats`` timings of 20 rollouts each. Prints the machine, ms per
rollout and the ratio to the exact tree. Last line: ``sample_vs_mean=<largest ratio of sample to
mean over the tasks>`` (below 1: sampling is the cheaper).

    python benchmarks/ensemble_rollout.py [--train-steps 1500] [--repeats 7]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fml.agents import make_agent
from fml.envs import make_env

ET5 = {"regressor": "extra_trees", "regressor_params": {"n_estimators": 5}}
KINDS = {
    "exact tree": {},
    "1 extra tree": {"regressor": "extra_trees", "regressor_params": {"n_estimators": 1}},
    "5 extra trees, mean": ET5,
    "5 extra trees, sample": {**ET5, "ensemble_rollout": "sample"},
}


def main() -> None:
    from fml.experiment.provenance import machine_report

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train-steps", type=int, default=1500)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--tasks", default="CartPole-v1,Pendulum-v1")
    args = ap.parse_args()
    print(machine_report())
    worst = 0.0
    for task in args.tasks.split(","):
        agents = {}
        for name, params in KINDS.items():
            env = make_env(task, seed=0)
            agent = make_agent("dfm", env, 0, {**params, "fit_threads": 1})
            env.reset(seed=0)
            agents[name] = agent.learn(args.train_steps)
        plans = next(iter(agents.values())).spec.sample(np.random.default_rng(0), (100, 40))
        best = dict.fromkeys(KINDS, np.inf)
        for _ in range(args.repeats):  # interleaved: each repeat times every kind once
            for name, agent in agents.items():
                hist = agent.history()
                agent.model.rollout(hist, plans)  # compiled, warm
                t0 = time.perf_counter()
                for _ in range(20):
                    agent.model.rollout(hist, plans)
                best[name] = min(best[name], (time.perf_counter() - t0) / 20)
        base = best["exact tree"]
        for name, sec in best.items():
            print(f"{task:14s} {name:24s} {1000 * sec:7.2f} ms per 100x40 rollout "
                  f"({sec / base:4.1f}x the exact tree)")  # fmt: skip
        worst = max(worst, best["5 extra trees, sample"] / best["5 extra trees, mean"])
    print(f"sample_vs_mean={worst:.2f}")


if __name__ == "__main__":
    main()
