"""Multi-step (open-loop) model error against hand-computed values."""

import numpy as np

from fml.analysis.model_error import supported_horizon
from fml.experiment.train import prepare, run
from fml.models import ModelConfig
from fml.models.evaluation import fit_model, history_at, open_loop_error
from fml.types import Rollout, Trajectory


def integrator(T=30, start=0.0):
    obs = (start + np.arange(T + 1, dtype=float))[:, None]  # x_{t+1} = x_t + 1
    return Trajectory(obs, np.ones((T, 1)), np.ones(T), False, True)


class Frozen:
    """Predicts that nothing changes and the reward is 0."""

    memory = 1

    def rollout(self, history, actions):
        pop, H, _ = actions.shape
        s = np.repeat(history.obs[:, -1:, :], H, axis=1).repeat(pop, axis=0)
        return Rollout(s, np.zeros((pop, H)), np.zeros((pop, H), bool))


def test_error_grows_linearly_for_a_frozen_model_on_an_integrator():
    trajs = [integrator(), integrator(start=100.0)]
    err = open_loop_error(Frozen(), trajs, horizon=5, scale=np.array([2.0]))
    s0 = err[err.target == "s0"].set_index("depth")
    np.testing.assert_allclose(s0["error"], [1, 2, 3, 4, 5])  # |x_{t+d} - x_t| = d
    np.testing.assert_allclose(s0["normalised"], [0.5, 1.0, 1.5, 2.0, 2.5])
    r = err[err.target == "reward"].set_index("depth")["error"]
    np.testing.assert_allclose(r, 1.0)  # true reward 1, predicted 0
    assert supported_horizon(err, threshold=1.2) == 2


def test_a_fitted_tree_model_is_exact_on_its_own_training_episode():
    trajs = [integrator(20)]
    model = fit_model(trajs, ModelConfig(memory=2, termination="none"), seed=0)
    err = open_loop_error(model, trajs, horizon=10)
    assert err["error"].max(skipna=True) == 0.0


def test_history_padding_matches_the_agent():
    tr = integrator(5)
    h = history_at(tr, 0, 3)
    np.testing.assert_array_equal(h.obs[0, :, 0], [0, 0, 0])
    np.testing.assert_array_equal(h.act[0, :, 0], [0, 0])
    h = history_at(tr, 2, 3)
    np.testing.assert_array_equal(h.obs[0, :, 0], [0, 1, 2])
    np.testing.assert_array_equal(h.act[0, :, 0], [1, 1])


def test_real_run_trajectories_and_a_learned_model():
    res = run(prepare("random", "CartPole-v1", 1500, 0), keep_agent=True)
    trajs = res.trajectories
    assert sum(t.length for t in trajs) == res.episodes[~res.episodes.cut]["length"].sum()
    model = fit_model(trajs[: len(trajs) // 2], ModelConfig(), seed=0)
    long = [t for t in trajs[len(trajs) // 2 :] if t.length > 12]
    err = open_loop_error(model, long, horizon=10)
    state = err[err.target == "state"].set_index("depth")["normalised"]
    assert state.iloc[0] < state.iloc[-1]  # error grows with depth
    assert state.iloc[0] < 0.2
