"""A simulator-backed model: the task itself, behind the forward-model ``rollout`` API.

For each plan it sets a private copy of the task to the state behind the current observation and
steps it through the plan, so a planner can be judged on the true dynamics (planner quality apart
from model quality). The state is rebuilt from the observation:

- CartPole, MountainCar(Continuous): the observation is the state.
- Pendulum: ``(cos t, sin t, tdot)`` -> ``(t, tdot)``.
- Acrobot (and ``fml/AcrobotHeight-v1``): ``(cos t1, sin t1, cos t2, sin t2, dt1, dt2)`` -> angles.
- MuJoCo Swimmer (v5, default observation): ``qpos[2:]`` and ``qvel``; the hidden x/y position is
  set to 0, which changes nothing since the dynamics and the reward (forward velocity) do not
  depend on it.

Box2D tasks (LunarLander) cannot be set to a state: they raise :class:`UnsupportedTaskError`, as
does any other task not listed. Observations are float32, so the rebuilt state is rounded to
float32 precision.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from fml.envs import resolve
from fml.types import ActionSpec, History, Rollout


class UnsupportedTaskError(ValueError):
    """The task's state cannot be set from an observation."""


def _classic(env, obs):
    env.state = np.asarray(obs, dtype=np.float64).copy()
    if hasattr(env, "steps_beyond_terminated"):  # CartPole: a fresh, live episode
        env.steps_beyond_terminated = None


def _pendulum(env, obs):
    env.state = np.array([np.arctan2(obs[1], obs[0]), obs[2]], dtype=np.float64)


def _acrobot(env, obs):
    env.state = np.array(
        [np.arctan2(obs[1], obs[0]), np.arctan2(obs[3], obs[2]), obs[4], obs[5]], dtype=np.float64
    )


def _swimmer(env, obs):
    nq = env.model.nq
    qpos = np.zeros(nq)
    qpos[2:] = obs[: nq - 2]
    qvel = np.asarray(obs[nq - 2 :], dtype=np.float64)
    env.set_state(qpos, qvel)


SETTERS = {
    "CartPole-v1": _classic,
    "MountainCar-v0": _classic,
    "MountainCarContinuous-v0": _classic,
    "Pendulum-v1": _pendulum,
    "Acrobot-v1": _acrobot,
    "fml/AcrobotHeight-v1": _acrobot,
    "Swimmer-v5": _swimmer,
}
"""Tasks whose state can be set from an observation."""


def supports(task: str) -> bool:
    """Whether :class:`SimulatorModel` can plan on ``task``."""
    return resolve(task) in SETTERS


class SimulatorModel:
    """The true dynamics of ``task`` with the forward-model API (``memory = 1``).

    ``rollout(history, actions (pop, H, A))`` returns the true next states, rewards and
    termination flags; after a termination the state stays and rewards are 0.
    """

    memory = 1

    def __init__(self, task: str):
        env_id = resolve(task)
        if env_id not in SETTERS:
            raise UnsupportedTaskError(
                f"the simulator model cannot set the state of {env_id!r} (Box2D tasks never can); "
                f"supported: {sorted(SETTERS)}"
            )
        self.task = env_id
        self._env = gym.make(env_id).unwrapped  # no time limit, no wrappers
        self._env.reset(seed=0)
        self._set = SETTERS[env_id]
        self.spec = ActionSpec.from_space(self._env.action_space)
        self.obs_dim = int(np.prod(self._env.observation_space.shape or ()))
        self.act_dim = self.spec.act_dim
        self.is_fitted = True

    def rollout(self, history: History, actions: np.ndarray) -> Rollout:
        actions = np.asarray(actions, dtype=np.float64)
        pop, H, _ = actions.shape
        hist = history.repeat(pop)
        states = np.empty((pop, H, self.obs_dim))
        rewards = np.zeros((pop, H))
        term = np.zeros((pop, H), dtype=bool)
        env = self._env
        for p in range(pop):
            self._set(env, hist.obs[p, -1])
            obs = hist.obs[p, -1]
            done = False
            for h in range(H):
                if not done:
                    obs, r, terminated, _, _ = env.step(self.spec.to_env(actions[p, h]))
                    rewards[p, h] = r
                    done = bool(terminated)
                term[p, h] = done
                states[p, h] = obs
        return Rollout(states, rewards, term)
