"""The agent registry: every agent is registered here, in one place.

``make_agent(name, env, seed, params)`` builds any registered agent. Each entry's
``meta["spaces"]`` says which action spaces it supports ("discrete", "box"); ``meta["check"]``
(optional) validates a config against a task before any compute; ``meta["identity"]`` (optional)
gives a run's identity payload where the config alone does not, ``meta["preset"]`` (optional) the
parameters a preset sets over another agent's defaults, and ``meta["torch"]`` marks the
agents whose results depend on torch's CPU code paths (see :mod:`fml.experiment.identity`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from fml.agents.cem import CEMAgent, CEMAgentConfig
from fml.agents.dfm import (
    DFM_PLUS,
    DFM_PLUS_VERSION,
    DFM_PLUS_VERSIONS,
    DFMConfig,
    ForwardModelAgent,
    check_for_env,
    configure,
    configure_plus,
)
from fml.agents.naf import NAFAgent, NAFConfig
from fml.agents.random import RandomAgent, RandomConfig
from fml.agents.sarsa import SarsaAgent, SarsaConfig
from fml.agents.sb3 import (
    DQNConfig,
    PPOConfig,
    SACConfig,
    identity_of,
    make_dqn,
    make_ppo,
    make_sac,
)
from fml.registry import Registry, UnknownNameError

AGENTS: Registry = Registry("agent")
"""Every agent, by name; ``factory(env, rng, config)``."""

AGENTS.register("random", RandomAgent, RandomConfig, "uniform random actions; no learning",
                spaces=("discrete", "box"))  # fmt: skip
AGENTS.register("dfm", ForwardModelAgent, DFMConfig,
                "forward model learning: decomposed decision-tree model + RHEA (the paper's agent)",
                configure=configure, check=check_for_env, spaces=("discrete", "box"))  # fmt: skip
AGENTS.register("dfm_plus", ForwardModelAgent, DFMConfig,
                "DFM beyond the paper, a preset by kind of actions: iCEM on 5 extra trees, "
                "discount 0.99, on box actions, 5 extra trees with pessimism (their "
                "disagreement subtracted) on discrete ones (version 3; older ones by --set "
                "preset=N: fml.agents.dfm.DFM_PLUS_VERSIONS)",
                configure=configure_plus, check=check_for_env, spaces=("discrete", "box"),
                preset=DFM_PLUS, preset_versions=(DFM_PLUS_VERSION, sorted(DFM_PLUS_VERSIONS)))  # fmt: skip
AGENTS.register("dqn", make_dqn, DQNConfig,
                "DQN (stable-baselines3) configured like the original, Boltzmann exploration",
                torch=True, spaces=("discrete",))  # fmt: skip
AGENTS.register("sarsa", SarsaAgent, SarsaConfig,
                "deep SARSA (torch), MLP 512-256-64, Boltzmann exploration",
                torch=True, spaces=("discrete",))  # fmt: skip
AGENTS.register("cem", CEMAgent, CEMAgentConfig,
                "cross-entropy policy search over softmax-MLP weights (keras-rl's CEM)",
                spaces=("discrete",))  # fmt: skip
AGENTS.register("naf", NAFAgent, NAFConfig,
                "normalized advantage functions (torch), continuous Q-learning",
                torch=True, spaces=("box",))  # fmt: skip
AGENTS.register("ppo", make_ppo, PPOConfig,
                "PPO (stable-baselines3), per-task hyperparameters in fml/data/agents/ppo.yaml",
                torch=True, spaces=("discrete", "box"), identity=identity_of("ppo"))  # fmt: skip
AGENTS.register("sac", make_sac, SACConfig,
                "SAC (stable-baselines3), per-task hyperparameters in fml/data/agents/sac.yaml",
                torch=True, spaces=("box",), identity=identity_of("sac"))  # fmt: skip


def space_kind(space: gym.Space) -> str:
    """``"discrete"`` or ``"box"`` for an action space."""
    if isinstance(space, gym.spaces.Discrete):
        return "discrete"
    if isinstance(space, gym.spaces.Box):
        return "box"
    raise TypeError(f"unsupported action space {space!r}")


def check_agent_for(name: str, action_space: gym.Space) -> None:
    """Raise if agent ``name`` cannot act in ``action_space``."""
    entry = AGENTS.get(name)
    kind = space_kind(action_space)
    if kind not in entry.meta.get("spaces", ()):
        raise UnknownNameError(
            f"agent {name!r} supports {list(entry.meta['spaces'])} action spaces, "
            f"not {kind} ({action_space})"
        )


def make_agent(
    name: str,
    env: gym.Env,
    seed: int | np.random.Generator,
    params: Mapping[str, Any] | Any | None = None,
):
    """Build agent ``name`` on ``env``; ``params`` is a dict of overrides or a ready config."""
    entry = AGENTS.get(name)
    check_agent_for(name, env.action_space)
    config = (params if isinstance(params, entry.config_cls)
              else entry.make_config(params, space_kind(env.action_space)))  # fmt: skip
    if "check" in entry.meta:
        entry.meta["check"](config, env)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    return entry.factory(env, rng, config)
