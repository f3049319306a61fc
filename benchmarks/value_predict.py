"""The fitted value's predict, side by side: sklearn's ``ExtraTreesRegressor.predict`` against the
compiled tree kernels (``fml.models.trees``) that :class:`fml.models.value.FittedValue` now
predicts through, on the same fitted forest and the same states (equal to the last bit; checked
here as well as in ``tests/test_shaped.py``).

    python benchmarks/value_predict.py [--rows 5000] [--batch 100] [--members 20] [--calls 300] [--iterations 5]

A planner asks for the value of each plan's end state once per decision (``--batch``: the
population), so the per-call time is the value's cost per decision. The value is fitted on
random-play CartPole transitions (``--rows``), ``--iterations`` fitted-value iterations (the
first alone fits a constant on CartPole, whose reward is 1 at every step). Prints the machine,
ms per call for each implementation and their ratio.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import fml  # noqa: F401  (the CPU pin first)
from fml.experiment.provenance import machine_report
from fml.models import trees
from fml.models.value import FittedValue, ValueConfig


def transitions(rows: int, members: int, iterations: int, seed: int = 0) -> FittedValue:
    """A value (not yet fitted) holding ``rows`` random-play CartPole transitions."""
    env = gym.make("CartPole-v1")
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    config = ValueConfig(0.9, members, iterations_per_fit=iterations)
    v = FittedValue(env.observation_space.shape[0], config, seed=seed)
    for _ in range(rows):
        nxt, r, term, trunc, _ = env.step(int(rng.integers(2)))
        v.add(obs, float(r), nxt, bool(term))
        obs = env.reset()[0] if term or trunc else nxt
    return v


def per_call(f, states: np.ndarray, calls: int) -> float:
    """Milliseconds per call of ``f(states)`` over ``calls`` calls, after one to warm up."""
    f(states)  # warm up (numba's cache load, sklearn's first call)
    t0 = time.perf_counter()
    for _ in range(calls):
        f(states)
    return (time.perf_counter() - t0) / calls * 1e3


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", type=int, default=5000)
    ap.add_argument("--batch", type=int, default=100)
    ap.add_argument("--members", type=int, default=20)
    ap.add_argument("--calls", type=int, default=300)
    ap.add_argument("--iterations", type=int, default=5)
    args = ap.parse_args(argv)
    print(machine_report())
    v = transitions(args.rows, args.members, args.iterations)
    v.fit()
    states = v._S2[np.random.default_rng(1).integers(0, v.n, args.batch)]
    packed = trees.pack([v.model])
    assert np.array_equal(v.model.predict(states), trees.predict(packed, states)[:, 0])
    sk = per_call(v.model.predict, states, args.calls)
    fast = per_call(lambda s: trees.predict(packed, s)[:, 0], states, args.calls)
    nodes = packed.n_nodes
    print(f"value: {args.members} extra trees, {nodes} nodes, fitted on {args.rows} transitions"
          f" ({args.iterations} iterations);"
          f" {args.batch} states per call, {args.calls} calls")  # fmt: skip
    print(f"{'sklearn predict':<18}{sk:>9.3f} ms/call")
    print(f"{'compiled (fml)':<18}{fast:>9.3f} ms/call")
    print(f"speedup {sk / fast:.1f}x (identical predictions)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
