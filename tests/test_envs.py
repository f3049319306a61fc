import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from fml.envs import (
    ACROBOT_HEIGHT_ID,
    PAPER_TASKS,
    TASKS,
    UnknownTaskError,
    make_env,
    paper_task,
    resolve,
    tip_height,
)


@pytest.mark.parametrize("task", list(TASKS))
def test_every_task_constructs_resets_and_steps(task):
    env = make_env(task, seed=3)
    obs, _ = env.reset(seed=3)
    assert isinstance(env.observation_space, gym.spaces.Box)
    assert obs.shape == env.observation_space.shape
    for _ in range(5):
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        assert np.isfinite(r)
        assert obs.shape == env.observation_space.shape
        if term or trunc:
            env.reset()
    env.close()


def test_acrobot_height_passes_check_env():
    env = gym.make(ACROBOT_HEIGHT_ID).unwrapped
    check_env(env, skip_render_check=True)


def test_acrobot_height_reward_is_tip_height_of_state_after_step():
    env = make_env(ACROBOT_HEIGHT_ID, seed=0)
    env.reset(seed=0)
    rewards, heights = [], []
    for _ in range(50):
        _, r, term, trunc, _ = env.step(env.action_space.sample())
        s = env.unwrapped.state
        rewards.append(r)
        heights.append(tip_height(s[0], s[1]))
        assert not term
    np.testing.assert_allclose(rewards, heights, rtol=0, atol=1e-12)
    # hanging down is about -2 per step: the height reward really is not gym's -1
    assert min(rewards) < -1.5


def test_acrobot_height_runs_500_steps_without_terminating():
    env = make_env(ACROBOT_HEIGHT_ID, seed=1)
    env.reset(seed=1)
    n = 0
    while True:
        n += 1
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        assert not term
        if trunc:
            break
    assert n == 500


def test_paper_names_map_to_current_ids_and_back():
    assert resolve("LunarLander-v2") == "LunarLander-v3"
    assert resolve("Pendulum-v0") == "Pendulum-v1"
    assert resolve("Swimmer-v2") == "Swimmer-v5"
    assert resolve("Acrobot-v1") == "Acrobot-v1"  # gymnasium's own
    assert paper_task("Acrobot-v1") == ACROBOT_HEIGHT_ID  # the paper's column
    for paper, task in PAPER_TASKS.items():
        assert TASKS[task].paper_name == paper


def test_any_gymnasium_box_task_works_without_code_changes():
    env = make_env("MountainCarContinuous-v0", seed=0)
    env.reset(seed=0)
    env.step(env.action_space.sample())


def test_unknown_task_lists_the_study_tasks():
    with pytest.raises(UnknownTaskError) as err:
        resolve("CartPoel-v1")
    msg = str(err.value)
    assert "CartPoel-v1" in msg
    for task in TASKS:
        assert task in msg


def test_non_box_observation_is_rejected():
    with pytest.raises(UnknownTaskError, match="Box"):
        make_env("FrozenLake-v1")
