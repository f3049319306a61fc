"""The baselines' lean paths (``fml.agents.torch_utils.LEAN``) change no number: Boltzmann draws,
SB3 policies' mode flags, gradients reset, and whole runs with them on and off."""

import numpy as np
import pandas as pd
import pytest

from fml.agents import torch_utils
from fml.experiment.train import prepare, run


@pytest.fixture
def lean_off():
    torch_utils.LEAN = False
    yield
    torch_utils.LEAN = True


def test_boltzmann_draws_what_rng_choice_draws(lean_off):
    g = np.random.default_rng(3)
    for n in (2, 3, 4, 9):
        for tau in (0.01, 1.0, 50.0):
            qs = g.normal(size=(3000, n)) * g.choice([1e-3, 1.0, 30.0, 1e4], size=(3000, 1))
            a, b = np.random.default_rng(7), np.random.default_rng(7)
            torch_utils.LEAN = False
            slow = [torch_utils.boltzmann(q, tau, a) for q in qs]
            torch_utils.LEAN = True
            fast = [torch_utils.boltzmann(q, tau, b) for q in qs]
            assert slow == fast, (n, tau)
            assert a.random() == b.random()  # the generators are left in the same state
    # a certain action is drawn always; probabilities follow softmax
    assert {torch_utils.boltzmann(np.array([0.0, 800.0]), 1.0, g) for _ in range(50)} == {1}
    counts = np.bincount(
        [torch_utils.boltzmann(np.log([0.2, 0.8]), 1.0, g) for _ in range(4000)], minlength=2
    )
    assert abs(counts[1] / 4000 - 0.8) < 0.03


def _flags(policy):
    return [m.training for m in policy.modules()]


@pytest.mark.parametrize("agent, task", [("dqn", "CartPole-v1"), ("sac", "Pendulum-v1"),
                                         ("ppo", "CartPole-v1")])  # fmt: skip
def test_mode_switch_sets_the_flags_the_policy_would(agent, task, lean_off):
    torch_utils.LEAN = False
    plain = run(prepare(agent, task, 1, 0), keep_agent=True).agent.model.policy
    torch_utils.LEAN = True
    lean = run(prepare(agent, task, 1, 0), keep_agent=True).agent.model.policy
    assert isinstance(lean.set_training_mode, torch_utils._ModeSwitch)
    assert lean.set_training_mode.direct
    assert _flags(lean) == _flags(plain)
    for mode in (True, False, False, True, True, False):
        plain.set_training_mode(mode)
        lean.set_training_mode(mode)
        assert _flags(lean) == _flags(plain), mode
    assert not all(_flags(lean)) or agent == "ppo"  # DQN/SAC: the target nets stay in eval


def test_zero_grads_resets_every_gradient():
    import torch

    net = torch_utils.mlp(3, (4,), 2)
    opt = torch.optim.Adam(net.parameters())
    net(torch.ones(1, 3)).sum().backward()
    assert all(p.grad is not None for p in net.parameters())
    torch_utils.zero_grads(opt)
    assert all(p.grad is None for p in net.parameters())
    torch_utils.lean_zero_grad(opt)
    net(torch.ones(1, 3)).sum().backward()
    opt.zero_grad()
    assert all(p.grad is None for p in net.parameters())
    net(torch.ones(1, 3)).sum().backward()
    opt.zero_grad(set_to_none=False)
    assert all(p.grad is not None and not p.grad.any() for p in net.parameters())


@pytest.mark.slow
@pytest.mark.parametrize("agent, task, steps", [("dqn", "CartPole-v1", 700),
                                                ("sarsa", "CartPole-v1", 400),
                                                ("naf", "Pendulum-v1", 600),
                                                ("ppo", "CartPole-v1", 600)])  # fmt: skip
def test_same_episodes_with_the_lean_paths_on_and_off(agent, task, steps, lean_off):
    torch_utils.LEAN = False
    off = run(prepare(agent, task, steps, 1)).episodes
    torch_utils.LEAN = True
    on = run(prepare(agent, task, steps, 1)).episodes
    assert len(on) >= 3
    pd.testing.assert_frame_equal(on, off)


def test_distribution_checks_are_off_only_inside(lean_off):
    from torch.distributions import Distribution, Normal

    before = Distribution._validate_args
    torch_utils.LEAN = True
    with torch_utils.no_distribution_checks():
        assert Distribution._validate_args is False
        Normal(0.0, -1.0)  # an invalid scale passes unchecked
    assert Distribution._validate_args == before
    with pytest.raises(ValueError):
        Normal(0.0, -1.0, validate_args=True)


def test_cem_double_softmax_is_the_original_quirk_and_off_by_default():
    """``double_softmax`` samples from softmax(softmax(logits)) (the original's network ended in
    a softmax and keras-rl took another), so no action is ever likelier than e/(e + n - 1); off
    (the default) it is one softmax, and the run identity is the one stored runs have."""
    import gymnasium as gym
    import numpy as np

    from fml.agents.cem import CEMAgent, CEMAgentConfig
    from fml.experiment.identity import run_identity

    env = gym.make("CartPole-v1")
    one = CEMAgent(env, np.random.default_rng(0))
    two = CEMAgent(env, np.random.default_rng(0), CEMAgentConfig(double_softmax=True))
    z = np.array([100.0, -100.0])
    assert np.allclose(one.probabilities(z), [1.0, 0.0])
    assert np.allclose(two.probabilities(z), [np.e / (np.e + 1), 1 / (np.e + 1)])
    z = np.array([0.3, -1.2])
    soft = np.exp(z) / np.exp(z).sum()
    assert np.allclose(two.probabilities(z), np.exp(soft) / np.exp(soft).sum())
    default = run_identity("CartPole-v1", "cem", CEMAgentConfig(), 100_000)
    assert "double_softmax" not in default["config"]
    quirk = run_identity("CartPole-v1", "cem", CEMAgentConfig(double_softmax=True), 100_000)
    assert quirk["config"]["double_softmax"] is True
