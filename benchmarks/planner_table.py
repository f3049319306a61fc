"""Every registered planner on the true simulator at equal model-step budgets.

Prints, per task, planner and budget: the mean return over ``--episodes`` episodes and the
milliseconds per decision, all in one run (``--n-jobs`` processes; ms are comparable within a run).

    python benchmarks/planner_table.py                               # CartPole-v1, Pendulum-v1
    python benchmarks/planner_table.py --budgets 1000 4000 --episodes 5
"""

from __future__ import annotations

import argparse
import sys

import pandas as pd
from joblib import Parallel, delayed

from fml.agents import space_kind
from fml.envs import make_env
from fml.experiment.planning import evaluate_planner
from fml.planners import PLANNERS


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="*", default=["CartPole-v1", "Pendulum-v1"])
    p.add_argument("--budgets", nargs="*", type=int, default=[1000, 4000])
    p.add_argument("--episodes", type=int, default=5)
    p.add_argument("--horizon", type=int, default=40, help="for planners with a horizon")
    p.add_argument("--n-jobs", type=int, default=2)
    args = p.parse_args(argv)
    jobs = []
    for task in args.tasks:
        kind = space_kind(make_env(task).action_space)
        for entry in PLANNERS:
            if kind not in entry.meta["spaces"]:
                continue
            params = {"horizon": args.horizon} if entry.name != "mcts" else {}
            for b in args.budgets:
                jobs.append((task, entry.name, b, params))
    rows = Parallel(n_jobs=args.n_jobs)(
        delayed(evaluate_planner)(t, n, b, args.episodes, 0, prm) for t, n, b, prm in jobs
    )
    df = pd.DataFrame(rows)
    table = df.pivot_table(index=["task", "planner"], columns="budget",
                           values=["mean_return", "ms_per_decision"])  # fmt: skip
    pd.set_option("display.width", 140)
    print(f"true simulator, {args.episodes} episodes each (seeds 0..{args.episodes - 1}), "
          f"horizon {args.horizon} (MCTS: open depth)")  # fmt: skip
    print(table.round(1).to_string())
    return 0


if __name__ == "__main__":
    sys.exit(main())
