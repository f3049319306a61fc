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


def test_evaluation_table_scores_each_run_then_resamples_runs():
    import numpy as np
    import pandas as pd

    from fml.analysis.tables import evaluation_table

    rows = [("T", "a", 100, s, e, r) for s, rets in ((0, (1.0, 3.0)), (1, (5.0, 7.0)))
            for e, r in enumerate(rets)]  # fmt: skip
    rows += [("T", "a", 200, 0, 0, 10.0), ("T", "b", 100, 0, 0, -1.0)]
    ev = pd.DataFrame(rows, columns=["task", "agent", "step", "seed", "episode", "return"])
    t = evaluation_table(ev).set_index(["agent", "steps"])
    assert t.loc[("a", 100), "runs"] == 2 and t.loc[("a", 100), "mean"] == 4.0  # runs 2.0, 6.0
    assert 2.0 <= t.loc[("a", 100), "ci_low"] < 4.0 < t.loc[("a", 100), "ci_high"] <= 6.0
    assert t.loc[("a", 200), "mean"] == 10.0 and t.loc[("b", 100), "ci_low"] == -1.0
    assert np.isfinite(t["mean"]).all()


def test_ablation_runs_refuse_a_sweep_run_that_is_no_variant(tmp_path):
    import pytest

    from fml.experiment.studies import ablation_runs
    from fml.settings import ConfigError

    f = tmp_path / "s.yaml"
    f.write_text("tasks: [CartPole-v1]\nagents: {dfm: [{horizon: 7}]}\nseeds: [0]\nsteps: 100\n"
                 f"store: {tmp_path / 'st'}\nevaluate: {{at: [100], episodes: 1}}\n")  # fmt: skip
    with pytest.raises(ConfigError, match="none of the variants"):
        ablation_runs({"faithful": {}}, [], [], 0, [], sweep_file=str(f), compute=False)


def test_ablation_variants_may_name_another_agent(tmp_path):
    """A variant's "agent" key runs that agent; its runs are labelled by (agent, parameters), so
    the same parameters under two agents are two variants."""
    from fml.experiment.studies import ablation_runs

    f = tmp_path / "s.yaml"
    f.write_text("tasks: [CartPole-v1]\nagents: {dfm: {horizon: 7}, dfm_plus: {horizon: 7}}\n"
                 f"seeds: [0]\nsteps: 100\nstore: {tmp_path / 'st'}\n"
                 "evaluate: {at: [100], episodes: 1}\n")  # fmt: skip
    variants = {"faithful": {"horizon": 7}, "plus": {"agent": "dfm_plus", "horizon": 7}}
    _, _, _, summary = ablation_runs(variants, [], [], 0, [], sweep_file=str(f), compute=False)
    assert "2 runs" in summary


def test_ablation_runs_over_two_budgets_take_the_longer_run(tmp_path):
    """Two sweep files of one store that run the same variants at 300 and 600 steps: the
    600-step runs serve both (the 300-step evaluations are in them, identical), each variant and
    seed counted once; files of two stores are refused."""
    import pytest

    from fml.experiment.studies import ablation_runs
    from fml.settings import ConfigError

    def sweep_file(name, steps, at, store="st"):
        f = tmp_path / f"{name}.yaml"
        f.write_text("tasks: [CartPole-v1]\nagents: {dfm: [{horizon: 5, population: 10}]}\n"
                     f"seeds: [0, 1]\nsteps: {steps}\nstore: {tmp_path / store}\n"
                     f"evaluate: {{at: {at}, episodes: 1}}\n")  # fmt: skip
        return str(f)

    short, long = sweep_file("short", 300, [300]), sweep_file("long", 600, [300, 600])
    variants = {"small": {"horizon": 5, "population": 10}}
    ablation_runs(variants, [], [], 0, [], sweep_file=short, compute=True, n_jobs=1)
    _, ev_short, _, _ = ablation_runs(variants, [], [], 0, [], sweep_file=short, compute=False)
    episodes, ev, costs, summary = ablation_runs(variants, [], [], 0, [],
                                                 sweep_file=[short, long], compute=True, n_jobs=1)  # fmt: skip
    assert len(costs) == 2 and ev["run_id"].nunique() == 2  # one run a seed: the 600-step one
    assert sorted(set(ev["step"])) == [300, 600] and episodes["step"].max() > 300
    assert "2 shorter stored runs served by longer runs" in summary and "are identical" in summary
    at300 = ev[ev["step"] == 300].sort_values(["seed", "episode"])["return"].to_numpy()
    assert (at300 == ev_short.sort_values(["seed", "episode"])["return"].to_numpy()).all()
    with pytest.raises(ConfigError, match="different stores"):
        ablation_runs(variants, [], [], 0, [], compute=False,
                      sweep_file=[short, sweep_file("other", 600, [600], store="st2")])  # fmt: skip


def test_goal_table_pairs_seeds_and_measures_the_shortfall():
    import numpy as np
    import pandas as pd

    from fml.analysis.tables import goal_table

    # per seed (mean of its episodes): plus 10, 20, 30 ; base 5, 25, 15 at step 100
    rows = [
        ("T", "plus", 100, s, e, r)
        for s, rets in ((0, (8.0, 12.0)), (1, (20.0,)), (2, (30.0,)))
        for e, r in enumerate(rets)
    ]
    rows += [("T", "base", 100, s, 0, r) for s, r in ((0, 5.0), (1, 25.0), (2, 15.0))]
    rows += [("T", "plus", 200, 0, 0, 50.0), ("U", "base", 100, 0, 0, 1.0)]  # fmt: skip
    ev = pd.DataFrame(rows, columns=["task", "agent", "step", "seed", "episode", "return"])
    g = goal_table(ev, "plus", "base", {"T": {"steps": 100, "goal": 25.0}}).set_index("steps")
    assert list(g.index) == [100, 200]  # task U has no candidate runs: no row
    r = g.loc[100]
    assert r["runs"] == 3 and r["mean"] == 20.0 and r["baseline_mean"] == 15.0
    assert r["diff"] == 5.0 and r["seeds_better"] == "2 of 3"  # +5, -5, +15
    assert r["diff_ci_low"] >= -5.0 and r["diff_ci_high"] <= 15.0
    assert r["goal"] == 25.0 and not r["reached"] and r["short_by"] == 5.0
    late = g.loc[200]  # no baseline, no goal at this step
    assert late["mean"] == 50.0 and np.isnan(late["baseline_mean"]) and np.isnan(late["goal"])


def test_preset_choice_normalises_per_task_and_needs_every_task():
    import pandas as pd
    import pytest

    from fml.analysis.tables import preset_choice

    goals = {"A": 500.0, "B": -100.0}
    # per task (mean over seeds 0-1 and steps 5, 10): base A 300, B -400
    rows = [("A", "base", st, s, 300.0) for st in (5, 10) for s in (0, 1)]
    rows += [("B", "base", st, s, -400.0) for st in (5, 10) for s in (0, 1)]
    # x: A at the goal (1.0), B no better than base (0.0): score 0.5
    rows += [("A", "x", st, s, 500.0) for st in (5, 10) for s in (0, 1)]
    rows += [("B", "x", st, s, -400.0) for st in (5, 10) for s in (0, 1)]
    # y: A 400 (0.5), B -250 at step 5 and -150 at 10 (mean -200: 2/3): score 7/12
    rows += [("A", "y", st, s, 400.0) for st in (5, 10) for s in (0, 1)]
    rows += [("B", "y", st, s, r) for st, r in ((5, -250.0), (10, -150.0)) for s in (0, 1)]
    # z: the best score, but seed 1 missing on B: not complete, never chosen
    rows += [("A", "z", st, s, 500.0) for st in (5, 10) for s in (0, 1)]
    rows += [("B", "z", st, 0, -100.0) for st in (5, 10)]
    ev = pd.DataFrame(rows, columns=["task", "agent", "step", "seed", "return"])
    out = preset_choice(ev, "base", goals).set_index("candidate")
    assert out.loc["x", "A"] == 1.0 and out.loc["x", "B"] == 0.0
    assert out.loc["y", "score"] == pytest.approx(7 / 12)
    assert out.loc["z", "score"] == 1.0 and not out.loc["z", "complete"]
    assert list(out.index[out["chosen"]]) == ["y"]
    # within the tie margin the cheaper one is chosen
    tied = preset_choice(ev, "base", goals, tie=0.1, cost={"x": 1.0, "y": 3.0})
    assert list(tied.loc[tied["chosen"], "candidate"]) == ["x"]
    # tied at equal cost: the higher score (y, 7/12 against x's 1/2), whichever is listed first
    for names in (["x", "y"], ["y", "x"]):
        even = preset_choice(ev, "base", goals, candidates=names, tie=0.1,
                             cost={"x": 2.0, "y": 2.0})  # fmt: skip
        assert list(even.loc[even["chosen"], "candidate"]) == ["y"]
    # a candidate costing more than max_cost is not eligible: the next best is chosen
    capped = preset_choice(ev, "base", goals, cost={"x": 1.0, "y": 3.5}, max_cost=3.0)
    capped = capped.set_index("candidate")
    assert not capped.loc["y", "eligible"] and capped.loc["x", "eligible"]
    assert list(capped.index[capped["chosen"]]) == ["x"]
    # the steps chosen: at step 10 alone y's B is 5/6
    late = preset_choice(ev, "base", goals, steps=[10]).set_index("candidate")
    assert late.loc["y", "B"] == pytest.approx(250 / 300)
    with pytest.raises(ValueError, match="baseline"):
        preset_choice(ev, "nobody", goals)


def test_preset_runs_refuse_the_tuning_seeds_before_computing(tmp_path):
    import pytest

    from fml.experiment.studies import preset_runs
    from fml.settings import ConfigError

    with pytest.raises(ConfigError, match=r"\[100\]"):
        preset_runs({"faithful": {}}, ["CartPole-v1"], [0, 100], 100, [100], tuned_on=[100, 101],
                    store=str(tmp_path / "st"))  # fmt: skip
    assert not (tmp_path / "st").exists()


def test_runs_stamp_says_what_the_runs_are_not_what_the_parameters_said():
    import pandas as pd

    from fml.analysis.plots import runs_stamp

    ep = pd.DataFrame({"seed": [101, 100, 101], "step": [400, 10000, 9000]})
    assert runs_stamp("paper", ep, ["a", "b"]) == (
        "fml · scale paper · steps 10000 · seeds [100, 101] · variants ['a', 'b']")  # fmt: skip


def test_saving_an_unchanged_figure_twice_gives_the_same_bytes(tmp_path):
    """Regenerated figures stay unchanged in git when their content is (no PDF timestamp)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fml.analysis.plots import save

    def draw(folder):
        fig, ax = plt.subplots()
        ax.plot([0, 1, 2], [1, 0, 2])
        out = save(fig, "f", folder, stamp="scale: test")
        plt.close(fig)
        return [p.read_bytes() for p in out]

    first, second = draw(tmp_path / "a"), draw(tmp_path / "b")
    assert [p[:4] for p in first] == [b"\x89PNG", b"%PDF"]
    assert first == second
    assert b"CreationDate" not in first[1]


def test_projected_cost_sums_decisions_refits_and_value_fits():
    """A flat hand-built table: 2 ms a decision, 1 s a refit, 0.5 s a value fit (the
    '+ value' kind refits its value every 500 steps): a 1,000-step run is 1,000 decisions, 10
    refits (every 100 rows), 2 value fits."""
    import pandas as pd
    import pytest

    from fml.experiment.cost import PIECE_COST_TABLE, projected_ratios, projected_seconds

    rows = [{"task": "T", "kind": k, "rows": n, "ms_per_decision": ms, "fit_s": 1.0,
             "value_fit_s": v} for n in (100, 1000)
            for k, ms, v in (("faithful", 2.0, 0.0), ("+ value", 4.0, 0.5))]  # fmt: skip
    table = pd.DataFrame(rows)
    sec = projected_seconds(table, 1000, {"+ value": 500})
    assert sec["faithful"] == pytest.approx(1000 * 2e-3 + 10 * 1.0)
    assert sec["+ value"] == pytest.approx(1000 * 4e-3 + 10 * 1.0 + 2 * 0.5)
    r = projected_ratios(table, 1000).set_index("kind")["ratio"]
    assert r["faithful"] == 1.0 and r["+ value"] == pytest.approx(15.0 / 12.0)
    # the kept measurements: growing refits make every kind's 100k run cheaper than its fixed
    # one, the faithful agent's fixed schedule is 1.0 on every task
    fixed = projected_ratios(PIECE_COST_TABLE, 100_000).set_index(["task", "kind"])["ratio"]
    grow = projected_ratios(PIECE_COST_TABLE, 100_000, 0.01).set_index(["task", "kind"])["ratio"]
    assert (fixed.xs("faithful", level="kind") == 1.0).all()
    assert len(fixed) == 45 and (grow < fixed).all()


def test_projected_ratios_of_several_tables_price_each_kind_over_its_own_tables_baseline():
    """Two hand-built tables measured apart: the second's new kind is priced over the second's
    faithful agent (not the first's), a kind both have comes from the first; the kept tables
    price the kind with learned ends on the discrete tasks, and the older kinds as before."""
    import pandas as pd
    import pytest

    from fml.experiment.cost import PIECE_COST_TABLE, PIECE_COST_TABLES, projected_ratios

    def table(specs):
        return pd.DataFrame([{"task": "T", "kind": k, "rows": n, "ms_per_decision": ms,
                              "fit_s": 0.0, "value_fit_s": 0.0}
                             for n in (100, 1000) for k, ms in specs])  # fmt: skip

    first = table([("faithful", 1.0), ("ensemble", 3.0)])
    second = table([("faithful", 2.0), ("ensemble", 4.0), ("new", 8.0)])
    r = projected_ratios([first, second], 1000).set_index("kind")["ratio"]
    assert r["new"] == pytest.approx(4.0) and r["ensemble"] == pytest.approx(3.0)
    assert r["faithful"] == 1.0 and len(r) == 3
    with pytest.raises(ValueError, match="no cost tables"):
        projected_ratios([], 1000)
    kept = projected_ratios(PIECE_COST_TABLES, 100_000, 0.01).set_index(["task", "kind"])
    old = projected_ratios(PIECE_COST_TABLE, 100_000, 0.01).set_index(["task", "kind"])
    pd.testing.assert_series_equal(kept["ratio"].loc[old.index], old["ratio"])
    ends = kept.xs("+ pessimism + learned ends", level="kind")["ratio"]
    assert set(ends.index) == {"CartPole-v1", "fml/AcrobotHeight-v1", "LunarLander-v3"}
    assert (ends > 1.0).all()


def test_preset_rechoice_scores_each_half_on_its_own_tasks_and_waits_for_missing_ones():
    import numpy as np
    import pandas as pd
    import pytest

    from fml.experiment.studies import preset_rechoice

    rows = []
    for task, base, goal in (("A", 0.0, 100.0), ("B", -100.0, 0.0), ("P", -300.0, -100.0)):
        for agent, frac in (("faithful", 0.0), ("x", 0.5), ("y", 1.0)):
            for seed in (0, 1):
                rows.append((task, agent, 10, seed, base + frac * (goal - base)))
    ev = pd.DataFrame(rows, columns=["task", "agent", "step", "seed", "return"])
    ev.loc[(ev.task == "B") & (ev.agent == "y"), "return"] = -100.0  # y: 0 on B
    costs = pd.DataFrame([{"task": t, "kind": k, "rows": 100, "ms_per_decision": ms,
                           "fit_s": 0.0, "value_fit_s": 0.0}
                          for t in "ABP" for k, ms in (("faithful", 1.0), ("x", 2.0),
                                                       ("yy", 5.0 if t == "B" else 1.0))])  # fmt: skip
    halves = {"d": {"A": 100, "B": 0}, "c": {"P": -100, "Q": 0}}
    table, summary = preset_rechoice(ev, halves, cost_as={"y": "yy"}, cost_table=costs,
                                     run_steps=100, growth=0.0)  # fmt: skip
    d = table[table.half == "d"].set_index("candidate")
    # x: 0.5 on both (score 0.5); y: 1 on A, 0 on B (0.5): tied, x the cheaper (2x against
    # y's worst task, 5x)
    assert d.loc["x", "score"] == pytest.approx(0.5) and d.loc["y", "score"] == pytest.approx(0.5)
    assert d.loc["y", "cost"] == pytest.approx(5.0) and d.loc["x", "cost"] == pytest.approx(2.0)
    assert list(d.index[d["chosen"]]) == ["x"] and "d: chosen 'x'" in summary
    assert "tied" not in summary  # y is over the default cost cap (3x): x won outright
    # under a higher cap y is eligible: the summary says the tie-break decided, and against whom
    _, tie_summary = preset_rechoice(ev, halves, cost_as={"y": "yy"}, cost_table=costs,
                                     run_steps=100, growth=0.0, max_cost=10.0)  # fmt: skip
    assert ("d: chosen 'x' (score 0.50, cost 2.00x); tied within 0.02 with 'y' (score 0.50, "
            "cost 5.00x): the cheapest chosen") in tie_summary  # fmt: skip
    # the cost cap: y above it is not eligible
    capped, capped_summary = preset_rechoice(ev, halves, cost_as={"y": "yy"}, cost_table=costs,
                                             run_steps=100, growth=0.0, max_cost=4.0)  # fmt: skip
    assert not capped.set_index(["half", "candidate"]).loc[("d", "y"), "eligible"]
    assert "tied" not in capped_summary
    # half c: the faithful agent has no runs on Q yet: scored on P, nothing chosen
    c = table[table.half == "c"].set_index("candidate")
    assert c.loc["y", "P"] == pytest.approx(1.0) and np.isnan(c.loc["y", "Q"])
    assert not c["chosen"].any() and not c["complete"].any()
    assert "c: no choice yet" in summary and "['Q']" in summary
    # half d with a candidate z that lacks B: it could win once its runs are in, so nothing
    # is chosen yet; the summary names z and the complete candidate ahead
    more = pd.DataFrame([("A", "z", 10, s, 100.0) for s in (0, 1)], columns=ev.columns)
    waiting, summary = preset_rechoice(pd.concat([ev, more]), {"d": halves["d"]},
                                       cost_as={"y": "yy"}, cost_table=costs, run_steps=100,
                                       growth=0.0)  # fmt: skip
    assert not waiting["chosen"].any()
    assert not waiting.set_index("candidate").loc["z", "complete"]
    assert "d: no choice yet, 1 of 3 candidates lack runs ('z')" in summary
    assert "ahead of the complete ones: 'x' (score 0.50)" in summary
    # the faithful agent lacks seed 1 on B, which the candidates have: its mean there could
    # still move every score, so nothing is chosen, and the summary names the task and seed
    early = ev[~((ev.task == "B") & (ev.agent == "faithful") & (ev.seed == 1))]
    base_short, summary = preset_rechoice(early, {"d": halves["d"]}, cost_as={"y": "yy"},
                                          cost_table=costs, run_steps=100, growth=0.0)  # fmt: skip
    assert not base_short["chosen"].any() and not base_short["complete"].any()
    assert "d: no choice yet, 'faithful' lacks runs the candidates have (B: seeds [1])" in summary
    # the figure: a panel per half, its title the choice, a row per candidate saying why it
    # cannot be chosen
    from fml.analysis import plots

    fig = plots.preset_choice_plot(table)
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == ["d half (chosen: x)", "c half (no choice yet)"]
    rows = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert sorted(rows) == ["x", "y (cost 5.0x)"]  # y over the default cap (3x)
    fig = plots.preset_choice_plot(waiting)
    assert fig.axes[0].get_title() == "d half (no choice yet)"
    assert "z (runs missing)" in [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert plots.preset_choice_plot(table.iloc[:0]).axes  # nothing yet: a figure that says so
    from fml.settings import ConfigError

    with pytest.raises(ConfigError, match="extra_sweep_file"):
        preset_rechoice(ev, halves, extra_variants={"z": {}}, cost_table=costs)


def test_preset_status_says_whether_a_chosen_half_is_the_preset_in_the_code():
    import pandas as pd
    import pytest

    from fml.experiment.studies import preset_status
    from fml.settings import ConfigError

    et5 = {"fit_threads": 1, "regressor": "extra_trees", "regressor_params": {"n_estimators": 5}}
    variants = {
        "+ exploration": {**et5, "optimism": 1.0},  # in no version of the preset
        "preset (dfm_plus)": {"agent": "dfm_plus", "fit_threads": 1},
        # the box preset spelled out as dfm parameters: the same agent
        "iCEM on 5 extra trees": {
            **et5,
            "planner": "cem",
            "iterations": 2,
            "population": 50,
            "discount": 0.99,
        },
    }

    def table(rows):
        return pd.DataFrame(rows, columns=["half", "candidate", "chosen"])

    got = preset_status(table([("discrete", "+ exploration", True),
                               ("discrete", "preset (dfm_plus)", False),
                               ("box", "preset (dfm_plus)", True)]), variants)  # fmt: skip
    assert got[0].startswith("discrete: the rule chose '+ exploration', which is NOT the preset")
    assert got[1] == "box: the rule chose 'preset (dfm_plus)', which is the preset"
    got = preset_status(table([("box", "iCEM on 5 extra trees", True),
                               ("discrete", "+ exploration", False)]), variants)  # fmt: skip
    assert got == ["box: the rule chose 'iCEM on 5 extra trees', which is the preset",
                   "discrete: no choice yet; the preset stays as it is"]  # fmt: skip
    with pytest.raises(ConfigError, match="'unknown' is not among the variants"):
        preset_status(table([("box", "unknown", True)]), variants)


def test_long_goal_runs_read_a_stored_sweep_with_its_swaps_beside_their_own_episodes(tmp_path):
    """The notebook's 100k goals: the stored runs of a long sweep, read only (a run not made is
    listed, not computed); each swapped evaluation has, as "as trained", the same episodes of
    the run's own evaluation, so that the shortfall table pairs them."""
    from fml.experiment import shortfall
    from fml.experiment.studies import long_goal_runs
    from fml.experiment.sweep import sweep

    small = {"horizon": 5, "population": 10}
    f = tmp_path / "long.yaml"
    f.write_text("tasks: [CartPole-v1]\nagents: {dfm: {horizon: 5, population: 10}}\n"
                 f"seeds: [0]\nsteps: 300\nstore: {tmp_path / 'st'}\n"
                 "evaluate: {at: [150, 300], episodes: 2, swaps: [true simulator],"
                 " swaps_at: [300], swaps_episodes: 1}\n")  # fmt: skip
    ev, swaps, summary = long_goal_runs({"plus": small}, str(f), store=str(tmp_path / "st"))
    assert ev.empty and swaps.empty and "1 to run" in summary  # nothing is computed here
    sweep(str(f))
    # the notebook's own store is another folder: both tables come from the sweep file's store
    # (the swaps were once read from the notebook's, and the 100k shortfall table came out empty)
    ev, swaps, summary = long_goal_runs({"plus": small}, str(f), store=str(tmp_path / "nb"))
    assert set(ev["agent"]) == {"plus"} and sorted(set(ev["step"])) == [150, 300]
    assert len(ev) == 4 and "1 stored" in summary
    assert sorted(swaps["condition"]) == ["as trained", "true simulator"]
    own = swaps[swaps["condition"] == "as trained"].iloc[0]
    first = ev[(ev["step"] == 300) & (ev["episode"] == own["episode"])].iloc[0]
    assert own["return"] == first["return"] and own["agent"] == "plus"
    table = shortfall.shortfall_table(swaps)
    assert list(table["condition"]) == ["as trained", "true simulator"]
    ev, swaps, summary = long_goal_runs({"plus": small}, "")
    assert ev.empty and swaps.empty and "no long goal runs" in summary
