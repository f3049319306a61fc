"""One contract test parametrised over every registered agent."""

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

from fml.agents import AGENTS, make_agent
from fml.envs import make_env
from fml.experiment import train
from fml.types import Agent

# small settings that keep every agent's contract run to seconds
TINY = {
    "dfm": {"population": 10, "horizon": 5},
    "sac": {"net_arch": [32, 32], "batch_size": 32, "learning_starts": 100},
}


def _tasks(entry):
    spaces = entry.meta["spaces"]
    return (["CartPole-v1"] if "discrete" in spaces else []) + (
        ["Pendulum-v1"] if "box" in spaces else []
    )


CASES = [(e.name, t) for e in AGENTS for t in _tasks(e)]


@pytest.mark.parametrize("agent, task", CASES)
def test_agent_contract(agent, task):
    params = TINY.get(agent, {})
    steps = 450
    a = train(agent, task, steps=steps, seed=3, params=params)
    b = train(agent, task, steps=steps, seed=3, params=params)
    pd.testing.assert_frame_equal(a, b)  # deterministic
    assert len(a) >= 2  # records episodes
    assert a["length"].sum() == steps and a["step"].iloc[-1] == steps  # budget respected exactly
    assert set(a["agent"]) == {agent} and set(a["task"]) == {task}


@pytest.mark.parametrize("agent, task", CASES)
def test_agent_protocol_and_predict(agent, task):
    env = make_env(task, seed=0)
    model = make_agent(agent, env, 0, TINY.get(agent, {}))
    assert isinstance(model, Agent)
    env.reset(seed=0)
    model.learn(120)
    obs, _ = env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(
        np.asarray(action, dtype=env.action_space.dtype)
        if isinstance(env.action_space, gym.spaces.Box)
        else action
    )
