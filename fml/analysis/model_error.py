"""Metrics over open-loop error tables (:func:`fml.models.evaluation.open_loop_error`)."""

from __future__ import annotations

import numpy as np
import pandas as pd


def supported_horizon(errors: pd.DataFrame, threshold: float = 0.5) -> int:
    """The largest depth whose mean normalised state error stays below ``threshold``."""
    s = errors[errors["target"] == "state"].sort_values("depth")
    ok = s["normalised"].to_numpy() < threshold
    if not ok[0]:
        return 0
    return int(s["depth"].to_numpy()[np.argmin(ok)] - 1 if not ok.all() else s["depth"].max())
