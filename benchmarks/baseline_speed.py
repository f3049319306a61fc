"""Baseline overheads, each against the code it replaced, side by side in one run, with the same
episodes checked:

- the lean DQN (multi-tensor soft target update over cached parameter lists) against SB3's own
  ``_on_step``;
- Adam on torch's multi-tensor ("foreach") path (``fml.agents.torch_utils.multi_tensor``, every
  baseline) against torch's CPU default, the per-tensor Python loop: on NAF (Pendulum-v1),
  Sarsa (CartPole-v1) and DQN (CartPole-v1);
- the lean paths (``fml.agents.torch_utils.LEAN``: Boltzmann sampling without ``rng.choice``'s
  checks, SB3 policies' mode switches without torch's recursive walk, ``zero_grad`` without its
  wrappers) against the same code with them off, on every torch baseline (``--lean-only``: this
  section alone).

    python benchmarks/baseline_speed.py [--steps 3000] [--repeats 3] [--lean-only]

Prints the machine, seconds per run of each variant (median of repeats, interleaved) and the
ratios; last lines ``dqn_lean_speedup=<ratio>``, ``multi_tensor_speedup=<smallest ratio>`` and
``lean_speedup=<smallest ratio>``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import pandas as pd

import fml  # noqa: F401  (the CPU pin first)
from fml.agents import torch_utils
from fml.agents.dqn import OriginalDQN
from fml.experiment.train import prepare, run


def one(lean: bool, steps: int, agent: str = "dqn", task: str = "CartPole-v1",
        multi: bool = True) -> tuple[float, pd.DataFrame]:  # fmt: skip
    OriginalDQN.lean = lean
    torch_utils.MULTI_TENSOR = multi
    t0 = time.perf_counter()
    episodes = run(prepare(agent, task, steps, 0)).episodes
    return time.perf_counter() - t0, episodes


LEAN_CASES = (("dqn", "CartPole-v1"), ("sarsa", "CartPole-v1"), ("naf", "Pendulum-v1"),
              ("ppo", "CartPole-v1"), ("sac", "Pendulum-v1"))  # fmt: skip


def lean_section(steps: int, repeats: int) -> float:
    """Each torch baseline with :data:`fml.agents.torch_utils.LEAN` off and on, interleaved;
    returns the smallest ratio (off / on)."""
    ratios = []
    for agent, task in LEAN_CASES:
        t: dict[bool, list[float]] = {True: [], False: []}
        eps = {}
        n = steps if agent != "sac" else max(steps // 4, 300)  # SAC: ~10x the time a step
        for _ in range(repeats):
            for lean in (False, True):
                torch_utils.LEAN = lean
                secs, eps[lean] = one(True, n, agent, task)
                t[lean].append(secs)
        torch_utils.LEAN = True
        pd.testing.assert_frame_equal(eps[True], eps[False])
        off, on = float(np.median(t[False])), float(np.median(t[True]))
        ratios.append(off / on)
        print(f"{agent} {task} {n} steps: lean off {off:.2f}s, on {on:.2f}s, ratio "
              f"{off / on:.2f} (same episodes)")  # fmt: skip
    return min(ratios)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--lean-only", action="store_true", help="only the lean paths' section")
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load {os.getloadavg()[0]:.2f}, {time.strftime('%Y-%m-%d %H:%M')}")  # fmt: skip
    one(True, 200)  # warm up imports
    if args.lean_only:
        print(f"lean_speedup={lean_section(args.steps, args.repeats):.2f}")
        return
    times: dict[bool, list[float]] = {True: [], False: []}
    tables = {}
    for _ in range(args.repeats):
        for lean in (False, True):
            secs, tables[lean] = one(lean, args.steps)
            times[lean].append(secs)
    pd.testing.assert_frame_equal(tables[True], tables[False])
    sb3, lean = float(np.median(times[False])), float(np.median(times[True]))
    print(f"dqn CartPole {args.steps} steps: SB3 _on_step {sb3:.2f}s, lean {lean:.2f}s "
          "(same episodes)")  # fmt: skip
    ratios = []
    for agent, task in (("naf", "Pendulum-v1"), ("sarsa", "CartPole-v1"), ("dqn", "CartPole-v1")):
        t: dict[bool, list[float]] = {True: [], False: []}
        eps = {}
        for _ in range(args.repeats):
            for multi in (False, True):
                secs, eps[multi] = one(True, args.steps, agent, task, multi)
                t[multi].append(secs)
        pd.testing.assert_frame_equal(eps[True], eps[False])
        single, foreach = float(np.median(t[False])), float(np.median(t[True]))
        ratios.append(single / foreach)
        print(f"{agent} {task} {args.steps} steps: Adam per-tensor {single:.2f}s, multi-tensor "
              f"{foreach:.2f}s, ratio {single / foreach:.2f} (same episodes)")  # fmt: skip
    torch_utils.MULTI_TENSOR = True
    print(f"dqn_lean_speedup={sb3 / lean:.2f}")
    print(f"multi_tensor_speedup={min(ratios):.2f}")
    print(f"lean_speedup={lean_section(args.steps, args.repeats):.2f}")


if __name__ == "__main__":
    main()
