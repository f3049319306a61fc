"""Golden episodes: short runs of every paper agent (and ppo, sac) with their episode tables pinned.

Any change anywhere that alters a run's results (a reordered random draw, another kernel, a new
default) changes one of these tables and fails ``tests/test_golden.py``, instead of silently mixing
old and new runs in one results store. Each case uses the agent's faithful defaults (the paper
sweep's settings) at a budget that reaches its learning updates.

Regenerate only when a change is *meant* to alter results, and say so in the commit (then the
stored runs it affects are no longer valid)::

    .venv/bin/python tests/golden_cases.py --write
"""

from __future__ import annotations

import sys
from pathlib import Path

GOLDEN_DIR = Path(__file__).resolve().parent / "golden"

CASES: list[tuple[str, str, int]] = [
    ("dfm", "CartPole-v1", 600),
    ("dfm", "fml/AcrobotHeight-v1", 600),
    ("dfm", "LunarLander-v3", 400),
    ("dfm", "Pendulum-v1", 400),
    ("dfm", "Swimmer-v5", 300),
    ("dqn", "CartPole-v1", 1500),
    ("sarsa", "LunarLander-v3", 500),
    ("cem", "CartPole-v1", 2600),
    ("naf", "Pendulum-v1", 600),
    ("ppo", "CartPole-v1", 600),
    ("sac", "Pendulum-v1", 400),
]
"""(agent, task, steps); seed 0 and the agent's defaults."""

SEED = 0


def golden_path(agent: str, task: str, steps: int) -> Path:
    return GOLDEN_DIR / f"{agent}__{task.replace('/', '-')}__{steps}.csv"


def run_case(agent: str, task: str, steps: int):
    """The episode table of one case, as the results store would hold it."""
    from fml.experiment.train import prepare, run

    return run(prepare(agent, task, steps, SEED)).episodes


def write_all() -> None:
    GOLDEN_DIR.mkdir(exist_ok=True)
    for agent, task, steps in CASES:
        df = run_case(agent, task, steps)
        df.to_csv(golden_path(agent, task, steps), index=False, float_format="%.17g")
        print(f"{agent} on {task}, {steps} steps: {len(df)} episodes")


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit(__doc__)
    write_all()
