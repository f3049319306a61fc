"""The paper's published numbers, shipped with the package (see ``fml/data/CREDITS.md``).

- :func:`table2` — Table II of Dockhorn & Kruse (2020).
- :func:`original_episodes` — every training episode of the original runs (MIT licence,
  Copyright (c) 2020 ADockhorn), as an episode table in this package's conventions.
"""

from __future__ import annotations

from functools import cache

import pandas as pd

from fml.envs import PAPER_TASKS
from fml.paths import DATA_DIR

AGENT_NAMES = {
    "DFM": "dfm",
    "Sarsa": "sarsa",
    "SARSA": "sarsa",
    "DQN": "dqn",
    "CEM": "cem",
    "NAF": "naf",
}
"""The paper's agent labels to this package's registry names."""

NAF_REWARD_SCALE = 100.0
"""The original trained NAF on rewards / 100 and stored those returns; we store real returns."""

ORIGINAL_TIME_LIMITS = {"CartPole-v1": 500, "Acrobot-v1": 500, "LunarLander-v2": 1000,
                        "Pendulum-v0": 200, "Swimmer-v2": 1000}  # fmt: skip
"""Episode limits of the original's environments (old gym's registrations; its Acrobot is the
modified 500-step one). The original DFM recorded the episode running at step 100,000 as its
last row; one of this length ended on its own there (every Acrobot, Pendulum and Swimmer run:
100,000 is a multiple of their fixed episode lengths), a shorter one was cut by the budget."""


@cache
def _table2() -> pd.DataFrame:
    df = pd.read_csv(DATA_DIR / "paper-table2.csv")
    df["agent_label"] = df["agent"]
    df["agent"] = df["agent"].map(AGENT_NAMES)
    df["task"] = df["env"].map(PAPER_TASKS)
    return df[["env", "task", "agent", "agent_label", "mean_return_last10"]]


def table2() -> pd.DataFrame:
    """The paper's Table II: ``env`` (paper id), ``task`` (ours), ``agent``, ``mean_return_last10``."""
    return _table2().copy()


@cache
def _original() -> pd.DataFrame:
    df = pd.read_csv(DATA_DIR / "original-training-episodes.csv.gz")
    naf = df["agent"] == "NAF"
    df.loc[naf, "return"] = df.loc[naf, "return"] * NAF_REWARD_SCALE
    df["agent"] = df["agent"].map(AGENT_NAMES)
    df["task"] = df["env"].map(PAPER_TASKS)
    df["seed"] = df["run"]
    # The original DFM runs kept the episode running at step 100,000 as their last row: cut by
    # the budget unless it had reached its time limit there (ORIGINAL_TIME_LIMITS)
    last = df.groupby(["env", "agent", "run"])["step"].transform("max") == df["step"]
    short = df["length"] < df["env"].map(ORIGINAL_TIME_LIMITS)
    df["cut"] = last & (df["agent"] == "dfm") & (df["step"] >= 100_000) & short
    df["duplicate"] = df["duplicate_of"].notna()
    return df[
        [
            "env",
            "task",
            "agent",
            "seed",
            "run",
            "duplicate",
            "episode",
            "step",
            "return",
            "length",
            "cut",
        ]
    ]


def original_episodes(drop_duplicates: bool = False) -> pd.DataFrame:
    """Every training episode of the original runs.

    Columns: ``env`` (paper id), ``task`` (ours), ``agent``, ``seed`` (= the original run folder),
    ``run``, ``duplicate`` (the run's file is byte-identical to an earlier run's), ``episode``,
    ``step``, ``return`` (NAF rescaled to real returns), ``length``, ``cut``.
    ``drop_duplicates=True`` keeps only independent runs.
    """
    df = _original()
    if drop_duplicates:
        df = df[~df["duplicate"]]
    return df.copy()
