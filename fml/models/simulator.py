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

CartPole, the Pendulum and the Acrobots are also stepped **batched**: all plans at once in
numpy, the same arithmetic as gymnasium's ``step`` in the same order and types (a numpy
scalar's ``x**2`` is the C library's ``pow(x, 2)``, which is not always ``x * x`` nor, on CPUs
with AVX-512, numpy's array ``np.power``: the batched code squares element by element as numpy
scalars, :func:`_pow2`, and rebuilds angles with the C library's ``atan2``), so the rollouts equal the per-plan ones bit for bit
(``tests/test_simulator.py``) in a tenth to a seventeenth of the time
(``benchmarks/simulator_speed.py``). Other tasks (Swimmer) step plan by plan.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from fml.envs import ACROBOT_HEIGHT_ID, AcrobotHeightEnv, resolve
from fml.numerics import atan2
from fml.types import ActionSpec, History, Rollout


class UnsupportedTaskError(ValueError):
    """The task's state cannot be set from an observation."""


def _classic(env, obs):
    env.state = np.asarray(obs, dtype=np.float64).copy()
    if hasattr(env, "steps_beyond_terminated"):  # CartPole: a fresh, live episode
        env.steps_beyond_terminated = None


def _pendulum(env, obs):
    env.state = np.array([math.atan2(obs[1], obs[0]), obs[2]], dtype=np.float64)


def _acrobot(env, obs):
    env.state = np.array(
        [math.atan2(obs[1], obs[0]), math.atan2(obs[3], obs[2]), obs[4], obs[5]], dtype=np.float64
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


def _pow2(x: np.ndarray) -> np.ndarray:
    """``x**2`` as gymnasium computes it on one state (a numpy scalar's power: the C library's
    ``pow``, ``powf`` for float32), elementwise. Not ``np.power`` on the array: on CPUs with
    AVX-512 numpy computes array powers with its own SIMD routine, which differs from ``pow`` in
    the last bit for ~3% of inputs (and ``x * x`` for ~0.1%); element by element as numpy
    scalars it is the same on every CPU."""
    return np.array([v**2 for v in x.ravel()], dtype=x.dtype).reshape(x.shape)


def _pendulum_batch(env, obs: np.ndarray, actions: np.ndarray) -> Rollout:
    """gymnasium's ``PendulumEnv.step`` for ``obs (pop, 3)`` over ``actions (pop, H, 1)``."""
    pop, H, _ = actions.shape
    th = atan2(obs[:, 1], obs[:, 0])
    thdot = obs[:, 2].astype(np.float64)
    g, m, length, dt = env.g, env.m, env.l, env.dt
    lo, hi = np.float32(-env.max_torque), np.float32(env.max_torque)
    states = np.empty((pop, H, 3))
    rewards = np.empty((pop, H))
    for h in range(H):
        u = np.clip(actions[:, h, 0].astype(np.float32), lo, hi)
        costs = (_pow2(((th + np.pi) % (2 * np.pi)) - np.pi) + 0.1 * _pow2(thdot)
                 + 0.001 * _pow2(u))  # fmt: skip
        newthdot = thdot + (3 * g / (2 * length) * np.sin(th) + 3.0 / (m * length**2) * u) * dt
        newthdot = np.clip(newthdot, -env.max_speed, env.max_speed)
        th = th + newthdot * dt
        thdot = newthdot
        states[:, h, 0] = np.cos(th).astype(np.float32)
        states[:, h, 1] = np.sin(th).astype(np.float32)
        states[:, h, 2] = thdot.astype(np.float32)
        rewards[:, h] = -costs
    return Rollout(states, rewards, np.zeros((pop, H), dtype=bool))


def _cartpole_batch(env, obs: np.ndarray, actions: np.ndarray) -> Rollout:
    """gymnasium's ``CartPoleEnv.step`` (Euler, reward 1 a step and on the falling step) for
    ``obs (pop, 4)`` over ``actions (pop, H, 1)``; after a termination the state stays and
    rewards are 0."""
    pop, H, _ = actions.shape
    x, x_dot, theta, theta_dot = (obs[:, i].astype(np.float64) for i in range(4))
    e = env
    states = np.empty((pop, H, 4))
    rewards = np.zeros((pop, H))
    term = np.zeros((pop, H), dtype=bool)
    done = np.zeros(pop, dtype=bool)
    last = obs.astype(np.float32).astype(np.float64)
    for h in range(H):
        force = np.where(actions[:, h, 0].astype(np.int64) == 1, e.force_mag, -e.force_mag)
        costheta, sintheta = np.cos(theta), np.sin(theta)
        temp = (force + e.polemass_length * np.square(theta_dot) * sintheta) / e.total_mass
        thetaacc = (e.gravity * sintheta - costheta * temp) / (
            e.length * (4.0 / 3.0 - e.masspole * np.square(costheta) / e.total_mass))  # fmt: skip
        xacc = temp - e.polemass_length * thetaacc * costheta / e.total_mass
        nx = x + e.tau * x_dot
        nx_dot = x_dot + e.tau * xacc
        ntheta = theta + e.tau * theta_dot
        ntheta_dot = theta_dot + e.tau * thetaacc
        live = ~done
        x, x_dot = np.where(live, nx, x), np.where(live, nx_dot, x_dot)
        theta, theta_dot = np.where(live, ntheta, theta), np.where(live, ntheta_dot, theta_dot)
        now = np.stack([x, x_dot, theta, theta_dot], axis=1).astype(np.float32)
        last = np.where(live[:, None], now, last)
        fell = (x < -e.x_threshold) | (x > e.x_threshold) | (theta < -e.theta_threshold_radians) | (
            theta > e.theta_threshold_radians)  # fmt: skip
        rewards[:, h] = np.where(live, 1.0, 0.0)
        done = done | (live & fell)
        term[:, h] = done
        states[:, h] = last
    return Rollout(states, rewards, term)


def _acrobot_derivs(e, y: list[np.ndarray], a: np.ndarray) -> list[np.ndarray]:
    """gymnasium's ``AcrobotEnv._dsdt`` ("book" dynamics) elementwise, its expression order kept
    (numpy values' squares through :func:`_pow2`, Python constants as Python floats), for the
    state ``y = [theta1, theta2, dtheta1, dtheta2]`` of every plan and their torques ``a``."""
    th1, th2, dth1, dth2 = y
    m1, m2, l1 = e.LINK_MASS_1, e.LINK_MASS_2, e.LINK_LENGTH_1
    lc1, lc2, I1, I2, g = e.LINK_COM_POS_1, e.LINK_COM_POS_2, e.LINK_MOI, e.LINK_MOI, 9.8
    pi = np.pi
    d1 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * np.cos(th2)) + I1 + I2
    d2 = m2 * (lc2**2 + l1 * lc2 * np.cos(th2)) + I2
    phi2 = m2 * lc2 * g * np.cos(th1 + th2 - pi / 2.0)
    phi1 = (-m2 * l1 * lc2 * _pow2(dth2) * np.sin(th2)
            - 2 * m2 * l1 * lc2 * dth2 * dth1 * np.sin(th2)
            + (m1 * lc1 + m2 * l1) * g * np.cos(th1 - pi / 2)
            + phi2)  # fmt: skip
    ddth2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * _pow2(dth1) * np.sin(th2) - phi2) / (
        m2 * lc2**2 + I2 - _pow2(d2) / d1)  # fmt: skip
    ddth1 = -(d2 * ddth2 + phi1) / d1
    return [dth1, dth2, ddth1, ddth2]


def _acrobot_batch(env, obs: np.ndarray, actions: np.ndarray) -> Rollout:
    """gymnasium's ``AcrobotEnv.step`` (one RK4 step of ``dt``, angles wrapped, velocities
    bounded) for ``obs (pop, 6)`` over ``actions (pop, H, 1)``; the reward and termination of
    ``Acrobot-v1`` (-1 a step, the tip above the bar ends it) or of ``fml/AcrobotHeight-v1``
    (the tip height, no end)."""
    pop, H, _ = actions.shape
    e = env
    height = isinstance(e, AcrobotHeightEnv)
    y = [atan2(obs[:, 1], obs[:, 0]), atan2(obs[:, 3], obs[:, 2]),
         obs[:, 4].astype(np.float64), obs[:, 5].astype(np.float64)]  # fmt: skip
    torques = np.asarray(e.AVAIL_TORQUE, dtype=np.float64)
    states = np.empty((pop, H, 6))
    rewards = np.zeros((pop, H))
    term = np.zeros((pop, H), dtype=bool)
    done = np.zeros(pop, dtype=bool)
    last = obs.astype(np.float32).astype(np.float64)
    dt = e.dt - 0  # rk4's step: t[1] - t[0] of t = [0, dt]
    dt2 = dt / 2.0
    for h in range(H):
        a = torques[actions[:, h, 0].astype(np.int64)]
        k1 = _acrobot_derivs(e, y, a)
        k2 = _acrobot_derivs(e, [y[i] + dt2 * k1[i] for i in range(4)], a)
        k3 = _acrobot_derivs(e, [y[i] + dt2 * k2[i] for i in range(4)], a)
        k4 = _acrobot_derivs(e, [y[i] + dt * k3[i] for i in range(4)], a)
        ns = [y[i] + dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(4)]
        for i in (0, 1):  # wrap(x, -pi, pi)
            diff = np.pi - (-np.pi)
            while (ns[i] > np.pi).any():
                ns[i] = np.where(ns[i] > np.pi, ns[i] - diff, ns[i])
            while (ns[i] < -np.pi).any():
                ns[i] = np.where(ns[i] < -np.pi, ns[i] + diff, ns[i])
        ns[2] = np.minimum(np.maximum(ns[2], -e.MAX_VEL_1), e.MAX_VEL_1)
        ns[3] = np.minimum(np.maximum(ns[3], -e.MAX_VEL_2), e.MAX_VEL_2)
        live = ~done
        y = [np.where(live, ns[i], y[i]) for i in range(4)]
        now = np.stack([np.cos(y[0]), np.sin(y[0]), np.cos(y[1]), np.sin(y[1]), y[2], y[3]],
                       axis=1).astype(np.float32)  # fmt: skip
        last = np.where(live[:, None], now, last)
        if height:
            rewards[:, h] = np.where(live, -np.cos(y[0]) - np.cos(y[0] + y[1]), 0.0)
        else:
            ended = -np.cos(y[0]) - np.cos(y[1] + y[0]) > 1.0
            rewards[:, h] = np.where(live, np.where(ended, 0.0, -1.0), 0.0)
            done = done | (live & ended)
        term[:, h] = done
        states[:, h] = last
    return Rollout(states, rewards, term)


def _batchable(task: str, env) -> bool:
    """Whether ``task``'s env is the variant the batched step reproduces."""
    if task == "CartPole-v1":
        return env.kinematics_integrator == "euler" and not env._sutton_barto_reward
    if task in ("Acrobot-v1", ACROBOT_HEIGHT_ID):
        return env.book_or_nips == "book" and env.torque_noise_max == 0 and env.dt == 0.2
    return task == "Pendulum-v1"


BATCH_MIN = 6
"""Fewest plans stepped batched: below it numpy's per-call overhead loses to gymnasium's own
step (measured: MCTS's one-plan rollouts of ~15 steps took 1.6 ms batched against 0.3 plan by
plan on CartPole; the two cross at 4-5 plans on CartPole, the Pendulum and the Acrobot)."""

BATCHED = {"CartPole-v1": _cartpole_batch, "Pendulum-v1": _pendulum_batch,
           "Acrobot-v1": _acrobot_batch, ACROBOT_HEIGHT_ID: _acrobot_batch}  # fmt: skip
"""Tasks stepped for all plans at once (module docstring)."""


def supports(task: str) -> bool:
    """Whether :class:`SimulatorModel` can plan on ``task``."""
    return resolve(task) in SETTERS


class SimulatorModel:
    """The true dynamics of ``task`` with the forward-model API (``memory = 1``).

    ``rollout(history, actions (pop, H, A))`` returns the true next states, rewards and
    termination flags; after a termination the state stays and rewards are 0. ``batched``: step
    all plans at once where the task has a batched step (:data:`BATCHED`; the same numbers).
    """

    memory = 1

    def __init__(self, task: str, batched: bool = True):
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
        self._batch = BATCHED.get(env_id) if batched and _batchable(env_id, self._env) else None
        """The batched step of the task (module docstring), or None: plan by plan."""

    def rollout(self, history: History, actions: np.ndarray) -> Rollout:
        actions = np.asarray(actions, dtype=np.float64)
        pop, H, _ = actions.shape
        hist = history.repeat(pop)
        if self._batch is not None and pop >= BATCH_MIN:
            return self._batch(self._env, np.asarray(hist.obs[:, -1], dtype=np.float64), actions)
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
