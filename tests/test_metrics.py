import numpy as np
import pandas as pd
import pytest

from fml.analysis.metrics import bootstrap_ci, iqm, last_n, last_n_mean
from fml.reference import original_episodes, table2


def _table(rows):
    return pd.DataFrame(rows, columns=["task", "agent", "seed", "step", "return", "cut"])


def test_last_n_mean_hand_computed():
    rows = []
    # run 0: returns 1..5, run 1: returns 10, 20, 30 and a budget-cut partial episode of 0
    for i, r in enumerate([1, 2, 3, 4, 5]):
        rows.append(("T", "a", 0, (i + 1) * 10, r, False))
    for i, r in enumerate([10, 20, 30]):
        rows.append(("T", "a", 1, (i + 1) * 10, r, False))
    rows.append(("T", "a", 1, 100, 0, True))
    df = _table(rows)
    # last 2 of each run, pooled: (4 + 5 + 20 + 30) / 4
    assert last_n_mean(df, n=2).loc[("T", "a")] == pytest.approx(59 / 4)
    # with the cut episode kept (the original DFM's way): (4 + 5 + 30 + 0) / 4
    assert last_n_mean(df, n=2, include_cut=True).loc[("T", "a")] == pytest.approx(39 / 4)
    assert len(last_n(df, n=10)) == 8


def test_last_n_orders_by_step_not_row_order():
    df = _table(
        [("T", "a", 0, 30, 3, False), ("T", "a", 0, 10, 1, False), ("T", "a", 0, 20, 2, False)]
    )
    assert last_n_mean(df, n=1).iloc[0] == 3


@pytest.mark.parametrize(
    "env, agent, paper",
    [
        ("CartPole-v1", "dfm", 376.32),
        ("LunarLander-v2", "dfm", -76.93),
        ("Pendulum-v0", "naf", -587.93),
    ],
)
def test_metric_on_shipped_original_results_gives_the_papers_values(env, agent, paper):
    o = original_episodes()
    got = last_n_mean(o, by=("env", "agent"), run_keys=("env", "agent", "run"), include_cut=True)
    assert got.loc[(env, agent)] == pytest.approx(paper, abs=0.006)


def test_every_table2_cell_is_reproduced_from_the_shipped_episodes():
    o = original_episodes()
    got = last_n_mean(o, by=("env", "agent"), run_keys=("env", "agent", "run"), include_cut=True)
    for row in table2().itertuples():
        assert got.loc[(row.env, row.agent)] == pytest.approx(row.mean_return_last10, abs=0.011)


def test_reference_data_conventions():
    o = original_episodes()
    assert set(o["agent"]) == {"dfm", "dqn", "sarsa", "cem", "naf"}
    # DFM: the episode running at step 100,000 is each run's last row, cut by the budget where
    # it is shorter than the task's time limit (CartPole, LunarLander); on the fixed-length tasks
    # (Acrobot, Pendulum, Swimmer) it ended on its own there and counts like our runs' last one
    dfm = o[o.agent == "dfm"]
    cuts = dfm.groupby(["env", "run"])["cut"].sum()
    assert cuts.le(1).all()
    assert cuts.groupby(level="env").sum().to_dict() == {
        "Acrobot-v1": 0, "CartPole-v1": 10, "LunarLander-v2": 10, "Pendulum-v0": 0, "Swimmer-v2": 0,
    }  # fmt: skip
    last = dfm[dfm["cut"]].groupby(["env", "run"])["step"].max()
    assert (last >= 100_000).all()
    assert not o[o.agent != "dfm"]["cut"].any()
    # so without the cut episodes the fixed-length tasks' DFM cells are the paper's own values
    ours = last_n_mean(o, by=("env", "agent"), run_keys=("env", "agent", "run"))
    for env, paper in [("Acrobot-v1", -272.53), ("Pendulum-v0", -297.84), ("Swimmer-v2", 30.40)]:
        assert ours.loc[(env, "dfm")] == pytest.approx(paper, abs=0.011)
    assert len(original_episodes(drop_duplicates=True)) < len(o)


def test_iqm_hand_computed():
    # 8 values sorted: -50 1 | 2 3 4 5 | 6 100; the middle 50% average to 3.5
    assert iqm(np.array([100, 1, 2, 3, 4, 5, 6, -50])) == pytest.approx(3.5)
    assert iqm(np.array([1, 2, 3, 4])) == pytest.approx(2.5)


def test_bootstrap_ci_brackets_the_mean_and_is_seeded():
    x = np.random.default_rng(0).normal(5.0, 1.0, size=200)
    lo, hi = bootstrap_ci(x, seed=1)
    assert lo < x.mean() < hi
    assert hi - lo == pytest.approx(2 * 1.96 / np.sqrt(200), rel=0.25)
    assert bootstrap_ci(x, seed=1) == (lo, hi)
    assert bootstrap_ci(np.array([3.0, 3.0])) == (3.0, 3.0)
