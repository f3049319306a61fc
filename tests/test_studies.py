"""The notebook helpers in fml.experiment.studies that the prose quotes numbers from."""

import numpy as np
import pandas as pd
import pytest

from fml.experiment import studies

NAMES = ["cart position", "cart velocity", "pole angle", "pole angular velocity"]


@pytest.fixture(scope="module")
def short_run():
    return studies.quickstart_run("CartPole-v1", 300, 0, params={"population": 10, "horizon": 10})


def test_snapshot_gap_is_model_minus_truth_per_dimension(short_run):
    snap = studies.decision_snapshot(short_run.agent, "CartPole-v1")
    gap = studies.snapshot_gap(snap, NAMES, at=(1, 5, 10, 40))
    assert list(gap.index) == NAMES
    assert list(gap.columns) == ["1 ahead", "5 ahead", "10 ahead"]  # 40 is beyond the plan
    expected = np.abs(snap["states"][4] - snap["true_states"][4])
    np.testing.assert_allclose(gap["5 ahead"].to_numpy(), expected)
    assert (gap.to_numpy() >= 0).all() and gap.to_numpy().max() > 0  # a learned model errs


def test_compare_runs_scores_the_last_finished_episodes(short_run):
    table = studies.compare_runs({"a": short_run}, n=3)
    ep = short_run.episodes[~short_run.episodes["cut"]]
    row = table.loc["a"]
    assert row["episodes"] == len(ep)
    assert row["last3_mean"] == pytest.approx(round(ep["return"].tail(3).mean(), 1))
    assert row["best"] == ep["return"].max()
    assert row["best_at_step"] == ep.loc[ep["return"].idxmax(), "step"]
    assert isinstance(table, pd.DataFrame) and table.index.name == "run"


def test_error_at_is_the_mean_over_seeds_at_each_depth():
    rows = [
        {"task": "T", "source": "random", "setup": "tree_delta", "seed": seed, "depth": d,
         "target": target, "normalised": d * (1 + seed) + (target == "reward")}
        for seed in (0, 1) for d in (1, 2, 10) for target in ("state", "reward")
    ]  # fmt: skip
    table = studies.error_at(pd.DataFrame(rows), depths=(1, 10, 40))
    assert list(table.columns) == ["depth 1", "depth 10"]
    assert table.loc[("T", "random", "tree_delta"), "depth 10"] == pytest.approx(15.0)
    reward = studies.error_at(pd.DataFrame(rows), depths=(2,), target="reward")
    assert reward.iloc[0, 0] == pytest.approx(4.0)


def test_horizon_variants_and_their_table_read_back_horizon_and_value():
    import matplotlib

    matplotlib.use("Agg")
    from fml.analysis import plots, tables
    from fml.settings import ConfigError

    value = {"value": "fitted", "value_interval": 250}
    v = studies.horizon_variants([3, 40], value, base={"fit_threads": 1})
    assert v == {
        "horizon 3": {"fit_threads": 1, "horizon": 3},
        "horizon 3 + value": {"fit_threads": 1, "horizon": 3, **value},
        "horizon 40": {"fit_threads": 1, "horizon": 40},
        "horizon 40 + value": {"fit_threads": 1, "horizon": 40, **value},
    }
    with pytest.raises(ConfigError, match="horizons"):
        studies.horizon_variants([0], value)
    with pytest.raises(ConfigError, match="value"):
        studies.horizon_variants([3], {"value": "none"})
    # two seeds x two evaluation episodes per variant, plus a label that is not a horizon variant
    rows = []
    for label, base in [("horizon 3", 10.0), ("horizon 3 + value", 30.0), ("horizon 40", 20.0),
                        ("horizon 40 + value", 40.0), ("faithful", 0.0)]:  # fmt: skip
        for seed in (0, 1):
            for ep in (0, 1):
                rows.append({"task": "T", "agent": label, "step": 100, "seed": seed,
                             "episode": ep, "return": base + seed})  # fmt: skip
    table = tables.horizon_table(pd.DataFrame(rows))
    assert list(table.columns) == tables.HORIZON_COLUMNS
    got = {(r.horizon, r.value): r.mean for r in table.itertuples()}
    assert got == {(3, False): 10.5, (40, False): 20.5, (3, True): 30.5, (40, True): 40.5}
    assert (table["runs"] == 2).all()
    fig = plots.horizon_value_plot(table)
    assert len(fig.axes) == 1 and len(fig.axes[0].lines) == 2


def test_planner_variants_check_budgets_and_their_table_reads_planner_and_model_back():
    import matplotlib

    matplotlib.use("Agg")
    from fml.analysis import plots, tables
    from fml.settings import ConfigError

    planners = {"RHEA": {}, "iCEM": {"planner": "cem", "iterations": 2, "population": 50},
                "MPPI": {"planner": "mppi", "budget": 4000}}  # fmt: skip
    assert studies.planner_budgets(planners) == {"RHEA": 4000, "iCEM": 4000, "MPPI": 4000}
    models = {"one tree": {}, "2 extra trees": {"regressor": "extra_trees",
                                                "regressor_params": {"n_estimators": 2}}}  # fmt: skip
    v = studies.planner_variants(planners, models, base={"fit_threads": 1})
    assert list(v) == ["RHEA on one tree", "RHEA on 2 extra trees", "iCEM on one tree",
                       "iCEM on 2 extra trees", "MPPI on one tree", "MPPI on 2 extra trees"]  # fmt: skip
    assert v["iCEM on 2 extra trees"] == {"fit_threads": 1, "planner": "cem", "iterations": 2,
                                          "population": 50, **models["2 extra trees"]}  # fmt: skip
    with pytest.raises(ConfigError, match=r"iCEM: 8,000"):  # unequal budgets, each one named
        studies.planner_variants({**planners, "iCEM": {"planner": "cem", "iterations": 4,
                                                        "population": 50}}, models)  # fmt: skip
    with pytest.raises(ConfigError, match="contains"):
        studies.planner_variants(planners, {"trees on a line": {}})
    with pytest.raises(ConfigError, match="population"):  # a misspelled key: the agent's error
        studies.planner_budgets({"RHEA": {"populaton": 10}})
    # two seeds x two evaluation episodes per variant, plus a label that is not a planner variant
    rows = []
    for i, label in enumerate([*v, "faithful"]):
        for seed in (0, 1):
            for ep in (0, 1):
                rows.append({"task": "T", "agent": label, "step": 100, "seed": seed,
                             "episode": ep, "return": 10.0 * i + seed})  # fmt: skip
    costs = pd.DataFrame({"task": "T", "agent": list(v), "seed": 0,
                          "ms_per_decision": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]})  # fmt: skip
    table = tables.planner_table(pd.DataFrame(rows), costs)
    assert list(table.columns) == tables.PLANNER_COLUMNS
    got = {(r.planner, r.model): (r.mean, r.ms_per_decision) for r in table.itertuples()}
    assert got[("RHEA", "one tree")] == (0.5, 1.0)
    assert got[("MPPI", "2 extra trees")] == (50.5, 6.0) and len(got) == 6
    assert (table["runs"] == 2).all()
    assert table["ms_per_decision"].notna().all()
    assert tables.planner_table(pd.DataFrame(rows))["ms_per_decision"].isna().all()
    ordered = tables.planner_table(pd.DataFrame(rows), labels=list(v))  # the order given
    assert list(dict.fromkeys(ordered["planner"])) == ["RHEA", "iCEM", "MPPI"]
    assert list(dict.fromkeys(ordered["model"])) == ["one tree", "2 extra trees"]
    assert list(dict.fromkeys(table["planner"])) == ["MPPI", "RHEA", "iCEM"]  # else: by label
    fig = plots.planner_model_plot(table)
    assert len(fig.axes) == 1 and len(fig.axes[0].get_legend().get_texts()) == 2


@pytest.mark.slow
def test_the_planner_comparison_from_a_sweep_store_is_the_direct_one(tmp_path, monkeypatch, capsys):
    """Paper scale keeps the planner comparison's learned runs in a sweep's store and its
    simulator evaluations beside them: the same numbers as computing them in the notebook; a
    second reading computes nothing; settings the file lacks fail before any compute; a planner
    that cannot act in a task is skipped by the sweep (mcts on box, mppi on discrete)."""
    import yaml

    from fml.experiment.config import load_sweep
    from fml.settings import ConfigError

    facts = dict(tasks=["CartPole-v1", "Pendulum-v1"], budgets=[200], episodes=1,
                 learned_steps=150, seeds=[0], horizon=5, planners=None)  # fmt: skip
    planners = ["rhea", "cem", "mcts", "mppi"]
    spec = {"tasks": facts["tasks"], "seeds": [0], "steps": 150, "store": str(tmp_path / "st"),
            "agents": {"dfm": [studies._planner_params(p, 200, 5) for p in planners]}}  # fmt: skip
    path = tmp_path / "planners.yaml"
    path.write_text(yaml.safe_dump(spec))
    cfg = load_sweep(str(path))
    assert len(cfg.runs) == 6 and len(cfg.skipped) == 2  # 3 planners a task
    facts["planners"] = ["rhea", "cem", "mcts"]  # CartPole's three of them
    facts["tasks"] = ["CartPole-v1"]
    nothing = studies.planner_comparison(**facts, sweep_file=str(path), compute=False)
    assert nothing.empty and "3 simulator evaluations not stored" in capsys.readouterr().out
    direct = studies.planner_comparison(**facts)
    stored = studies.planner_comparison(**facts, sweep_file=str(path), compute=True)
    key = ["world", "planner", "seed"]
    a, b = (df.sort_values(key).reset_index(drop=True) for df in (direct, stored))
    assert len(a) == 6 and a[key + ["mean_return"]].equals(b[key + ["mean_return"]])

    def no_compute(*args, **kwargs):
        raise AssertionError("computed")

    monkeypatch.setattr(studies, "evaluate_planner", no_compute)
    monkeypatch.setattr(studies, "run", no_compute)
    again = studies.planner_comparison(**facts, sweep_file=str(path), compute=False)
    assert again.equals(stored)
    with pytest.raises(ConfigError, match="no run of dfm"):
        studies.planner_comparison(**{**facts, "budgets": [400]}, sweep_file=str(path),
                                   compute=False)  # fmt: skip


def test_planner_bars_say_so_where_nothing_is_stored_yet():
    from fml.analysis import plots

    empty = pd.DataFrame(columns=["task", "world", "planner", "budget", "seed", "mean_return",
                                  "ms_per_decision"])  # fmt: skip
    fig = plots.planner_bars(empty)
    assert "no planner results stored yet" in fig.axes[0].texts[0].get_text()


@pytest.mark.slow
def test_model_accuracy_keeps_each_dataset_and_reads_it_back(tmp_path, monkeypatch, capsys):
    """Paper scale keeps each dataset's tables as computed: the same tables as computing them
    at once, read back without computing, never read for other settings."""
    facts = dict(tasks=["CartPole-v1"], sources=["random", "dfm"], setups=["tree_delta", "ridge"],
                 steps=300, seeds=[0], horizon=10, max_starts=5,
                 source_params={"dfm": {"population": 10, "horizon": 5}})  # fmt: skip
    parts = str(tmp_path / "parts")
    e0, t0 = studies.model_accuracy(**facts, parts_dir=parts, compute=False)
    assert e0.empty and t0.empty and "2 of 2 datasets not computed" in capsys.readouterr().out
    direct, _ = studies.model_accuracy(**facts)
    kept, kept_t = studies.model_accuracy(**facts, parts_dir=parts)
    assert kept.equals(direct) and len(kept_t) == 4

    def no_compute(*args, **kwargs):
        raise AssertionError("computed")

    monkeypatch.setattr(studies, "collect", no_compute)
    again, again_t = studies.model_accuracy(**facts, parts_dir=parts, compute=False)
    assert again.equals(kept) and again_t[["setup", "rows"]].equals(kept_t[["setup", "rows"]])
    other, _ = studies.model_accuracy(**{**facts, "horizon": 8}, parts_dir=parts, compute=False)
    assert other.empty  # other settings: nothing read
    # ... and, computed, kept beside the first ones, not over them
    monkeypatch.undo()
    studies.model_accuracy(**{**facts, "sources": ["random"], "horizon": 8}, parts_dir=parts)
    monkeypatch.setattr(studies, "collect", no_compute)
    assert studies.model_accuracy(**facts, parts_dir=parts, compute=False)[0].equals(kept)


@pytest.mark.slow
def test_a_stored_horizon_sweep_is_the_computed_one(tmp_path, monkeypatch):
    import yaml

    from fml.settings import ConfigError

    spec = {"tasks": ["CartPole-v1"], "seeds": [0], "steps": 150, "store": str(tmp_path / "st"),
            "agents": {"dfm": [{"fit_threads": 1, "horizon": h} for h in (3, 5)]}}  # fmt: skip
    path = tmp_path / "horizons.yaml"
    path.write_text(yaml.safe_dump(spec))
    args = dict(task="CartPole-v1", horizons=[3, 5], steps=150, seeds=[0], sweep_file=str(path))
    assert studies.horizon_sweep(**args, compute=False).empty
    direct = studies.horizon_sweep("CartPole-v1", [3, 5], 150, [0])
    stored = studies.horizon_sweep(**args)
    assert direct.equals(stored) and len(stored) == 2

    def no_compute(*a, **k):
        raise AssertionError("computed")

    monkeypatch.setattr(studies, "run", no_compute)
    assert studies.horizon_sweep(**args, compute=False).equals(stored)
    with pytest.raises(ConfigError, match="no run of dfm"):
        studies.horizon_sweep(**{**args, "horizons": [3, 7]}, compute=False)


def test_an_agent_keeps_its_colour_in_every_panel():
    """Panels that hold different agents (a partly stored sweep) colour each agent alike, and
    the one legend names every agent; the same for the planner bars' settings."""
    from matplotlib.colors import to_hex

    from fml.analysis import plots

    rows = [{"task": task, "agent": agent, "steps": s, "mean": 1.0, "ci_low": 0.0, "ci_high": 2.0}
            for task, agents in [("A", ["cem", "dqn"]), ("B", ["dfm", "dqn"])]
            for agent in agents for s in (10, 20)]  # fmt: skip
    fig = plots.sample_efficiency_plot(pd.DataFrame(rows))
    colour = [{ln.get_label(): to_hex(ln.get_color()) for ln in ax.lines} for ax in fig.axes[:2]]
    assert colour[0]["dqn"] == colour[1]["dqn"]
    assert len({colour[0]["cem"], colour[0]["dqn"], colour[1]["dfm"]}) == 3
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["cem", "dqn", "dfm"]

    bars = pd.DataFrame(
        [{"task": "A", "world": "true", "planner": "rhea", "budget": 1000, "seed": 0,
          "mean_return": 1.0, "ms_per_decision": 1.0},
         {"task": "B", "world": "learned", "planner": "rhea", "budget": 1000, "seed": 0,
          "mean_return": 2.0, "ms_per_decision": 1.0},
         {"task": "B", "world": "true", "planner": "rhea", "budget": 1000, "seed": 0,
          "mean_return": 3.0, "ms_per_decision": 1.0}])  # fmt: skip
    fig = plots.planner_bars(bars)
    # the bars of "true model, budget 1000": alone in panel A, second of two in panel B
    a = [to_hex(p.get_facecolor()) for p in fig.axes[0].patches if p.get_height() > 0]
    b = {p.get_height(): to_hex(p.get_facecolor()) for p in fig.axes[1].patches}
    assert a == [b[3.0]] and b[2.0] != b[3.0]
