"""Table II against the original runs: bootstrap CI of the difference, Welch's test, verdicts."""

import numpy as np
import pandas as pd
import pytest

from fml.analysis.tables import MARGIN_FRACTION, RANDOM_PLAY, reproduction_table, verdict


def _runs(task, agent, scores, seed0=0, episodes=12):
    """Runs whose last-10 mean is exactly each score (constant returns)."""
    rows = []
    for k, s in enumerate(scores):
        for e in range(episodes):
            rows.append({"task": task, "agent": agent, "seed": seed0 + k, "episode": e,
                         "step": 10 * (e + 1), "return": float(s), "length": 10,
                         "terminated": True, "cut": False})  # fmt: skip
    return pd.DataFrame(rows)


def test_verdicts():
    assert verdict(-1, 1, 2, 5, 5) == "reproduced"
    assert verdict(3, 5, 2, 5, 5) == "better"
    assert verdict(1, 5, 2, 5, 5) == "better"  # above zero, partly beyond the margin
    assert verdict(-5, -3, 2, 5, 5) == "worse"
    assert verdict(-5, 5, 2, 5, 5) == "inconclusive"
    assert verdict(-1, 1, 2, 1, 5) == "too few runs"


def test_reproduction_table_against_hand_values():
    ours = _runs("CartPole-v1", "dfm", [400, 410, 420])
    orig = _runs("CartPole-v1", "dfm", [405, 415], seed0=10)
    t = reproduction_table(ours, orig, n_boot=500).set_index(["task", "agent"]).loc[
        ("CartPole-v1", "dfm")]  # fmt: skip
    assert t["runs"] == 3 and t["orig_runs"] == 2
    assert t["last10_mean"] == pytest.approx(410) and t["orig_mean"] == pytest.approx(410)
    assert t["diff"] == pytest.approx(0.0)
    # the best cell mean of the task is 410 (both sides), random play 22.74
    assert t["margin"] == pytest.approx(MARGIN_FRACTION * (410 - RANDOM_PLAY["CartPole-v1"]))
    # resampled means: ours 400..420, the original's 405..415, so the difference within +-15
    assert -15 <= t["diff_ci_low"] <= 0 <= t["diff_ci_high"] <= 15
    assert t["verdict"] == "reproduced"
    assert t["welch_p"] == pytest.approx(1.0)
    worse = reproduction_table(_runs("CartPole-v1", "dfm", [100, 110, 120]), orig, n_boot=500)
    assert worse["verdict"].iloc[0] == "worse" and worse["welch_p"].iloc[0] < 0.05
    missing = reproduction_table(_runs("CartPole-v1", "ppo", [500, 500]), orig, n_boot=100)
    assert missing["verdict"].iloc[0] == "no original" and np.isnan(missing["orig_mean"].iloc[0])


def test_sample_efficiency_truncates_each_run_at_the_checkpoint():
    from fml.analysis.tables import sample_efficiency

    rows = []
    for seed in (0, 1):
        for e in range(40):  # 40 episodes of 100 steps; return = episode index (+ seed)
            rows.append({"task": "T", "agent": "a", "seed": seed, "episode": e,
                         "step": 100 * (e + 1), "return": float(e + seed), "length": 100,
                         "terminated": True, "cut": False})  # fmt: skip
    t = sample_efficiency(pd.DataFrame(rows), at=(1000, 2000, 5000))
    assert list(t["steps"]) == [1000, 2000]  # the runs are 4,000 steps long
    # by step 1,000: episodes 0..9, mean 4.5 (seed 0) and 5.5 (seed 1)
    assert t.loc[t["steps"] == 1000, "mean"].item() == pytest.approx(5.0)
    # by step 2,000: episodes 10..19, mean 14.5 and 15.5
    assert t.loc[t["steps"] == 2000, "mean"].item() == pytest.approx(15.0)
    assert (t["runs"] == 2).all() and (t["ci_low"] <= t["mean"]).all()


def test_verdict_sensitivity_scores_each_window_with_table_ii_margin():
    from fml.analysis.tables import verdict_sensitivity

    def runs(scores_early, scores_late, seed0=0):
        """Runs of 60 episodes: 50 at ``early`` then 10 at ``late`` return."""
        rows = []
        for k, (a, b) in enumerate(zip(scores_early, scores_late, strict=True)):
            for e in range(60):
                rows.append({"task": "CartPole-v1", "agent": "dfm", "seed": seed0 + k,
                             "episode": e, "step": 10 * (e + 1),
                             "return": float(a if e < 50 else b), "length": 10,
                             "terminated": True, "cut": False})  # fmt: skip
        return pd.DataFrame(rows)

    # ours: 40 below the original over the last 10 episodes, 8 below it over the last 50
    ours = runs([320, 330, 340], [260, 270, 280])
    orig = runs([330, 320, 340, 330], [300, 310, 320, 310], seed0=10)
    t = verdict_sensitivity(ours, orig, ns=(10, 50), n_boot=500).set_index("n")
    assert list(t.index) == [10, 50]
    assert t.loc[10, "diff"] == pytest.approx(-40.0)
    assert t.loc[10, "verdict"] == "worse"
    # last 50: 40 episodes at the early score and 10 at the late one
    assert t.loc[50, "mean"] == pytest.approx((40 * 330 + 10 * 270) / 50)
    assert t.loc[50, "orig_mean"] == pytest.approx(326.0)
    # the margin is Table II's at every window (the best cell at n=10: the original's 310; at
    # n=50 it would be 326)
    assert t["margin"].tolist() == pytest.approx([MARGIN_FRACTION * (310 - 22.74)] * 2)
    assert t.loc[50, "verdict"] == "reproduced"  # -8, its CI inside +-28.7
    with pytest.raises(ValueError, match="ns"):
        verdict_sensitivity(ours, orig, ns=(0,))
