"""Where a baseline's time goes: each torch baseline (and CEM) profiled over a short run, its
exclusive time per step grouped by where the code lives.

    python benchmarks/baseline_profile.py [--steps 5000] [--agents dqn,sarsa,...] [--top 8]

Groups (by the file or builtin each profiled function belongs to): *torch kernels* (torch's
compiled ops: the algorithm's arithmetic, forward, backward, optimizer math), *nn.Module
Python* (module calls, ``train()`` walks, attribute lookups), *optimizer Python* (torch.optim's
wrappers around the kernels), *SB3 Python* (stable-baselines3's collection loop, buffers,
policies, logger), *environment* (gymnasium and its wrappers), *numpy*, *fml* (our agents,
recorder and protocol) and *other*. The per-step costs of these agents do not grow with the run
(fixed networks, constant-time replay sampling), so a few thousand steps after learning starts
stand for a 100k run; SAC runs a quarter of the steps (it costs ~10x a step). cProfile's own
overhead inflates the Python groups against the kernels: read the shares as an upper bound on
what removing Python could save. Also prints each run's unprofiled wall time per step, and the
``--top`` functions by exclusive time.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import platform
import pstats
import time

import fml  # noqa: F401  (the CPU pin first)
from fml.experiment.train import prepare, run

CASES = {
    "dqn": "CartPole-v1",
    "sarsa": "CartPole-v1",
    "cem": "CartPole-v1",
    "naf": "Pendulum-v1",
    "ppo": "CartPole-v1",
    "sac": "Pendulum-v1",
}

GROUPS = ("torch kernels", "nn.Module Python", "optimizer Python", "SB3 Python", "environment",
          "numpy", "fml", "other")  # fmt: skip


def group_of(filename: str, name: str) -> str:
    """The group of one profiled function (``filename``, ``name`` as pstats keys them)."""
    if filename == "~":  # a builtin: name like "<built-in method torch.relu>"
        if "torch" in name:
            return "torch kernels"
        if "numpy" in name or "ufunc" in name:
            return "numpy"
        return "other"
    f = filename.replace(os.sep, "/")
    if "/torch/nn/" in f:
        return "nn.Module Python"
    if "/torch/optim/" in f:
        return "optimizer Python"
    if "/torch/" in f:
        return "torch kernels" if "autograd" in f else "other"
    if "/stable_baselines3/" in f:
        return "SB3 Python"
    if "/gymnasium/" in f or "/mujoco/" in f or "/Box2D/" in f:
        return "environment"
    if "/numpy/" in f:
        return "numpy"
    if "/fml/" in f:
        return "fml"
    return "other"


def profile(agent: str, task: str, steps: int, top: int) -> None:
    run(prepare(agent, task, 300, 0))  # warm up imports and kernels
    t0 = time.perf_counter()
    run(prepare(agent, task, steps, 0))
    plain = time.perf_counter() - t0
    prof = cProfile.Profile()
    prof.enable()
    run(prepare(agent, task, steps, 0))
    prof.disable()
    stats = pstats.Stats(prof)
    total = 0.0
    by_group = dict.fromkeys(GROUPS, 0.0)
    rows = []
    for (filename, _line, name), (_cc, _nc, tt, _ct, _callers) in stats.stats.items():  # type: ignore[attr-defined]
        g = group_of(filename, name)
        by_group[g] += tt
        total += tt
        rows.append((tt, f"{os.path.basename(filename)}:{name}", g))
    print(f"\n{agent} on {task}, {steps} steps: {1e3 * plain / steps:.2f} ms a step unprofiled, "
          f"{1e3 * total / steps:.2f} ms profiled")  # fmt: skip
    for g in GROUPS:
        if by_group[g] > 0:
            print(f"  {g:<18} {100 * by_group[g] / total:5.1f}%  "
                  f"{1e3 * by_group[g] / steps:6.3f} ms/step")  # fmt: skip
    print("  top functions (exclusive time):")
    for tt, label, g in sorted(rows, reverse=True)[:top]:
        print(f"    {100 * tt / total:5.1f}%  {label}  [{g}]")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--agents", default=",".join(CASES))
    ap.add_argument("--top", type=int, default=8)
    args = ap.parse_args()
    agents = [a.strip() for a in args.agents.split(",") if a.strip()]
    unknown = [a for a in agents if a not in CASES]
    if unknown:
        raise SystemExit(f"unknown agents {unknown}; choose from {sorted(CASES)}")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load {os.getloadavg()[0]:.2f}, {time.strftime('%Y-%m-%d %H:%M')}")  # fmt: skip
    for agent in agents:
        steps = args.steps if agent != "sac" else max(args.steps // 4, 500)
        profile(agent, CASES[agent], steps, args.top)


if __name__ == "__main__":
    main()
