"""A small real study: a few agents on a few tasks, summarised beside the paper's Table II."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from fml.analysis.metrics import last_n_mean
from fml.experiment.train import prepare, run
from fml.reference import table2

DEFAULT_TASKS = ("CartPole-v1", "Pendulum-v1")
DEFAULT_AGENTS = ("random", "dfm")


def small_study(
    steps: int = 3000,
    seeds: Sequence[int] = (0, 1),
    tasks: Sequence[str] = DEFAULT_TASKS,
    agents: Sequence[str] = DEFAULT_AGENTS,
    progress: bool = True,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Train every agent on every task for every seed; return (episodes, summary).

    All runs are validated before the first one starts. The summary has one row per
    (task, agent): runs, episodes, the mean return of the last 10 episodes pooled over runs,
    wall seconds, and the paper's Table II value for the same cell (after 100,000 steps).
    """
    specs = [prepare(a, t, steps, s) for t in tasks for a in agents for s in seeds]
    tables, walls = [], []
    for spec in specs:
        res = run(spec, progress=progress)
        tables.append(res.episodes)
        walls.append({"task": spec.task, "agent": spec.agent, "wall_s": res.wall_seconds})
    episodes = pd.concat(tables, ignore_index=True)
    summary = last_n_mean(episodes).rename("last10_mean").reset_index()
    counts = episodes.groupby(["task", "agent"]).agg(
        runs=("seed", "nunique"), episodes=("episode", "size")
    )
    wall = pd.DataFrame(walls).groupby(["task", "agent"])["wall_s"].sum()
    summary = summary.join(counts, on=["task", "agent"]).join(wall, on=["task", "agent"])
    paper = table2().set_index(["task", "agent"])["mean_return_last10"].rename("paper_100k")
    summary = summary.join(paper, on=["task", "agent"])
    summary["steps"] = steps
    cols = ["task", "agent", "runs", "steps", "episodes", "last10_mean", "paper_100k", "wall_s"]
    return episodes, summary[cols].round({"last10_mean": 2, "wall_s": 1})
