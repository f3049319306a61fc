"""Why a trained agent falls short: the same agent evaluated with one part swapped."""

import numpy as np
import pandas as pd
import pytest

from fml.experiment.evaluation import SEED_OFFSET
from fml.experiment.shortfall import CONDITIONS, shortfall, shortfall_runs, shortfall_table, swapped
from fml.experiment.train import prepare, run
from fml.settings import ConfigError

SMALL = {"population": 8, "horizon": 5, "value": "fitted", "value_interval": 100}


@pytest.fixture(scope="module")
def trained():
    spec = prepare("dfm", "CartPole-v1", 400, 2, SMALL, evaluate_at=[400], evaluate_episodes=2)
    return run(spec)


def test_as_trained_is_the_runs_own_evaluation(trained):
    own = trained.evaluations
    df = shortfall(trained.agent, "CartPole-v1", 2, 2 + SEED_OFFSET, ["as trained"])
    assert list(df["return"]) == list(own["return"]) and list(df["length"]) == list(own["length"])


def test_each_swap_changes_one_part_and_leaves_the_agent(trained):
    from fml.models.simulator import SimulatorModel

    agent = trained.agent
    world = agent.eval_world
    sim = swapped(agent, "true simulator", "CartPole-v1")
    assert isinstance(sim.eval_world.inner, SimulatorModel)  # the value still scores its end
    assert sim.eval_world.value is agent.value
    big = swapped(agent, "planner x4", "CartPole-v1")
    assert big.new_extra().config.population == 4 * agent.new_extra().config.population
    assert big.eval_world is world
    both = swapped(agent, "true simulator + planner x4", "CartPole-v1")
    assert isinstance(both.eval_world.inner, SimulatorModel)
    assert both.new_extra().config.population == 32
    bare = swapped(agent, "without the value", "CartPole-v1")
    assert bare.eval_world is agent.model
    assert agent.eval_world is world and agent.new_extra().config.population == 8
    # no simulator for LunarLander; no value to drop from an agent without one
    assert swapped(agent, "true simulator", "LunarLander-v3") is None
    plain = run(prepare("dfm", "CartPole-v1", 150, 0, {"population": 8, "horizon": 5})).agent
    assert swapped(plain, "without the value", "CartPole-v1") is None
    with pytest.raises(ConfigError, match="condition"):
        swapped(agent, "oracle", "CartPole-v1")


def test_the_true_simulator_plays_cartpole_where_the_unfitted_model_cannot():
    # no model fitted yet (the agent acts at random); the same planner on the task itself
    # balances the pole (~230 with 16 plans of 20 steps)
    never = {
        "population": 16,
        "horizon": 20,
        "refit_interval": 10**6,
        "refit_on_episode_end": False,
    }
    df = shortfall_runs("CartPole-v1", "dfm", never, [0], 60,
                        episodes=2, conditions=["as trained", "true simulator"])  # fmt: skip
    t = shortfall_table(df).set_index("condition")
    assert list(df.columns[:5]) == ["task", "agent", "seed", "step", "condition"]
    assert t.loc["true simulator", "mean"] >= 100 > t.loc["as trained", "mean"]
    assert t.loc["true simulator", "gain"] > 0 and t.loc["as trained", "gain"] == 0


def test_bad_input_fails_before_training():
    with pytest.raises(ConfigError, match="oracle"):
        shortfall_runs("CartPole-v1", "dfm", {}, [0], 100, conditions=["oracle"])
    with pytest.raises(ConfigError, match="planner"):
        shortfall_runs("CartPole-v1", "random", {}, [0], 100)
    with pytest.raises(ConfigError, match="horizn"):
        shortfall_runs("CartPole-v1", "dfm", {"horizn": 3}, [0], 100)
    assert set(CONDITIONS) >= {"as trained", "true simulator"}
    assert isinstance(shortfall_table(pd.DataFrame(columns=["task", "step", "condition", "seed",
                                                            "return"])), pd.DataFrame)  # fmt: skip


def test_a_kept_table_is_read_only_for_the_config_it_was_computed_from(tmp_path, monkeypatch):
    """The tables ``shortfall_study`` keeps carry the resolved config's hash: the same agent
    and parameters once ``dfm_plus``'s newest version has changed are another config, and its
    table is computed again, not read as the old one's."""
    import fml.agents.dfm as dfm
    from fml.experiment import shortfall as sf

    calls = []

    def fake_runs(task, agent, params, seeds, steps, episodes, conditions, progress=False):
        calls.append(task)
        return pd.DataFrame({"task": [task], "agent": [agent], "seed": [0], "step": [steps],
                             "condition": ["as trained"], "episode": [0],
                             "return": [float(len(calls))], "length": [1]})  # fmt: skip

    def study(task, compute=True):
        return sf.shortfall_study("dfm_plus", {}, {task: 200}, [0], 1, folder=str(tmp_path),
                                  compute=compute)  # fmt: skip

    monkeypatch.setattr(sf, "shortfall_runs", fake_runs)
    monkeypatch.setattr(dfm, "DFM_PLUS_VERSION", 1)
    study("CartPole-v1"), study("Pendulum-v1")
    again, summary = study("CartPole-v1")
    assert calls == ["CartPole-v1", "Pendulum-v1"] and "kept" in summary
    assert again["return"].tolist() == [1.0]
    monkeypatch.setattr(dfm, "DFM_PLUS_VERSION", 2)  # the same name on disk, params and task
    _, summary = study("CartPole-v1", compute=False)
    assert "not kept" in summary  # version 2's discrete half is another config
    _, summary = study("Pendulum-v1", compute=False)
    assert "kept" in summary and "not kept" not in summary  # its box half is version 1's
    _, summary = study("CartPole-v1")
    assert calls[-1] == "CartPole-v1" and len(calls) == 3 and "computed" in summary


# -- the model's part, measured directly: a run's checkpoint, its model along its own path --------
SMALL_PLUS = {"population": 8, "horizon": 6, "regressor": "extra_trees",
              "regressor_params": {"n_estimators": 3}}  # fmt: skip


@pytest.fixture(scope="module")
def checkpointed(tmp_path_factory):
    """A run's checkpoint at step 300 (a carried, compressed copy of it too) and the run."""
    import lzma

    from interrupt import interrupted

    from fml.experiment import checkpoint

    folder = tmp_path_factory.mktemp("ck")
    spec = prepare("dfm", "CartPole-v1", 600, 3, SMALL_PLUS, evaluate_at=[600],
                   evaluate_episodes=2)  # fmt: skip
    interrupted(spec, folder, 300, 400)
    path = [p for p in checkpoint.checkpoints(folder) if checkpoint.checkpoint_step(p) == 300][0]
    carried = folder / (path.name + ".xz")
    carried.write_bytes(lzma.compress(path.read_bytes()))
    return spec, path, carried


def test_a_checkpoints_agent_is_the_runs_agent_at_that_step(checkpointed):
    """load_checkpoint rebuilds the agent of step 300: its model predicts what a run cut at
    300 steps predicts (a DFM run does not depend on its budget), from the checkpoint file
    and from its carried copy alike; other parameters are an error naming both runs."""
    from fml.experiment.saved import load_checkpoint

    spec, path, carried = checkpointed
    short = run(prepare("dfm", "CartPole-v1", 300, 3, SMALL_PLUS), keep_agent=True).agent
    for p in (path, carried):
        agent, info = load_checkpoint(p, SMALL_PLUS)
        assert info == {"run_id": spec.run_id, "task": "CartPole-v1", "agent": "dfm",
                        "seed": 3, "step": 300}  # fmt: skip
        assert agent.model.n == short.model.n == 300
        X = short.model.X
        assert (agent.model.predict_targets(X) == short.model.predict_targets(X)).all()
    with pytest.raises(ConfigError, match=f"make run .* of run {spec.run_id}"):
        load_checkpoint(path, {**SMALL_PLUS, "horizon": 7})


def test_model_error_at_depth_one_is_the_models_one_step_error(checkpointed):
    """The open-loop error along the played episodes at depth 1, against the model's own
    one-step predictions (predict_targets, not the rollout kernel) on the same recorded
    steps, normalised by the std of the model's own training states."""
    from fml.envs import make_env
    from fml.experiment.recorder import TrajectoryRecorder
    from fml.experiment.saved import evaluate, load_checkpoint
    from fml.experiment.shortfall import model_error
    from fml.models.evaluation import history_at

    spec, path, _ = checkpointed
    agent, _ = load_checkpoint(path, SMALL_PLUS)
    alt = {"alt": {"reward_from": "transition"}}
    both, played = model_error(agent, "CartPole-v1", 2, 5, horizon=4, max_starts=10**6,
                               refits=alt)  # fmt: skip
    errors = both[both["model"] == "as trained"]
    assert sorted(set(errors["depth"])) == [1, 2, 3, 4] and len(played) == 2
    other = both[both["model"] == "alt"].set_index(["depth", "target"])["normalised"]
    same = errors.set_index(["depth", "target"])["normalised"]
    assert (other.xs("state", level="target") == same.xs("state", level="target")).all()
    assert agent.model.config.reward_from == "state"  # the agent's own model is left as it was
    with pytest.raises(ConfigError, match="reward_frm"):
        model_error(agent, "CartPole-v1", 1, 5, refits={"x": {"reward_frm": "transition"}})
    env = TrajectoryRecorder(make_env("CartPole-v1", seed=5))
    again = evaluate(agent, "CartPole-v1", 2, 5, env=env)
    assert list(again["return"]) == list(played["return"])  # deterministic, learns nothing
    m = agent.model
    scale = m.X[:, :4].std(axis=0) if m.memory == 1 else m.X[:, 4:8].std(axis=0)
    err = []
    for tr in env.trajectories:
        for t in range(tr.length - 4 + 1):
            x = m.features(history_at(tr, t, m.memory), tr.actions[t][None])
            nxt = tr.obs[t] + m.predict_targets(x)[0, :4]
            err.append(np.abs(nxt - tr.obs[t + 1]) / scale)
    want = np.mean(err, axis=0)
    got = errors[errors["depth"] == 1].set_index("target")["normalised"]
    np.testing.assert_allclose([got[f"s{j}"] for j in range(4)], want, rtol=1e-9)
    assert got["state"] == pytest.approx(want.mean(), rel=1e-9)


def test_model_error_study_keeps_its_table_and_reads_it_back(checkpointed, tmp_path):
    from fml.experiment.shortfall import kept_model_errors, model_error_study, model_error_summary

    spec, path, _ = checkpointed
    folder = str(tmp_path / "kept")
    errors, line = model_error_study(str(path), SMALL_PLUS, episodes=1, horizon=3,
                                     folder=folder, compute=False)  # fmt: skip
    assert errors.empty and "not computed yet" in line
    errors, line = model_error_study(str(path), SMALL_PLUS, episodes=1, horizon=3, folder=folder)
    assert f"{spec.run_id}__model_error__300" in line
    again, _ = model_error_study(str(path), {"oops": 1}, episodes=1, horizon=3, folder=folder)
    pd.testing.assert_frame_equal(again, kept_model_errors(folder))  # read, not recomputed
    summary = model_error_summary(again, [1, 3])
    assert list(summary["run_id"]) == [spec.run_id] and list(summary["step"]) == [300]
    assert summary["state at 3"].iloc[0] >= 0 and "reward at 1" in summary
    with pytest.raises(ConfigError, match="not a forward-model agent"):
        from fml.experiment.shortfall import model_error

        model_error(object(), "CartPole-v1")


def test_the_model_error_command_takes_the_runs_parameters_from_its_sweep(checkpointed, tmp_path,
                                                                          capsys):  # fmt: skip
    from fml.cli import main

    spec, _, carried = checkpointed
    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(
        "tasks: [CartPole-v1]\nagents:\n  dfm: {population: 8, horizon: 6, regressor: extra_trees,"
        " regressor_params: {n_estimators: 3}}\nseeds: [3]\nsteps: 600\n"
        f"store: {tmp_path / 'st'}\nevaluate: {{at: [600], episodes: 2}}\n"
    )
    args = ["model-error", str(carried), "--episodes", "1", "--horizon", "3",
            "--folder", str(tmp_path / "kept"), "--refit", "reward_from=transition"]  # fmt: skip
    assert main([*args, "--sweep", str(sweep_file)]) == 0
    out = capsys.readouterr().out
    assert f"{spec.run_id}__model_error__300" in out and "reward_from=transition" in out
    other = tmp_path / "other.yaml"
    other.write_text(sweep_file.read_text().replace("seeds: [3]", "seeds: [4]"))
    assert main([*args, "--sweep", str(other)]) != 0  # a clear error, before any compute
    assert f"no run {spec.run_id} in this sweep" in capsys.readouterr().err
