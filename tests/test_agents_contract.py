"""One contract test parametrised over every registered agent."""

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

from fml.agents import AGENTS
from fml.envs import make_env
from fml.experiment import train
from fml.experiment.train import prepare, run
from fml.types import Agent

# small settings that keep every agent's contract run to seconds
TINY = {
    "dfm": {"population": 10, "horizon": 5},
    "dfm_plus": {"population": 10, "horizon": 5},
    "sac": {"net_arch": [32, 32], "batch_size": 32, "learning_starts": 100},
}


SAME_ACTION_AT_THIS_BUDGET = {
    "cem": "its mean weights are zero until the first update (after 2,000 warm-up steps)",
    "sarsa": "after 450 steps its greedy action is the same over the probe observations",
}
"""Agents whose actions do not yet depend on the observation after the contract's short run."""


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


def _trained(agent, task, steps=450, callback=None, params=None):
    params = TINY.get(agent, {}) if params is None else params
    return run(prepare(agent, task, steps, 3, params), keep_agent=True, callback=callback)


def _probe_observations(task, n=24):
    """Observations from random play plus a few far from it."""
    env = make_env(task, seed=11)
    obs, _ = env.reset(seed=11)
    out = [obs]
    rng = np.random.default_rng(0)
    while len(out) < n:
        obs, _, term, trunc, _ = env.step(env.action_space.sample())
        out.append(obs)
        if term or trunc:
            obs, _ = env.reset()
    out = np.asarray(out, dtype=np.float64)
    out[-8:] = rng.normal(0, 3.0, size=out[-8:].shape)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("agent, task", CASES)
def test_evaluate_policy_works_on_every_agent(agent, task):
    """SB3's evaluate_policy drives predict (batched, with state and episode starts)."""
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import DummyVecEnv

    trained = _trained(agent, task).agent
    assert isinstance(trained, Agent)
    venv = DummyVecEnv([lambda: make_env(task, seed=5), lambda: make_env(task, seed=6)])
    returns, lengths = evaluate_policy(trained, venv, n_eval_episodes=2, deterministic=True,
                                       return_episode_rewards=True, warn=False)  # fmt: skip
    assert len(returns) == 2 and np.all(np.isfinite(returns)) and min(lengths) >= 1


@pytest.mark.slow
@pytest.mark.parametrize("agent, task", CASES)
def test_predict_is_reproducible_and_reads_the_observation(agent, task):
    # the faithful DFM agent: a tiny planner's scores tie, so its argmax ignores the state
    trained = _trained(agent, task, params={} if agent in ("dfm", "dfm_plus") else None).agent
    env = make_env(task)
    obs = _probe_observations(task)
    start = np.ones(1, bool)
    state = trained.acting_state(1, seed=7) if hasattr(trained, "acting_state") else None
    for o in obs[:3]:
        a1, s1 = trained.predict(o[None], state, start, deterministic=True)
        a2, _ = trained.predict(o[None], state, start, deterministic=True)
        np.testing.assert_array_equal(a1, a2)  # same state, same observation: same action
        assert env.action_space.contains(a1[0].astype(env.action_space.dtype)
                                         if isinstance(env.action_space, gym.spaces.Box)
                                         else int(a1[0]))  # fmt: skip
    if trained.ignores_observations or agent in SAME_ACTION_AT_THIS_BUDGET:
        return
    # some pair of observations gives different actions (greedy, or sampled from one state:
    # a barely trained Q-network's argmax may be the same everywhere, its probabilities are not)
    for det in (True, False):
        acts = [np.asarray(trained.predict(o[None], state, start, deterministic=det)[0])
                for o in obs]  # fmt: skip
        if any(not np.array_equal(acts[0], a) for a in acts[1:]):
            return
    raise AssertionError(f"{agent}: the same action for every observation")


def _interleaving_callback(agent_name, probe):
    """A callback that calls predict (stochastic and deterministic) every 7 steps."""
    if AGENTS.get(agent_name).factory.__module__.endswith("sb3"):
        from stable_baselines3.common.callbacks import BaseCallback

        from fml.agents.sb3 import _SB3Agent

        class Probe(BaseCallback):
            def _on_step(self):
                if self.num_timesteps % 7 == 0:
                    acting = _SB3Agent(self.training_env, self.model)  # the adapter's predict
                    acting.predict(probe, deterministic=False)
                    acting.predict(probe, deterministic=True)
                return True

        return Probe()

    def cb(agent, step):
        if step % 7 == 0:
            agent.predict(probe, deterministic=False)
            agent.predict(probe, deterministic=True)
        return True

    return cb


@pytest.mark.slow
@pytest.mark.parametrize("agent, task", CASES)
def test_predict_calls_leave_training_untouched(agent, task):
    plain = _trained(agent, task, steps=300).episodes
    probe = _probe_observations(task, 2)[1]
    probed = _trained(
        agent, task, steps=300, callback=_interleaving_callback(agent, probe)
    ).episodes
    pd.testing.assert_frame_equal(plain, probed)


@pytest.mark.parametrize("agent, task", CASES)
def test_every_torch_optimizer_takes_the_multi_tensor_path(agent, task):
    """Adam's multi-tensor path gives the same numbers with less Python per step
    (``torch_utils.multi_tensor``): every torch optimizer an agent holds is on it, also after
    a checkpoint restore."""
    import torch

    from fml.agents import make_agent
    from fml.agents.torch_utils import optimizers_of

    a = make_agent(agent, make_env(task, seed=0), 0)
    model = getattr(a, "model", None)
    policy = getattr(model, "policy", None)
    owners = [a, model, policy, getattr(policy, "actor", None), getattr(policy, "critic", None)]
    found = optimizers_of(*owners)
    if agent in ("dqn", "ppo", "sac", "naf", "sarsa"):
        assert found, f"{agent} holds no torch optimizer where one was expected"
    for opt in found:
        assert isinstance(opt, torch.optim.Optimizer)
        assert all(g["foreach"] is True for g in opt.param_groups), agent
    if model is not None:  # SB3: a restored checkpoint's optimizers are switched again
        for opt in found:
            for g in opt.param_groups:
                g["foreach"] = None
        a.restore_checkpoint(a.checkpoint_state())
        assert all(g["foreach"] is True for o in optimizers_of(*owners) for g in o.param_groups)
