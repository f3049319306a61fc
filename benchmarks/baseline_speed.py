"""Baseline overheads: the lean DQN (multi-tensor soft target update over cached parameter lists)
against SB3's own ``_on_step``, side by side in one run, with the same episodes checked.

    python benchmarks/baseline_speed.py [--steps 3000] [--repeats 3]

Prints the machine, seconds per run of each variant (median of repeats, interleaved) and the
ratio; last line ``dqn_lean_speedup=<ratio>``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import pandas as pd

import fml  # noqa: F401  (the CPU pin first)
from fml.agents.dqn import OriginalDQN
from fml.experiment.train import prepare, run


def one(lean: bool, steps: int) -> tuple[float, pd.DataFrame]:
    OriginalDQN.lean = lean
    t0 = time.perf_counter()
    episodes = run(prepare("dqn", "CartPole-v1", steps, 0)).episodes
    return time.perf_counter() - t0, episodes


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load {os.getloadavg()[0]:.2f}, {time.strftime('%Y-%m-%d %H:%M')}")  # fmt: skip
    one(True, 200)  # warm up imports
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
    print(f"dqn_lean_speedup={sb3 / lean:.2f}")


if __name__ == "__main__":
    main()
