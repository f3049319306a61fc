"""The simulator-backed model reproduces the real task from an observation."""

import numpy as np
import pytest

from fml.envs import make_env
from fml.experiment.planning import evaluate_planner
from fml.models.simulator import SimulatorModel, UnsupportedTaskError
from fml.types import ActionSpec, History


@pytest.mark.parametrize(
    "task", ["CartPole-v1", "Pendulum-v1", "fml/AcrobotHeight-v1", "Swimmer-v5"]
)
def test_rollout_matches_the_real_environment(task):
    env = make_env(task, seed=0)
    obs, _ = env.reset(seed=0)
    spec = ActionSpec.from_space(env.action_space)
    actions = spec.sample(np.random.default_rng(0), (1, 8))
    sim = SimulatorModel(task)
    roll = sim.rollout(
        History(np.asarray(obs, float)[None, None], np.zeros((1, 0, spec.act_dim))), actions
    )
    real_obs, real_r = [], []
    for a in actions[0]:
        o, r, term, _, _ = env.step(spec.to_env(a))
        real_obs.append(o)
        real_r.append(r)
        if term:
            break
    n = len(real_r)
    # observations are float32, so the rebuilt state carries float32 rounding
    np.testing.assert_allclose(roll.states[0, :n], np.array(real_obs), atol=2e-4)
    np.testing.assert_allclose(roll.rewards[0, :n], real_r, atol=2e-3)


def test_termination_is_absorbing():
    sim = SimulatorModel("CartPole-v1")
    tilted = np.array([[[0.0, 0.0, 0.2, 0.0]]])  # about to fall past 12 degrees
    roll = sim.rollout(History(tilted, np.zeros((1, 0, 1))), np.ones((1, 20, 1)))
    t = roll.terminated[0]
    assert t.any() and t[np.argmax(t) :].all()
    assert (roll.rewards[0, np.argmax(t) + 1 :] == 0).all()


def test_box2d_tasks_are_refused_clearly():
    with pytest.raises(UnsupportedTaskError, match="LunarLander"):
        SimulatorModel("LunarLander-v3")


def test_evaluate_planner_on_the_true_simulator():
    res = evaluate_planner(
        "CartPole-v1", "random_shooting", budget=400, episodes=1, params={"horizon": 20}
    )
    assert res["mean_return"] > 100  # random shooting on the true model balances a while
    assert res["model_steps_per_decision"] == 400
    assert np.isfinite(res["ms_per_decision"]) and res["ms_per_decision"] >= 0
