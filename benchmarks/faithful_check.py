"""The faithful DFM agent against the original runs at the same point of training.

For each task: train the faithful agent (defaults) for ``--steps`` steps per seed and report the
mean return of training episodes ending in the window (``--window``, default 15k-20k steps), next
to the original runs' mean over the same window (shipped reference data), with each run's wall time
split into planning, fitting and environment time.

    python benchmarks/faithful_check.py                     # all five paper tasks, seeds 0 1 2
    python benchmarks/faithful_check.py --tasks CartPole-v1 --seeds 0 --steps 5000 --window 4000 5000
"""

from __future__ import annotations

import argparse
import sys
import time

import pandas as pd
from joblib import Parallel, delayed

from fml.envs import PAPER_TASKS
from fml.experiment.train import prepare, run
from fml.reference import original_episodes

TASK_SEEDS = {
    "CartPole-v1": (0, 1, 2),
    "fml/AcrobotHeight-v1": (0, 1, 2),
    "LunarLander-v3": (0,),
    "Pendulum-v1": (0, 1, 2),
    "Swimmer-v5": (0,),
}


def one(task: str, seed: int, steps: int, params: dict) -> dict:
    res = run(prepare("dfm", task, steps, seed, params))
    return {"task": task, "seed": seed, "episodes": res.episodes, "wall": res.wall_seconds,
            **{k: res.timings.get(k, 0.0) for k in ("plan", "fit", "env")}}  # fmt: skip


def window_mean(df: pd.DataFrame, lo: int, hi: int) -> float:
    w = df[(df["step"] > lo) & (df["step"] <= hi)]
    return float(w["return"].mean()) if len(w) else float("nan")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="*", default=list(TASK_SEEDS))
    p.add_argument("--seeds", nargs="*", type=int, default=None, help="default: per task")
    p.add_argument("--steps", type=int, default=20_000)
    p.add_argument("--window", nargs=2, type=int, default=(15_000, 20_000))
    p.add_argument("--n-jobs", type=int, default=2)
    p.add_argument("--set", nargs="*", default=[], help="agent overrides KEY=VALUE")
    p.add_argument("--out", default=None, help="write all episodes to this CSV")
    args = p.parse_args(argv)
    from fml.settings import parse_assignments

    params = parse_assignments(args.set)
    jobs = [(t, s) for t in args.tasks for s in (args.seeds or TASK_SEEDS.get(t, (0,)))]
    t0 = time.perf_counter()
    results = []
    gen = Parallel(n_jobs=args.n_jobs, return_as="generator_unordered")(
        delayed(one)(t, s, args.steps, params) for t, s in jobs
    )
    for r in gen:  # report each run as it finishes
        results.append(r)
        print(f"done {r['task']} seed {r['seed']}: {r['wall']:.0f}s", flush=True)
    lo, hi = args.window
    orig = original_episodes(drop_duplicates=True)
    rows = []
    for r in results:
        rows.append({"task": r["task"], "seed": r["seed"], "mean_return": window_mean(r["episodes"], lo, hi),
                     "wall_s": r["wall"], "plan_s": r["plan"], "fit_s": r["fit"], "env_s": r["env"]})  # fmt: skip
    per_run = pd.DataFrame(rows)
    paper_env = {v: k for k, v in PAPER_TASKS.items()}
    summary = per_run.groupby("task", sort=False).agg(
        seeds=("seed", "size"), mean_return=("mean_return", "mean"), wall_s=("wall_s", "mean"),
        plan_s=("plan_s", "mean"), fit_s=("fit_s", "mean"), env_s=("env_s", "mean"),
    )  # fmt: skip
    summary["original"] = [
        window_mean(orig[(orig.agent == "dfm") & (orig.env == paper_env.get(t))], lo, hi)
        for t in summary.index
    ]
    pd.set_option("display.width", 140)
    print(f"per run (episodes ending in steps {lo}-{hi}):")
    print(per_run.round(1).to_string(index=False))
    print("\nper task (means over seeds; wall and its split are per run, seconds):")
    print(summary.round(1).to_string())
    print(f"\ntotal wall {time.perf_counter() - t0:.0f}s with n_jobs={args.n_jobs}")
    if args.out:
        pd.concat([r["episodes"] for r in results]).to_csv(args.out, index=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
