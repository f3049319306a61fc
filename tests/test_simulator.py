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


@pytest.mark.parametrize(
    "task", ["CartPole-v1", "Pendulum-v1", "fml/AcrobotHeight-v1", "Acrobot-v1"]
)
def test_the_batched_step_equals_the_plan_by_plan_one_bit_for_bit(task):
    """CartPole, the Pendulum and the Acrobots step all plans at once; the numbers are
    gymnasium's own, to the last bit (states, rewards, terminations), from many start states,
    past the torque and velocity limits and through terminations (CartPole and Acrobot-v1:
    most plans end within 40 steps from these starts)."""
    from fml.models.simulator import BATCHED

    fast, slow = SimulatorModel(task), SimulatorModel(task, batched=False)
    assert fast._batch is BATCHED[task] and slow._batch is None
    rng = np.random.default_rng(7)
    pop, H = 64, 40
    for _ in range(5):
        if task == "Pendulum-v1":
            t = rng.uniform(-np.pi, np.pi, pop)
            obs = np.stack([np.cos(t), np.sin(t), rng.uniform(-8, 8, pop)], axis=1)
            actions = rng.uniform(-3.0, 3.0, size=(pop, H, 1))
        elif task == "CartPole-v1":
            obs = rng.uniform(-0.2, 0.2, (pop, 4)) * [10.0, 1.0, 1.0, 1.0]
            actions = rng.integers(0, 2, size=(pop, H, 1)).astype(float)
        else:  # both angles anywhere, velocities up to and past their bounds (4 pi, 9 pi)
            t1, t2 = rng.uniform(-np.pi, np.pi, (2, pop))
            obs = np.stack([np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2),
                            rng.uniform(-14, 14, pop), rng.uniform(-30, 30, pop)], axis=1)  # fmt: skip
            actions = rng.integers(0, 3, size=(pop, H, 1)).astype(float)
        obs = obs.astype(np.float32).astype(np.float64)  # as observations arrive
        hist = History(obs[:, None, :], np.zeros((pop, 0, 1)))
        a, b = fast.rollout(hist, actions), slow.rollout(hist, actions)
        np.testing.assert_array_equal(a.states, b.states)
        np.testing.assert_array_equal(a.rewards, b.rewards)
        np.testing.assert_array_equal(a.terminated, b.terminated)
    if task in ("CartPole-v1", "Acrobot-v1"):
        assert 0.2 < b.terminated[:, -1].mean() < 1.0  # terminations were exercised
    one = History(obs[:1, None, :], np.zeros((1, 0, 1)))  # one history for the whole population
    np.testing.assert_array_equal(
        fast.rollout(one, actions).states, slow.rollout(one, actions).states
    )
