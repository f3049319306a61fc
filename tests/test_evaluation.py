"""Evaluation returns during training (``fml.experiment.evaluation``): the training episodes are
those of the run without evaluation for every agent, an evaluation equals evaluating a run
trained for exactly that many steps, it survives a checkpoint, enters the identity, reaches the
store, and bad plans fail before any compute."""

from __future__ import annotations

import pandas as pd
import pytest
from interrupt import interrupted

from fml.agents import AGENTS
from fml.experiment.checkpoint import Checkpointing
from fml.experiment.evaluation import SEED_OFFSET
from fml.experiment.saved import evaluate
from fml.experiment.train import prepare, run
from fml.settings import ConfigError

# (agent, task, steps, evaluate at): every registered agent, at points past its first updates
CASES = {
    "random": ("CartPole-v1", 300, [100, 300]),
    "dfm": ("Pendulum-v1", 450, [250, 450]),
    "dfm_plus": ("CartPole-v1", 450, [250, 450], {"population": 10, "horizon": 5}),
    "dqn": ("CartPole-v1", 400, [200]),
    "sarsa": ("CartPole-v1", 400, [200]),
    "cem": ("CartPole-v1", 800, [400]),
    "naf": ("Pendulum-v1", 300, [250]),
    "ppo": ("CartPole-v1", 300, [200], {"n_steps": 64, "batch_size": 32}),
    "sac": ("Pendulum-v1", 260, [220]),
}


def test_every_agent_has_a_case():
    assert set(CASES) == set(AGENTS.names())


@pytest.mark.slow
@pytest.mark.parametrize("agent", sorted(CASES))
def test_evaluating_during_training_changes_no_training_episode(agent):
    task, steps, at, *rest = CASES[agent]
    params = rest[0] if rest else {}
    plain = run(prepare(agent, task, steps, 4, params)).episodes
    res = run(prepare(agent, task, steps, 4, params, evaluate_at=at, evaluate_episodes=2))
    pd.testing.assert_frame_equal(res.episodes, plain)
    ev = res.evaluations
    assert ev is not None and ev["step"].tolist() == sorted(at * 2)
    assert ev["episode"].tolist() == [0, 1] * len(at) and (ev["length"] > 0).all()


@pytest.mark.slow
def test_an_evaluation_is_the_agent_trained_for_exactly_that_many_steps():
    res = run(prepare("dfm", "CartPole-v1", 700, 2, evaluate_at=[300, 700], evaluate_episodes=3))
    for n in (300, 700):
        alone = run(prepare("dfm", "CartPole-v1", n, 2))
        want = evaluate(alone.agent, "CartPole-v1", 3, 2 + SEED_OFFSET)
        got = res.evaluations[res.evaluations["step"] == n]
        assert got["return"].tolist() == want["return"].tolist()
        assert got["length"].tolist() == want["length"].tolist()


@pytest.mark.slow
def test_evaluations_survive_an_interruption(tmp_path):
    spec = prepare("dfm", "CartPole-v1", 900, 3, evaluate_at=[300, 800], evaluate_episodes=2)
    want = run(spec)
    interrupted(spec, tmp_path, 200, 650)
    got = run(spec, checkpointing=Checkpointing(tmp_path, every_steps=200))
    pd.testing.assert_frame_equal(got.episodes, want.episodes)
    pd.testing.assert_frame_equal(got.evaluations, want.evaluations)


def test_an_evaluation_plan_is_part_of_the_identity_and_none_leaves_it_alone():
    base = prepare("dfm", "CartPole-v1", 1000, 0)
    ev = prepare("dfm", "CartPole-v1", 1000, 0, evaluate_at=[500, 1000])
    other = prepare("dfm", "CartPole-v1", 1000, 0, evaluate_at=[500, 1000], evaluate_episodes=5)
    assert len({base.run_id, ev.run_id, other.run_id}) == 3
    assert "evaluation" not in base.identity
    assert ev.identity["evaluation"] == {"at": [500, 1000], "episodes": 10}


@pytest.mark.parametrize("at, episodes, match", [
    ([0, 500], 10, r"evaluate\.at .* 1\.\.1000"),
    ([500, 2000], 10, r"evaluate\.at .* 1\.\.1000"),
    ([600, 500], 10, "increasing"),
    (500, 10, "list of step counts"),
    ([500], 0, r"evaluate\.episodes"),
])  # fmt: skip
def test_bad_evaluation_plans_fail_before_any_compute(at, episodes, match):
    with pytest.raises(ConfigError, match=match):
        prepare("dfm", "CartPole-v1", 1000, 0, evaluate_at=at, evaluate_episodes=episodes)


def test_a_sweep_evaluates_stores_and_validates(tmp_path):
    from fml.experiment.config import load_sweep
    from fml.experiment.store import ResultsStore
    from fml.experiment.sweep import sweep

    spec = {"tasks": ["CartPole-v1"], "agents": {"random": {}}, "seeds": [0, 1], "steps": 300,
            "store": str(tmp_path / "s"), "n_jobs": 1, "evaluate": {"at": [150], "episodes": 2}}  # fmt: skip
    report = sweep(spec, progress=False)
    assert report.ok
    ev = ResultsStore(tmp_path / "s").load_evaluations()
    assert sorted(ev["seed"].tolist()) == [0, 0, 1, 1] and set(ev["step"]) == {150}
    with pytest.raises(ConfigError, match="evaluate.*'episods'.*episodes"):
        load_sweep({**spec, "evaluate": {"at": [150], "episods": 2}})
    with pytest.raises(ConfigError, match=r"evaluate\.at"):
        load_sweep({**spec, "evaluate": {"at": [400]}})


def test_train_cli_writes_and_prints_evaluations(tmp_path, capsys):
    from fml.cli import main

    out = tmp_path / "run"
    assert main(["train", "--env", "CartPole-v1", "--agent", "random", "--steps", "200",
                 "--out", str(out), "--quiet", "--evaluate-at", "100,200",
                 "--evaluate-episodes", "2"]) == 0  # fmt: skip
    text = capsys.readouterr().out
    assert "evaluation at 100 steps: mean" in text and "evaluation at 200 steps" in text
    table = pd.read_csv(out / "evaluations.csv")
    assert table["step"].tolist() == [100, 100, 200, 200]


def test_a_sweep_evaluates_swaps_beside_its_own_evaluations(tmp_path):
    from fml.experiment.config import load_sweep
    from fml.experiment.shortfall import shortfall
    from fml.experiment.store import ResultsStore
    from fml.experiment.sweep import sweep

    small = {"population": 8, "horizon": 5}
    plain = {"tasks": ["CartPole-v1"], "agents": {"dfm": small}, "seeds": [5], "steps": 300,
             "store": str(tmp_path / "p"), "n_jobs": 1, "evaluate": {"at": [150, 300],
                                                                     "episodes": 2}}  # fmt: skip
    swaps = {**plain, "store": str(tmp_path / "s"),
             "evaluate": {"at": [150, 300], "episodes": 2,
                          "swaps": ["true simulator", "planner x4"], "swaps_at": [300]}}  # fmt: skip
    (a,), (b,) = load_sweep(plain).runs, load_sweep(swaps).runs
    assert a.run_id != b.run_id and "swaps" not in a.identity["evaluation"]
    assert b.identity["evaluation"]["swaps_at"] == [300]
    assert sweep(plain, progress=False).ok and sweep(swaps, progress=False).ok
    pst, sst = ResultsStore(tmp_path / "p"), ResultsStore(tmp_path / "s")
    # the run's training and its own evaluations are those of the run without swaps
    cols = ["episode", "step", "length", "return"]
    pd.testing.assert_frame_equal(pst.load()[cols], sst.load()[cols])
    ev_cols = ["step", "episode", "return", "length"]
    pd.testing.assert_frame_equal(pst.load_evaluations()[ev_cols], sst.load_evaluations()[ev_cols])
    sw = sst.load_swaps()
    assert set(sw["step"]) == {300} and sorted(set(sw["condition"])) == ["planner x4",
                                                                        "true simulator"]  # fmt: skip
    assert len(sw) == 4 and pst.load_swaps().empty
    # the swaps are those of the agent trained for that many steps
    alone = run(prepare("dfm", "CartPole-v1", 300, 5, small)).agent
    want = shortfall(alone, "CartPole-v1", 2, 5 + SEED_OFFSET, ["true simulator", "planner x4"])
    assert sw["return"].tolist() == want["return"].tolist()
    # swaps_episodes: each swap plays the first of the evaluation's episodes only (a new run
    # identity; the training and the run's own evaluations unchanged)
    few = {**swaps, "store": str(tmp_path / "f"),
           "evaluate": {**swaps["evaluate"], "swaps_episodes": 1}}  # fmt: skip
    (c,) = load_sweep(few).runs
    assert c.identity["evaluation"]["swaps_episodes"] == 1 and c.run_id != b.run_id
    assert sweep(few, progress=False).ok
    fst = ResultsStore(tmp_path / "f")
    pd.testing.assert_frame_equal(pst.load_evaluations()[ev_cols], fst.load_evaluations()[ev_cols])
    fw = fst.load_swaps()
    assert set(fw["episode"]) == {0} and len(fw) == 2
    first = sw[sw["episode"] == 0]
    assert fw["return"].tolist() == first["return"].tolist()
    # bad swaps fail before any compute, naming the key
    for ev, match in [({"swaps": ["oracle"]}, "swaps"), ({"swaps": "planner x4"}, "swaps"),
                      ({"swaps": ["planner x4"], "swaps_at": [200]}, "swaps_at"),
                      ({"swaps_at": [300]}, "swaps_at"),
                      ({"swaps": ["planner x4"], "swaps_episodes": 11}, "swaps_episodes"),
                      ({"swaps_episodes": 1}, "swaps_episodes")]:  # fmt: skip
        with pytest.raises(ConfigError, match=match):
            load_sweep({**plain, "evaluate": {"at": [150, 300], **ev}})
    with pytest.raises(ConfigError, match="forward-model"):
        load_sweep({**swaps, "agents": {"random": {}}})


def test_train_cli_writes_swaps_and_refuses_them_without_points(tmp_path, capsys):
    from fml.cli import main

    out = tmp_path / "run"
    base = ["train", "--env", "CartPole-v1", "--agent", "dfm", "--steps", "200", "--quiet",
            "--set", "population=8", "--set", "horizon=5", "--out", str(out)]  # fmt: skip
    assert main([*base, "--evaluate-at", "200", "--evaluate-episodes", "2",
                 "--evaluate-swaps", "true simulator,planner x4"]) == 0  # fmt: skip
    assert "at 200 steps, planner x4: mean" in capsys.readouterr().out
    sw = pd.read_csv(out / "swaps.csv")
    assert sw["condition"].tolist() == ["true simulator"] * 2 + ["planner x4"] * 2
    assert main([*base, "--evaluate-swaps", "planner x4"]) == 2
    assert "--evaluate-at" in capsys.readouterr().err
