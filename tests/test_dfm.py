"""The DFM agent: configuration, exposure of plans, learning, determinism."""

import numpy as np
import pandas as pd
import pytest

from fml.agents import make_agent
from fml.agents.dfm import DFMConfig, configure
from fml.envs import make_env
from fml.experiment import train
from fml.planners import RHEAConfig
from fml.settings import ConfigError


def test_flat_params_are_routed_to_agent_model_and_planner():
    cfg = configure({"horizon": 20, "memory": 3, "refit_interval": 50, "target": "absolute"})
    assert cfg.planner_config == RHEAConfig(horizon=20)
    assert cfg.model.memory == 3 and cfg.model.target == "absolute"
    assert cfg.refit_interval == 50
    with pytest.raises(ConfigError, match="horizn"):
        configure({"horizn": 20})
    with pytest.raises(ConfigError, match="memory"):
        configure({"memory": 0})


def test_defaults_are_the_originals():
    c = DFMConfig()
    assert c.model.memory == 2 and c.model.target == "delta" and c.model.regressor == "tree"
    assert c.model.termination == "reward_zero" and c.model.regressor_params == {}
    assert c.refit == "fixed" and c.refit_interval == 100 and c.refit_on_episode_end
    assert c.planner == "rhea" and c.planner_config == RHEAConfig()


def test_acts_randomly_until_first_fit_then_plans_and_exposes_the_plan():
    env = make_env("CartPole-v1", seed=0)
    agent = make_agent("dfm", env, 0, {"population": 12, "horizon": 6})
    env.reset(seed=0)
    agent.learn(5)
    assert not agent.model.is_fitted and agent.last_plan is None
    agent.learn(300)
    assert agent.model.is_fitted and agent.decisions > 0
    plan = agent.last_plan
    assert plan.actions.shape == (6, 1)
    assert plan.population.shape == (12, 6, 1) and plan.scores.shape == (12,)
    assert plan.rollout.states.shape == (1, 6, 4)
    assert agent.last_history.obs.shape == (1, 2, 4)
    assert plan.model_steps == 12 * 6


def test_refit_schedules():
    def fits(params):
        env = make_env("Pendulum-v1", seed=0)  # 200-step episodes
        agent = make_agent("dfm", env, 0, {"population": 4, "horizon": 3, **params})
        env.reset(seed=0)
        agent.learn(1000)
        return agent.model.n_fits

    assert fits({}) == 10  # every 100 steps (episode ends fall on multiples of 100)
    assert fits({"refit_interval": 250, "refit_on_episode_end": False}) == 4
    assert fits({"refit": "growing", "refit_growth": 0.5, "refit_on_episode_end": False}) < 10


def test_growing_schedule_is_the_fixed_one_until_its_interval_grows():
    # interval max(100, 0.25 * rows): the fixed schedule until 400 rows, then longer intervals
    # and no refits at CartPole's short episode ends
    small = {"population": 8, "horizon": 5}
    growing = {**small, "refit": "growing", "refit_growth": 0.25}
    pd.testing.assert_frame_equal(
        train("dfm", "CartPole-v1", 400, seed=3, params=small),
        train("dfm", "CartPole-v1", 400, seed=3, params=growing),
    )

    def fits(params, steps):
        env = make_env("CartPole-v1", seed=3)
        agent = make_agent("dfm", env, 3, params)
        env.reset(seed=3)
        agent.learn(steps)
        return agent.model.n_fits, agent.model.n

    fixed_fits, _ = fits(small, 1500)
    grown_fits, rows = fits(growing, 1500)
    # after 400 rows every refit waits for a quarter of the rows: at most log(rows/400)/log(1.25)
    assert fits(small, 400)[0] == fits(growing, 400)[0]
    assert grown_fits <= fits(growing, 400)[0] + 1 + np.log(rows / 400) / np.log(1.25)
    assert grown_fits < fixed_fits


def test_same_seed_same_returns_box_actions():
    params = {"population": 16, "horizon": 8}
    a = train("dfm", "Pendulum-v1", 700, seed=4, params=params)
    b = train("dfm", "Pendulum-v1", 700, seed=4, params=params)
    pd.testing.assert_frame_equal(a, b)


@pytest.mark.slow
def test_faithful_agent_learns_cartpole_within_5000_steps():
    # the original's mean at 5k steps was ~250; seed 0 gives ~250 here, the bar is 150
    df = train("dfm", "CartPole-v1", 5000, seed=0)
    last5 = df[~df["cut"]]["return"].tail(5).mean()
    rand = train("random", "CartPole-v1", 5000, seed=0)["return"].mean()
    assert last5 >= 150, last5
    assert rand < 40


def test_dfm_plus_preset_follows_the_action_space_and_gives_way_to_params():
    from fml.agents.dfm import DFM_PLUS, configure_plus
    from fml.experiment.config import load_sweep

    box, discrete = configure_plus({}, "box"), configure_plus({}, "discrete")
    assert box.planner == DFM_PLUS["box"]["planner"] == "cem"
    assert (box.planner_config.iterations, box.planner_config.population) == (2, 50)
    assert box.model.regressor == "extra_trees"
    assert box.model.regressor_params == {"n_estimators": 5}
    box.model.regressor_params["n_estimators"] = 9  # a run's config cannot edit the preset
    assert configure_plus({}, "box").model.regressor_params == {"n_estimators": 5}
    assert discrete.planner == "rhea" and discrete.value == "none"
    assert discrete.model.regressor == "extra_trees" and discrete.pessimism == 1.0
    assert discrete.model.regressor_params == {"n_estimators": 5}
    assert discrete.optimism == 0.0 and discrete.max_disagreement == float("inf")
    assert configure_plus({"pessimism": 0.5}, "discrete").pessimism == 0.5  # params win
    with pytest.raises(ConfigError, match="dfm_plus.*horizn"):
        configure_plus({"horizn": 3})
    cfg = load_sweep({"tasks": ["CartPole-v1", "Pendulum-v1"], "agents": {"dfm_plus": {}},
                      "seeds": [0], "steps": 100})  # fmt: skip
    planners = {r.task: r.config["planner"] for r in cfg.runs}
    assert planners == {"CartPole-v1": "rhea", "Pendulum-v1": "cem"}


def test_a_dfm_plus_version_is_pinned_without_changing_its_runs_identities():
    """``preset: N`` picks a version of the preset (a re-chosen preset is a new version; the
    sweeps that made runs of an older one pin it): the version is not in a run's identity, its
    resolved config is, so a pinned sweep keeps its stored runs."""
    from fml.agents.dfm import DFM_PLUS, DFM_PLUS_VERSION, DFM_PLUS_VERSIONS, configure_plus
    from fml.experiment.config import load_sweep

    assert DFM_PLUS is DFM_PLUS_VERSIONS[DFM_PLUS_VERSION] and min(DFM_PLUS_VERSIONS) == 1
    for space in ("box", "discrete"):
        assert configure_plus({"preset": DFM_PLUS_VERSION}, space) == configure_plus({}, space)
    # version 1 as its runs were stored (results/beyond): never edited
    v1 = configure_plus({"preset": 1}, "discrete")
    assert (v1.value, v1.value_interval, v1.model.regressor) == ("fitted", 250, "tree")
    v1 = configure_plus({"preset": 1}, "box")
    assert (v1.planner, v1.model.regressor, v1.planner_config.population) == ("cem",
                                                                              "extra_trees", 50)  # fmt: skip
    # version 2 changed the discrete half only; its box half is version 1's, so the box runs of
    # either version are the same runs
    assert configure_plus({"preset": 2}, "box") == v1
    assert configure_plus({"preset": 2}, "discrete") != configure_plus({"preset": 1}, "discrete")
    # version 3 changed the box half only, to version 1's at discount 0.99: the box-discount
    # probe's runs are its runs, and the discrete runs of versions 2 and 3 are the same runs
    assert configure_plus({"preset": 3}, "box") == configure_plus({"preset": 1, "discount": 0.99},
                                                                  "box")  # fmt: skip
    assert configure_plus({"preset": 3}, "discrete") == configure_plus({"preset": 2}, "discrete")
    for bad in (0, "1", True, max(DFM_PLUS_VERSIONS) + 1):
        with pytest.raises(ConfigError, match="preset must be one of the versions"):
            configure_plus({"preset": bad}, "box")

    def hashes(params):
        cfg = load_sweep({"tasks": ["CartPole-v1", "Pendulum-v1"], "seeds": [0], "steps": 100,
                          "agents": {"dfm_plus": params}})  # fmt: skip
        return [r.config_hash for r in cfg.runs]

    assert hashes({"preset": DFM_PLUS_VERSION}) == hashes({})
    v1, v2, v3 = hashes({"preset": 1}), hashes({"preset": 2}), hashes({"preset": 3})
    assert v1[0] != v2[0] and v1[1] == v2[1]  # CartPole, then the Pendulum
    assert v2[0] == v3[0] and v2[1] != v3[1]
    assert v3[1] == hashes({"preset": 1, "discount": 0.99})[1]


@pytest.mark.parametrize("sweep", ["beyond-goals", "beyond-goals-fresh", "beyond-tuning-20k",
                                   "beyond-discrete-probe"])  # fmt: skip
def test_the_sweeps_pinned_to_dfm_plus_version_1_name_its_stored_runs(sweep):
    """The committed runs of version 1 (results/beyond) are the ones its pinned sweeps name: a
    new version, or an edit of version 1, that moved them would fail here (the discrete tasks,
    whose runs are complete in each of these sweeps)."""
    from fml.experiment.config import load_sweep
    from fml.paths import PROJECT_ROOT

    cfg = load_sweep(f"params/sweeps/{sweep}.yaml")
    runs = [r for r in cfg.runs if r.agent == "dfm_plus" and r.task != "Pendulum-v1"
            and r.task != "Swimmer-v5"]  # fmt: skip
    assert runs
    missing = [
        r.run_id
        for r in runs
        if not (PROJECT_ROOT / "results/beyond" / f"{r.run_id}.parquet").exists()
    ]
    assert not missing, missing
