"""The true simulator's rollout, side by side: every plan stepped at once (the batched step of
CartPole, the Pendulum and the Acrobots, ``fml.models.simulator.BATCHED``) against plan by plan through
gymnasium's own ``step``, on the same start states and plans (checked equal here as well as in
``tests/test_simulator.py``).

    python benchmarks/simulator_speed.py [--pop 100] [--horizon 40] [--rounds 5]

Prints the machine and, per task, the median ms per rollout of each and their ratio. A
planner's decision on the true simulator is one or more such rollouts (RHEA at the faithful
budget: one of 100 plans x 40 steps).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import fml  # noqa: F401  (the CPU pin first)
from fml.experiment.provenance import machine_report
from fml.models.simulator import BATCHED, SimulatorModel
from fml.types import History


def case(task: str, pop: int, horizon: int, rng: np.random.Generator):
    """Start observations ``(pop, obs_dim)`` and plans ``(pop, horizon, 1)`` for ``task``."""
    if task == "Pendulum-v1":
        t = rng.uniform(-np.pi, np.pi, pop)
        obs = np.stack([np.cos(t), np.sin(t), rng.uniform(-8, 8, pop)], axis=1)
        plans = rng.uniform(-2.0, 2.0, size=(pop, horizon, 1))
    elif task == "CartPole-v1":
        obs = rng.uniform(-0.05, 0.05, (pop, 4))
        plans = rng.integers(0, 2, size=(pop, horizon, 1)).astype(float)
    else:  # the Acrobots, hanging near the bottom with some swing
        t1, t2 = rng.uniform(-0.5, 0.5, (2, pop))
        obs = np.stack([np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2),
                        rng.uniform(-1, 1, pop), rng.uniform(-2, 2, pop)], axis=1)  # fmt: skip
        plans = rng.integers(0, 3, size=(pop, horizon, 1)).astype(float)
    obs = obs.astype(np.float32).astype(np.float64)
    return History(obs[:, None, :], np.zeros((pop, 0, 1))), plans


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pop", type=int, default=100)
    ap.add_argument("--horizon", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args(argv)
    print(machine_report())
    print(f"{args.pop} plans x {args.horizon} steps; median of {args.rounds} interleaved rounds")
    print(f"{'task':<22}{'plan by plan ms':>17}{'batched ms':>12}{'speedup':>9}")
    rng = np.random.default_rng(0)
    for task in BATCHED:
        fast, slow = SimulatorModel(task), SimulatorModel(task, batched=False)
        hist, plans = case(task, args.pop, args.horizon, rng)
        a, b = fast.rollout(hist, plans), slow.rollout(hist, plans)
        assert np.array_equal(a.states, b.states) and np.array_equal(a.rewards, b.rewards)
        times: dict[str, list[float]] = {"slow": [], "fast": []}
        for _ in range(args.rounds):
            for name, model in (("slow", slow), ("fast", fast)):
                t0 = time.perf_counter()
                model.rollout(hist, plans)
                times[name].append(1e3 * (time.perf_counter() - t0))
        s, f = statistics.median(times["slow"]), statistics.median(times["fast"])
        print(f"{task:<22}{s:>17.2f}{f:>12.3f}{s / f:>8.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
