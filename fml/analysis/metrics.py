"""Scalar summaries of episode tables.

The paper's Table II metric is :func:`last_n_mean`: the mean return of each run's last 10 training
episodes, pooled over the runs of a (task, agent) cell.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

RUN_KEYS = ("task", "agent", "seed")
"""Columns that identify one run in an episode table."""


def last_n(
    episodes: pd.DataFrame,
    n: int = 10,
    run_keys: Sequence[str] = RUN_KEYS,
    include_cut: bool = False,
) -> pd.DataFrame:
    """The last ``n`` episodes of every run (by ``step`` order).

    ``include_cut=False`` drops the partial episode that the budget cut (column ``cut``) first;
    the original DFM results kept it, so reproducing the paper's numbers needs ``True``.
    """
    if n <= 0:
        raise ValueError(f"n must be positive, got {n}")
    df = episodes
    if not include_cut and "cut" in df.columns:
        df = df[~df["cut"].astype(bool)]
    df = df.sort_values([*run_keys, "step"], kind="stable")
    return df.groupby(list(run_keys), sort=False).tail(n)


def last_n_mean(
    episodes: pd.DataFrame,
    n: int = 10,
    by: Sequence[str] = ("task", "agent"),
    run_keys: Sequence[str] = RUN_KEYS,
    include_cut: bool = False,
) -> pd.Series:
    """Table II's metric: mean return of the last ``n`` episodes of each run, pooled per ``by``."""
    tail = last_n(episodes, n, run_keys, include_cut)
    return tail.groupby(list(by))["return"].mean()


def run_scores(
    episodes: pd.DataFrame,
    n: int = 10,
    run_keys: Sequence[str] = RUN_KEYS,
    include_cut: bool = False,
) -> pd.Series:
    """One score per run: the mean return of its last ``n`` episodes."""
    return last_n(episodes, n, run_keys, include_cut).groupby(list(run_keys))["return"].mean()


def iqm(values: np.ndarray) -> float:
    """Interquartile mean: the mean of the middle 50% (25%..75%) of ``values``.

    Uses scipy's trimmed mean with 25% cut at each end, as rliable does.
    """
    from scipy.stats import trim_mean

    values = np.asarray(values, dtype=float).ravel()
    if values.size == 0:
        return float("nan")
    return float(trim_mean(values, 0.25))


def bootstrap_ci(
    values: np.ndarray,
    statistic=np.mean,
    confidence: float = 0.95,
    n_resamples: int = 2000,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of ``statistic`` over ``values`` (scipy)."""
    from scipy.stats import bootstrap

    values = np.asarray(values, dtype=float).ravel()
    if values.size < 2 or np.all(values == values[0]):
        v = float(statistic(values)) if values.size else float("nan")
        return v, v
    res = bootstrap(
        (values,),
        statistic,
        confidence_level=confidence,
        n_resamples=n_resamples,
        method="percentile",
        rng=np.random.default_rng(seed),
        vectorized=False,
    )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)
