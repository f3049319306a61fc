"""The study's tasks: one registry between the paper's names and current gymnasium ids.

The paper (2020) used gym ids that have since been replaced: LunarLander-v2 is now v3,
Pendulum-v0 is v1, Swimmer-v2 (mujoco-py) is v5. Its Acrobot column did not measure gym's
Acrobot-v1 either: the original code used a modified Acrobot whose reward is the tip height
``-cos(t1) - cos(t1 + t2)`` and which never terminates early (500 steps an episode). That variant is
registered here as ``fml/AcrobotHeight-v1``.

Any other gymnasium id with a Box observation space can be used as a task without code changes.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from gymnasium.envs.classic_control.acrobot import AcrobotEnv

ACROBOT_HEIGHT_ID = "fml/AcrobotHeight-v1"


def tip_height(theta1: float | np.ndarray, theta2: float | np.ndarray) -> np.ndarray:
    """Height of the Acrobot's tip above the pivot, ``-cos(t1) - cos(t1 + t2)``."""
    return -np.cos(theta1) - np.cos(theta1 + theta2)


class AcrobotHeightEnv(AcrobotEnv):
    """Acrobot with the original study's reward: the tip height after each step, no goal end.

    Dynamics, observation and action space are gymnasium's ``Acrobot-v1``. The reward of a step
    is ``-cos(theta1) - cos(theta1 + theta2)`` of the state after it (range -2..2; about -1 per
    step when hanging still), and the episode only ends by the 500-step time limit.
    """

    def step(self, a):
        obs, _reward, _terminated, truncated, info = super().step(a)
        assert self.state is not None
        reward = tip_height(float(self.state[0]), float(self.state[1]))
        return obs, float(reward), False, truncated, info


if ACROBOT_HEIGHT_ID not in gym.registry:
    gym.register(
        id=ACROBOT_HEIGHT_ID,
        entry_point="fml.envs:AcrobotHeightEnv",
        max_episode_steps=500,
    )


@dataclass(frozen=True)
class Task:
    """One task of the study."""

    name: str
    """The gymnasium id we run (current version)."""
    paper_name: str | None
    """The id the paper printed for this task, or None if the paper has no such column."""
    description: str
    """One line for listings."""


TASKS: dict[str, Task] = {
    t.name: t
    for t in [
        Task("CartPole-v1", "CartPole-v1", "balance a pole on a cart; +1 per step, 500 steps max"),
        Task(
            ACROBOT_HEIGHT_ID,
            "Acrobot-v1",
            "the paper's Acrobot: reward = tip height, 500 steps, no goal termination",
        ),
        Task("Acrobot-v1", None, "gymnasium's Acrobot: -1 per step until the tip passes the line"),
        Task("LunarLander-v3", "LunarLander-v2", "land on the pad with 4 discrete engine actions"),
        Task("Pendulum-v1", "Pendulum-v0", "swing up and hold a pendulum; 1-D torque, 200 steps"),
        Task("Swimmer-v5", "Swimmer-v2", "MuJoCo swimmer; 2-D torques, 1000 steps"),
    ]
}
"""The study's tasks by gymnasium id."""

PAPER_TASKS: dict[str, str] = {
    "CartPole-v1": "CartPole-v1",
    "Acrobot-v1": ACROBOT_HEIGHT_ID,
    "LunarLander-v2": "LunarLander-v3",
    "Pendulum-v0": "Pendulum-v1",
    "Swimmer-v2": "Swimmer-v5",
}
"""The paper's env names (Table II columns) to the task that reproduces each."""

_ALIASES: dict[str, str] = {
    "LunarLander-v2": "LunarLander-v3",
    "Pendulum-v0": "Pendulum-v1",
    "Swimmer-v2": "Swimmer-v5",
    "AcrobotHeight-v1": ACROBOT_HEIGHT_ID,
    "cartpole": "CartPole-v1",
    "acrobot": ACROBOT_HEIGHT_ID,
    "acrobot-height": ACROBOT_HEIGHT_ID,
    "lunarlander": "LunarLander-v3",
    "pendulum": "Pendulum-v1",
    "swimmer": "Swimmer-v5",
}


class UnknownTaskError(ValueError):
    """A task name that is neither a study task, an alias, nor a registered gymnasium id."""


def task_listing() -> str:
    """A human-readable list of the study's tasks."""
    lines = []
    for t in TASKS.values():
        paper = f" (paper: {t.paper_name})" if t.paper_name else ""
        lines.append(f"  {t.name:<22}{paper:<26} {t.description}")
    return "\n".join(lines)


def resolve(name: str) -> str:
    """Map a task name (study id, paper id, alias or any gymnasium id) to a gymnasium id.

    Old paper ids map to their current versions (``LunarLander-v2`` -> ``LunarLander-v3``).
    ``Acrobot-v1`` means gymnasium's own Acrobot; the paper's Acrobot column is
    ``fml/AcrobotHeight-v1`` (see :data:`PAPER_TASKS`).
    """
    if not isinstance(name, str) or not name:
        raise UnknownTaskError(f"task must be a non-empty string, got {name!r}")
    if name in TASKS:
        return name
    if name in _ALIASES:
        return _ALIASES[name]
    if name.lower() in _ALIASES:
        return _ALIASES[name.lower()]
    if name in gym.registry:
        return name
    raise UnknownTaskError(
        f"unknown task {name!r}. The study's tasks are:\n{task_listing()}\n"
        "Any other registered gymnasium id with a Box observation space works too."
    )


def paper_task(paper_name: str) -> str:
    """The task that reproduces one of the paper's columns (``Acrobot-v1`` -> the height variant)."""
    try:
        return PAPER_TASKS[paper_name]
    except KeyError:
        raise UnknownTaskError(
            f"unknown paper env {paper_name!r}; the paper's envs are {sorted(PAPER_TASKS)}"
        ) from None


def check_task(name: str) -> str:
    """Resolve ``name`` and check, without stepping, that it has a Box observation space."""
    env_id = resolve(name)
    env = gym.make(env_id)
    try:
        if not isinstance(env.observation_space, gym.spaces.Box):
            raise UnknownTaskError(
                f"task {name!r} has observation space {env.observation_space}; fml needs a Box"
            )
        if not isinstance(env.action_space, gym.spaces.Discrete | gym.spaces.Box):
            raise UnknownTaskError(
                f"task {name!r} has action space {env.action_space}; fml needs Discrete or Box"
            )
    finally:
        env.close()
    return env_id


def make_env(name: str, seed: int | None = None, **kwargs) -> gym.Env:
    """Make the task's environment; its action and observation spaces are seeded with ``seed``.

    The environment itself is seeded on its first ``reset`` by the training protocol.
    """
    env = gym.make(resolve(name), **kwargs)
    if not isinstance(env.observation_space, gym.spaces.Box):
        env.close()
        raise UnknownTaskError(
            f"task {name!r} has observation space {env.observation_space}; fml needs a Box"
        )
    if seed is not None:
        env.action_space.seed(seed)
        env.observation_space.seed(seed)
    return env
