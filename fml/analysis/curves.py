"""Learning curves: episode return against training step, smoothed with loess.

The paper's Figure 2 smoothed the pooled ``(step, return)`` scatter of all runs with R's loess
(span 0.75, degree 2). statsmodels' ``lowess`` fits locally *linear* (degree 1) tricube-weighted
regressions; we use it with the same span and no robustness iterations, which differs from the
paper's degree-2 curve mostly at the ends. Bands come from a bootstrap over runs: resample whole
runs with replacement, smooth each resample, take percentiles.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from statsmodels.nonparametric.smoothers_lowess import lowess


def loess(x: np.ndarray, y: np.ndarray, grid: np.ndarray, span: float = 0.75) -> np.ndarray:
    """Local-linear tricube smoother of ``y`` on ``x`` evaluated at ``grid`` (statsmodels)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.size < 3:
        return np.full(np.shape(grid), np.nan if x.size == 0 else float(np.mean(y)))
    return lowess(y, x, frac=span, it=0, xvals=np.asarray(grid, dtype=float))


def smoothed_curve(
    episodes: pd.DataFrame,
    by: tuple[str, ...] = ("task", "agent"),
    run_key: str = "seed",
    span: float = 0.75,
    points: int = 60,
    n_boot: int = 100,
    confidence: float = 0.9,
    seed: int = 0,
) -> pd.DataFrame:
    """Loess learning curve per group with a bootstrap-over-runs band.

    Returns ``by..., step, mean, low, high, runs`` at ``points`` steps spanning the data.
    Partial episodes cut by the budget (column ``cut``) are left out: their returns are not
    comparable.
    """
    rng = np.random.default_rng(seed)
    if "cut" in episodes.columns:
        episodes = episodes[~episodes["cut"].astype(bool)]
    out = []
    for key, g in episodes.groupby(list(by), sort=True):
        key = key if isinstance(key, tuple) else (key,)
        grid = np.linspace(g["step"].min(), g["step"].max(), points)
        mean = loess(g["step"], g["return"], grid, span)
        runs = [r for _, r in g.groupby(run_key)]
        if len(runs) > 1 and n_boot > 0:
            boots = np.empty((n_boot, points))
            for b in range(n_boot):
                pick = rng.integers(0, len(runs), size=len(runs))
                sample = pd.concat([runs[i] for i in pick])
                boots[b] = loess(sample["step"], sample["return"], grid, span)
            lo, hi = np.nanpercentile(boots, [50 * (1 - confidence), 50 * (1 + confidence)], axis=0)
        else:
            lo = hi = mean
        frame = pd.DataFrame({"step": grid, "mean": mean, "low": lo, "high": hi, "runs": len(runs)})
        for name, value in zip(by, key, strict=True):
            frame.insert(0, name, value)
        out.append(frame)
    cols = [*by, "step", "mean", "low", "high", "runs"]
    return pd.concat(out, ignore_index=True)[cols] if out else pd.DataFrame(columns=cols)
