"""The original's Sarsa details, as options (``weight_init="glorot"``, ``keras_terminal``): what
each does on a hand-built episode, that they are off by default and out of stored runs' ids."""

import gymnasium as gym
import numpy as np
import pytest

from fml.agents.sarsa import SarsaAgent, SarsaConfig
from fml.agents.torch_utils import mlp
from fml.experiment.identity import run_identity


def test_glorot_init_is_keras_dense_default():
    """Glorot-uniform weights (bound sqrt(6 / (fan_in + fan_out))) and zero biases; torch's
    default keeps non-zero biases; an unknown name is refused."""
    import torch

    torch.manual_seed(0)
    net = mlp(8, (512, 256), 4, init="glorot")
    for layer in (m for m in net if isinstance(m, torch.nn.Linear)):
        fan_out, fan_in = layer.weight.shape
        bound = np.sqrt(6.0 / (fan_in + fan_out))
        w = layer.weight.detach().numpy()
        assert np.abs(w).max() <= bound
        assert np.abs(w).max() > 0.95 * bound  # uniform over the whole interval
        assert not layer.bias.detach().numpy().any()
    assert mlp(8, (16,), 4)[0].bias.detach().numpy().any()
    with pytest.raises(ValueError, match="init"):
        mlp(8, (16,), 4, init="he")
    with pytest.raises(ValueError, match="weight_init"):
        SarsaConfig(weight_init="he")


def _scripted(keras_terminal: bool) -> list[tuple[float, int, float]]:
    """Three steps of one episode (the last terminal) through a Sarsa agent whose Q-values are
    fixed per observation (Q(o_k) = [k, 10 k + 1]) and whose updates are recorded, not applied."""
    env = gym.make("CartPole-v1")
    agent = SarsaAgent(env, np.random.default_rng(0), SarsaConfig(keras_terminal=keras_terminal))
    agent.config = SarsaConfig(keras_terminal=keras_terminal, gamma=0.5, boltzmann_tau=0.01)
    agent._q = lambda o: np.array([o[0], 10.0 * o[0] + 1.0])  # greedy (tau small): action 1
    updates: list[tuple[float, int, float]] = []
    agent._update = lambda s, a, target: updates.append((float(s[0]), int(a), float(target)))
    obs = [np.full(4, float(k)) for k in range(4)]
    rewards = [1.0, 2.0, -100.0]
    agent.begin_episode(obs[0])
    for k in range(3):
        a = agent.act(obs[k])
        agent.observe(obs[k], a, rewards[k], obs[k + 1], k == 2, False)
    return updates


def test_keras_terminal_updates_as_keras_rl_did():
    """Textbook SARSA: each transition bootstraps from Q(s', a') and the terminal one takes r.
    keras-rl: the transition before the terminal step takes r alone, and the terminal one
    bootstraps from the final observation's Q (here Q(o_3)[1] = 31)."""
    g = 0.5
    assert _scripted(False) == [
        (0.0, 1, 1.0 + g * 11.0),
        (1.0, 1, 2.0 + g * 21.0),
        (2.0, 1, -100.0),
    ]
    assert _scripted(True) == [(0.0, 1, 1.0 + g * 11.0), (1.0, 1, 2.0), (2.0, 1, -100.0 + g * 31.0)]


def test_sarsa_quirks_off_by_default_and_out_of_stored_ids():
    default = run_identity("LunarLander-v3", "sarsa", SarsaConfig(), 100_000)
    assert "weight_init" not in default["config"]
    assert "keras_terminal" not in default["config"]
    both = run_identity(
        "LunarLander-v3", "sarsa", SarsaConfig(weight_init="glorot", keras_terminal=True), 100_000
    )
    assert both["config"]["weight_init"] == "glorot" and both["config"]["keras_terminal"] is True


def test_sarsa_with_the_original_details_is_seeded():
    """A short run with both options: the same seed twice gives the same episodes, and they differ
    from the default agent's (the options do something)."""
    from fml.experiment.train import train

    cfg = {"weight_init": "glorot", "keras_terminal": True}
    a = train("sarsa", "CartPole-v1", 400, seed=0, params=cfg)
    b = train("sarsa", "CartPole-v1", 400, seed=0, params=cfg)
    c = train("sarsa", "CartPole-v1", 400, seed=0)
    assert a["return"].tolist() == b["return"].tolist()
    assert a["return"].tolist() != c["return"].tolist()
