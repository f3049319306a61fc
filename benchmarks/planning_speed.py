"""Planning speed: sklearn ``predict`` per horizon step (the original's way) vs the compiled path.

On CartPole-v1 and Pendulum-v1 with the paper's budget (RHEA, 100 plans x 40 steps), one DFM agent
is trained briefly; then the same fitted model plans the same decisions both ways, interleaved in
one run. Prints decisions/s of each and their ratio, then refit times at 10k/50k/100k rows of random
play (1 and 2 fit threads). Last line: ``planning_speedup=<smallest ratio over the tasks>``.

    python benchmarks/planning_speed.py [--train-steps 2000] [--decisions 200]
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace

import numpy as np

from fml.agents import make_agent
from fml.envs import make_env
from fml.models import DecomposedForwardModel


def trained_agent(task: str, steps: int):
    env = make_env(task, seed=0)
    agent = make_agent("dfm", env, 0)
    env.reset(seed=0)
    agent.learn(steps)
    return agent


def time_decisions(agent, packed, n: int, seed: int, threads: int = 1) -> float:
    """Seconds per decision for ``n`` decisions with ``packed`` (None = sklearn predict)."""
    model = agent.model
    saved, saved_cfg = model.packed, model.config
    model.packed = packed
    model.config = replace(saved_cfg, rollout_threads=threads)
    rng = np.random.default_rng(seed)
    hist = agent.history()
    agent.planner.reset()
    t0 = time.perf_counter()
    for _ in range(n):
        agent.planner.plan(model, hist, rng)
    dt = time.perf_counter() - t0
    model.packed, model.config = saved, saved_cfg
    return dt / n


def refit_times(task: str, sizes, threads_list) -> list[tuple[int, int, float]]:
    env = make_env(task, seed=0)
    agent = make_agent("random", env, 0)
    cfg = make_agent("dfm", make_env(task), 0).config.model
    model = DecomposedForwardModel(agent.obs_dim, agent.spec.act_dim, cfg, np.random.default_rng(0))
    obs, _ = env.reset(seed=0)
    prev = obs
    rows = []
    for n in sorted(sizes):
        while model.n < n:
            a = agent.act(obs)
            nxt, r, term, trunc, _ = env.step(agent.spec.to_env(a))
            x = np.concatenate([prev, obs, np.zeros(agent.spec.act_dim), a])
            model.add(x, obs, nxt, r, term, term or trunc)
            prev, obs = obs, nxt
            if term or trunc:
                obs, _ = env.reset()
                prev = obs
        for th in threads_list:
            model.config = replace(cfg, fit_threads=th)
            t0 = time.perf_counter()
            model.fit()
            rows.append((n, th, time.perf_counter() - t0))
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="*", default=["CartPole-v1", "Pendulum-v1"])
    p.add_argument("--train-steps", type=int, default=2000)
    p.add_argument("--decisions", type=int, default=200, help="compiled decisions per round")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--refit-sizes", nargs="*", type=int, default=[10_000, 50_000, 100_000])
    args = p.parse_args(argv)

    from fml.experiment.provenance import machine_report

    print(machine_report())
    print(
        "decisions per second, same fitted model, same planner (RHEA 100 x 40), interleaved rounds"
    )
    print(f"{'task':<14}{'rows':>7}{'sklearn':>10}{'compiled':>10}{'ratio':>8}"
          f"{'compiled 2 thr':>16}{'ratio':>8}{'ms/decision':>13}{'ns/model step':>15}")  # fmt: skip
    ratios = []
    for task in args.tasks:
        agent = trained_agent(task, args.train_steps)
        packed = agent.model.packed
        time_decisions(agent, packed, 5, 0)  # warm the compiled path (cached after first run)
        time_decisions(agent, packed, 5, 0, threads=2)
        slow, fast, fast2 = [], [], []
        n_slow = max(2, args.decisions // 40)
        for r in range(args.rounds):  # interleaved rounds, medians
            slow.append(time_decisions(agent, None, n_slow, r))
            fast.append(time_decisions(agent, packed, args.decisions, r))
            fast2.append(time_decisions(agent, packed, args.decisions, r, threads=2))
        s, f, f2 = (float(np.median(x)) for x in (slow, fast, fast2))
        ratios.append(s / f)
        steps = agent.planner.budget  # model steps per decision (population x horizon)
        print(f"{task:<14}{agent.model.n:>7}{1 / s:>10.1f}{1 / f:>10.1f}{s / f:>8.1f}"
              f"{1 / f2:>16.1f}{s / f2:>8.1f}{1e3 * f:>13.3f}{1e9 * f / steps:>15.1f}")  # fmt: skip

    print(
        "\nrefit of all regressors from scratch (random-play data, the model's default exact builder):"
    )
    print(f"{'task':<14}{'rows':>8}{'threads':>9}{'seconds':>9}")
    for task in args.tasks:
        for n, th, dt in refit_times(task, args.refit_sizes, (1, 2)):
            print(f"{task:<14}{n:>8}{th:>9}{dt:>9.2f}")
    print("ms/decision and ns/model step: the compiled path on one thread (a model step is one")
    print("plan x one horizon step through every tree of the model)")
    print(machine_report())
    print("planning_speedup is the single-thread compiled path against sklearn predict")
    print(f"planning_speedup={min(ratios):.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
