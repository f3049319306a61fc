"""Per-agent seeds, longest-first ordering, deadlines and cost estimates of sweeps."""

import time

import pytest

from fml.cli import parse_deadline
from fml.experiment.config import load_sweep
from fml.experiment.cost import estimate, makespan
from fml.experiment.sweep import estimate_sweep, sweep
from fml.settings import ConfigError


def test_seeds_per_agent_and_unknown_agent_in_seeds():
    cfg = load_sweep({"tasks": ["CartPole-v1"], "agents": {"random": {}, "dfm": {}},
                      "seeds": {"default": [0, 1], "dfm": [5]}, "steps": 10})  # fmt: skip
    assert sorted((r.agent, r.seed) for r in cfg.runs) == [("dfm", 5), ("random", 0), ("random", 1)]
    with pytest.raises(ConfigError, match="seeds.dqn"):
        load_sweep({"tasks": ["CartPole-v1"], "agents": {"random": {}},
                    "seeds": {"default": [0], "dqn": [1]}, "steps": 10})  # fmt: skip
    with pytest.raises(ConfigError, match="default"):
        load_sweep({"tasks": ["CartPole-v1"], "agents": {"random": {}},
                    "seeds": {"random": [1]}, "steps": 10})  # fmt: skip


def test_estimates_come_from_stored_runs_else_priors():
    import pandas as pd

    stored = pd.DataFrame({"task": ["CartPole-v1"] * 2, "agent": ["dfm"] * 2,
                           "steps": [1000, 1000], "status": ["ok", "ok"],
                           "wall_s": [10.0, 30.0]})  # fmt: skip
    assert estimate("CartPole-v1", "dfm", 1000, stored).seconds == 20.0
    scaled = estimate("CartPole-v1", "dfm", 2000, stored)
    assert scaled.source.startswith("scaled") and scaled.seconds == pytest.approx(20 * 2**1.6)
    assert estimate("Pendulum-v1", "dqn", 100, stored).source in ("prior", "guess")
    assert makespan([3, 3, 2, 2, 2], 2) == 7.0  # longest first, each to the least loaded worker


def test_growing_refits_are_priced_by_the_rows_they_regrow():
    from fml.experiment.config import load_sweep
    from fml.experiment.cost import FIT_SHARE, refit_work, settings_factor

    assert refit_work(1000) == sum(range(100, 1001, 100))
    # 1% growth: every 100 steps until 10,000 rows, then fewer refits
    assert refit_work(10_000, 0.01) == refit_work(10_000)
    assert refit_work(100_000, 0.01) < 0.25 * refit_work(100_000)
    (growing,) = load_sweep({"tasks": ["CartPole-v1"], "seeds": [0], "steps": 1000, "agents": {
        "dfm": [{"refit": "growing", "refit_growth": 0.01}]}}).runs  # fmt: skip
    assert settings_factor(growing.config, 10_000) == 1.0
    share = refit_work(100_000, 0.01) / refit_work(100_000)
    assert settings_factor(growing.config, 100_000) == pytest.approx(1 - FIT_SHARE * (1 - share))


def test_a_variant_is_priced_by_its_own_runs_else_by_its_settings():
    import pandas as pd

    from fml.experiment.config import load_sweep
    from fml.experiment.cost import PRIORS, VALUE_COST, settings_factor

    cfg = load_sweep({"tasks": ["CartPole-v1"], "seeds": [0], "steps": 1000, "agents": {"dfm": [
        {}, {"regressor": "extra_trees", "regressor_params": {"n_estimators": 5}},
        {"value": "fitted"}, {"planner": "cem", "iterations": 4, "population": 50}]}})  # fmt: skip
    faithful, ensemble, value, icem = cfg.runs
    assert settings_factor(faithful.config) == 1.0 and settings_factor(None) == 1.0
    assert settings_factor(ensemble.config) == pytest.approx(4.0)
    assert settings_factor(value.config) == pytest.approx(VALUE_COST) and VALUE_COST > 1.0
    assert 1.0 < settings_factor(icem.config) < 2.0
    # no stored runs: the faithful prior times the settings' factor
    e = estimate("CartPole-v1", "dfm", 1000, None, ensemble.config_hash, ensemble.config)
    assert e.source == "prior x 4.0"
    assert e.seconds == pytest.approx(4.0 * PRIORS["CartPole-v1", "dfm"] * 0.01**1.6)
    # the variant's own stored runs win; the faithful agent still takes the cell's
    stored = pd.DataFrame({"task": ["CartPole-v1"] * 3, "agent": ["dfm"] * 3,
                           "steps": [1000] * 3, "status": ["ok"] * 3, "wall_s": [10.0, 12.0, 50.0],
                           "config_hash": [faithful.config_hash] * 2 + [ensemble.config_hash]})  # fmt: skip
    own = estimate("CartPole-v1", "dfm", 1000, stored, ensemble.config_hash, ensemble.config)
    assert (own.seconds, own.source) == (50.0, "variant stored (1)")
    assert estimate("CartPole-v1", "dfm", 1000, stored, faithful.config_hash,
                    faithful.config).source == "variant stored (2)"  # fmt: skip
    # nor by the costlier variants' runs where the index holds their configs (a store's does)
    stored["config"] = [faithful.config] * 2 + [ensemble.config]
    other = stored.assign(config_hash="another")  # the faithful agent's settings, another hash
    e = estimate("CartPole-v1", "dfm", 1000, other, faithful.config_hash, faithful.config)
    assert (e.seconds, e.source) == (11.0, "stored (2)")
    only_ensembles = other.iloc[2:]
    e = estimate("CartPole-v1", "dfm", 1000, only_ensembles, faithful.config_hash,
                 faithful.config)  # fmt: skip
    assert e.source.startswith("prior")
    # a variant without runs of its own is not priced by the other variants' runs
    v = estimate("CartPole-v1", "dfm", 1000, stored, value.config_hash, value.config)
    assert v.source == f"prior x {VALUE_COST:.1f}"
    # a preset of dfm is priced from the faithful agent's prior, by its settings
    plus = load_sweep({"tasks": ["CartPole-v1"], "seeds": [0], "steps": 1000,
                       "agents": {"dfm_plus": {}}}).runs[0]  # fmt: skip
    e = estimate("CartPole-v1", "dfm_plus", 1000, None, plus.config_hash, plus.config)
    assert e.source.startswith("prior x") and e.seconds > 0


def test_deadline_parsing():
    now = 1_000_000.0
    assert parse_deadline("2h", now) == now + 7200
    assert parse_deadline("90m", now) == now + 5400
    assert parse_deadline("10:30", now) > now
    with pytest.raises(ConfigError, match="deadline"):
        parse_deadline("soon", now)


def test_deadline_starts_only_runs_that_fit(tmp_path):
    spec = {"tasks": ["CartPole-v1"], "agents": {"random": {}, "dfm": {}}, "seeds": [0],
            "steps": 100_000, "store": str(tmp_path / "s")}  # fmt: skip
    # 100k steps: DFM's prior is 825 s, the random agent's guess 1,000 s: neither fits in 60 s
    report = sweep(spec, n_jobs=1, progress=False, deadline=time.time() + 60)
    assert report.ran == [] and len(report.left) == 2
    assert "left for later" in report.summary()
    text = estimate_sweep(spec)
    assert "2 to run" in text and "core-hours" in text
    # 300 steps: the random run's guess (3 s) fits, DFM's scaled prior (~0.1 s) too
    small = {**spec, "steps": 300}
    report = sweep(small, n_jobs=1, progress=False, deadline=time.time() + 120)
    assert len(report.ran) == 2 and not report.left
    assert "0 to run" in estimate_sweep(small)


def test_a_checkpointed_run_counts_only_what_is_left():
    from fml.experiment.cost import fraction_left

    assert fraction_left("random", 0, 1000) == 1.0
    assert fraction_left("random", 250, 1000) == pytest.approx(0.75)
    # DFM's later steps cost more (cost law steps**1.6): half the steps is less than half the cost
    assert fraction_left("dfm", 500, 1000) == pytest.approx(1 - 0.5**1.6)
    assert fraction_left("dfm", 1000, 1000) == 0.0


def test_a_checkpointed_run_keeps_the_evaluations_still_ahead_of_it():
    from fml.experiment.cost import evaluation_decisions, fraction_left, prior_parts, work_left
    from fml.experiment.evaluation import Evaluation

    ev = Evaluation(at=(20_000, 50_000, 100_000), episodes=10,
                    swaps=("planner x4",), swaps_at=(100_000,), swaps_episodes=3)  # fmt: skip
    task = "fml/AcrobotHeight-v1"  # episodes of at most 500 steps
    assert evaluation_decisions(task, ev) == 3 * 10 * 500 + 3 * 500 * 4.0
    assert evaluation_decisions(task, ev, after=50_000) == 10 * 500 + 3 * 500 * 4.0
    assert evaluation_decisions(task, ev, after=100_000) == 0.0
    train_s, eval_s = prior_parts(task, "dfm", 100_000, None, ev)
    assert train_s == pytest.approx(2600.0) and eval_s > 0
    # 98% of the steps done: the training nearly is, the last evaluation (11k of 21k decisions)
    # is not
    near = work_left(task, "dfm", 98_000, 100_000, None, ev)
    expected = (train_s * fraction_left("dfm", 98_000, 100_000) + eval_s * 11_000 / 21_000) / (
        train_s + eval_s
    )
    assert near == pytest.approx(expected)
    assert near > 1.5 * fraction_left("dfm", 98_000, 100_000)  # more than the steps alone
    assert work_left(task, "dfm", 0, 100_000, None, ev) == pytest.approx(1.0)
    assert work_left(task, "dfm", 100_000, 100_000, None, ev) == 0.0
    # without an evaluation (or a prior), only the steps count
    assert work_left(task, "dfm", 50_000, 100_000) == fraction_left("dfm", 50_000, 100_000)
    assert work_left("NoSuchTask-v0", "dfm", 50_000, 100_000, None, ev) == fraction_left(
        "dfm", 50_000, 100_000
    )


def test_checkpointed_runs_go_first_nearest_to_the_end_first_then_longest_first():
    from fml.experiment.sweep import run_order

    queue = [("fresh short", False, 10.0), ("started far", True, 500.0),
             ("fresh long", False, 900.0), ("started near", True, 20.0)]  # fmt: skip
    order = sorted(queue, key=lambda q: run_order(q[1], q[2]))
    assert [q[0] for q in order] == ["started near", "started far", "fresh long", "fresh short"]


def test_a_sweep_finishes_the_run_nearest_its_end_first(tmp_path):
    spec = {"tasks": ["CartPole-v1"], "agents": {"random": [{}]}, "seeds": [0, 1, 2],
            "steps": 300, "store": str(tmp_path / "s")}  # fmt: skip
    runs = load_sweep(spec).runs
    for run, step in ((runs[0], 100), (runs[1], 250)):  # the later in file order is nearer its end
        folder = tmp_path / "s" / ".checkpoints" / run.run_id
        folder.mkdir(parents=True)
        (folder / f"checkpoint-{step:010d}.pkl").write_bytes(b"torn")  # a fresh start, warned
    with pytest.warns(UserWarning, match="bad checkpoint"):
        report = sweep(spec, n_jobs=1, progress=False)
    assert report.ran == [runs[1].run_id, runs[0].run_id, runs[2].run_id]


def test_agents_filter_keeps_run_ids_and_names_an_unknown_agent():
    from fml.experiment.sweep import only_agents

    cfg = load_sweep({"tasks": ["CartPole-v1"], "agents": {"random": {}, "dfm": {}},
                      "seeds": [0, 1], "steps": 10})  # fmt: skip
    dfm = only_agents(cfg, ["dfm"])
    assert {r.agent for r in dfm.runs} == {"dfm"} and len(dfm.runs) == 2
    assert {r.run_id for r in dfm.runs} <= {r.run_id for r in cfg.runs}
    assert only_agents(cfg, None) is cfg
    with pytest.raises(ConfigError, match="dqn"):
        only_agents(cfg, ["dqn"])


def test_tasks_filter_keeps_run_ids_and_names_a_misspelled_task():
    from fml.experiment.sweep import only_agents

    cfg = load_sweep({"tasks": ["CartPole-v1", "Pendulum-v1"], "agents": {"random": {}},
                      "seeds": [0, 1], "steps": 10})  # fmt: skip
    pend = only_agents(cfg, None, ["Pendulum-v1"])
    assert {r.task for r in pend.runs} == {"Pendulum-v1"} and len(pend.runs) == 2
    assert {r.run_id for r in pend.runs} <= {r.run_id for r in cfg.runs}
    with pytest.raises(ConfigError, match="did you mean 'Pendulum-v1'"):
        only_agents(cfg, None, ["Pendulum-v2"])


def test_a_prior_priced_run_pays_for_its_evaluation_episodes_and_swaps():
    import pandas as pd

    from fml.experiment.config import load_sweep
    from fml.experiment.cost import FIT_SHARE, PRIORS, evaluation_decisions

    def one(evaluate):
        spec = {"tasks": ["CartPole-v1"], "seeds": [0], "steps": 1000, "agents": {"dfm": {}}}
        (r,) = load_sweep({**spec, **({"evaluate": evaluate} if evaluate else {})}).runs
        return r

    bare = one(None)
    ev = one({"at": [500, 1000], "episodes": 10})
    sw = one({"at": [500, 1000], "episodes": 10, "swaps": ["true simulator", "planner x4",
                                                           "without the value"],
              "swaps_at": [1000], "swaps_episodes": 2})  # fmt: skip
    # CartPole's episodes end by step 500: two points x 10 episodes x 500 decisions; the swaps:
    # 2 episodes each, the simulator 1x, four times the plans 4x, no value to go without
    assert evaluation_decisions("CartPole-v1", ev.evaluation, ev.config) == 10_000
    assert evaluation_decisions("CartPole-v1", sw.evaluation, sw.config) == 10_000 + 1000 * 5
    # LunarLander cannot be set to a state: no simulator swap
    assert evaluation_decisions("LunarLander-v3", sw.evaluation, sw.config) == 20_000 + 2000 * 4
    base = estimate("CartPole-v1", "dfm", 1000, None, bare.config_hash, bare.config)
    e = estimate("CartPole-v1", "dfm", 1000, None, ev.config_hash, ev.config, ev.evaluation)
    per = (1 - FIT_SHARE) * PRIORS["CartPole-v1", "dfm"] / 100_000 * 0.01**0.6
    assert e.seconds == pytest.approx(base.seconds + 10_000 * per)
    assert e.source == "prior + 10k evaluation decisions"
    # stored runs already include their evaluations
    stored = pd.DataFrame({"task": ["CartPole-v1"], "agent": ["dfm"], "steps": [1000],
                           "status": ["ok"], "wall_s": [10.0], "config_hash": [ev.config_hash]})  # fmt: skip
    assert estimate("CartPole-v1", "dfm", 1000, stored, ev.config_hash, ev.config,
                    ev.evaluation).seconds == 10.0  # fmt: skip
