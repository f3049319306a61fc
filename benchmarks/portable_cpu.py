"""What the portable CPU pin (fml.PORTABLE_CPU) costs the torch baselines, side by side in one run.

Each setting runs the same short SAC (Pendulum) and DQN (CartPole) trainings in fresh processes:
the pin as shipped (MKL's COMPATIBLE branch, ATen at AVX2, oneDNN off), no pin (the machine's own
choice: FML_CPU_PIN=off), and the pin of before 2026-12-17 (MKL's AVX2 branch, which exists on
Intel CPUs only: elsewhere MKL takes its own choice, so runs differed between Intel and AMD).
Prints wall seconds, the ratio to the unpinned run, and the machine.

    .venv/bin/python benchmarks/portable_cpu.py [--repeats 2]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

PROBE = """
import time, fml
from fml.experiment.train import prepare, run
t0 = time.perf_counter(); run(prepare({agent!r}, {task!r}, {steps}, 0))
print(time.perf_counter() - t0)
"""

SETTINGS = {
    "pinned (COMPATIBLE)": {},
    "unpinned": {"FML_CPU_PIN": "off"},
    "MKL AVX2 (old pin)": {
        "FML_CPU_PIN": "off",
        "MKL_CBWR": "AVX2",
        "ATEN_CPU_CAPABILITY": "avx2",
    },
}
JOBS = [("sac", "Pendulum-v1", 400), ("dqn", "CartPole-v1", 2000)]


def timed(agent: str, task: str, steps: int, extra: dict[str, str]) -> float:
    env = {k: v for k, v in os.environ.items()
           if k not in ("FML_CPU_PIN", "MKL_CBWR", "ATEN_CPU_CAPABILITY")}  # fmt: skip
    env.update(extra)
    out = subprocess.run([sys.executable, "-c", PROBE.format(agent=agent, task=task, steps=steps)],
                         env=env, capture_output=True, text=True, check=True)  # fmt: skip
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    from fml.experiment.provenance import cpu_line

    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    load = os.getloadavg()[0]
    print(f"machine: {cpu_line()}; load average at start {load:.2f}")
    for agent, task, steps in JOBS:
        best = {name: min(timed(agent, task, steps, extra) for _ in range(args.repeats))
                for name, extra in SETTINGS.items()}  # fmt: skip
        base = best["unpinned"]
        row = "  ".join(f"{k} {v:6.1f}s ({v / base:.2f}x)" for k, v in best.items())
        print(f"{agent} {task} {steps} steps: {row}")
    print(f"load average at end {os.getloadavg()[0]:.2f}; {time.strftime('%Y-%m-%d %H:%M')}")


if __name__ == "__main__":
    main()
