"""Loess curves, bootstrap bands and the Table II writer against hand-computed values."""

import numpy as np
import pandas as pd
import pytest

from fml.analysis.curves import loess, smoothed_curve
from fml.analysis.tables import table2, to_markdown, write_table


def test_local_linear_loess_reproduces_a_line_and_a_constant():
    x = np.linspace(0, 10, 50)
    grid = np.array([0.0, 2.5, 7.0, 10.0])
    np.testing.assert_allclose(loess(x, 2 * x + 1, grid), 2 * grid + 1, atol=1e-9)
    np.testing.assert_allclose(loess(x, np.full_like(x, 3.0), grid), 3.0, atol=1e-12)


def _episodes(runs=3, per=40, noise=0.0):
    rng = np.random.default_rng(0)
    rows = []
    for s in range(runs):
        for e in range(per):
            step = (e + 1) * 100
            rows.append(("T", "a", s, e, step, step / 100 + noise * rng.normal(), 1, False, False))
    return pd.DataFrame(rows, columns=["task", "agent", "seed", "episode", "step", "return",
                                       "length", "terminated", "cut"])  # fmt: skip


def test_smoothed_curve_band_collapses_for_identical_runs():
    cur = smoothed_curve(_episodes(), points=5, n_boot=20)
    np.testing.assert_allclose(cur["mean"], cur["step"] / 100, atol=1e-9)
    np.testing.assert_allclose(cur["low"], cur["high"], atol=1e-9)
    noisy = smoothed_curve(_episodes(noise=2.0), points=5, n_boot=50)
    assert (noisy["high"] - noisy["low"] > 0).all()
    assert (noisy["low"] <= noisy["mean"] + 1e-9).all() and (
        noisy["mean"] <= noisy["high"] + 1e-9
    ).all()


def test_table2_hand_computed_and_written(tmp_path):
    df = _episodes(runs=4, per=20)
    df.loc[df.seed == 3, "return"] += 8.0  # one run better by 8
    t = table2(df)
    row = t.iloc[0]
    # last 10 episodes have returns 11..20 (mean 15.5); run 3 adds 8: pooled 15.5 + 2
    assert row["last10_mean"] == pytest.approx(17.5)
    assert row["runs"] == 4
    assert row["iqm"] == pytest.approx(15.5)  # middle two of (15.5, 15.5, 15.5, 23.5)
    assert row["ci_low"] <= 17.5 <= row["ci_high"]
    assert np.isnan(row["paper"])
    md = to_markdown(t)
    assert md.splitlines()[0].startswith("| task | agent |") and "17.50" in md
    paths = write_table(t, "table2", tmp_path)
    assert [p.suffix for p in paths] == [".md", ".csv", ".tex"] and all(p.exists() for p in paths)
    assert "tabular" in paths[2].read_text()
