"""The episode record: a gymnasium wrapper that every agent trains through.

Putting the record (and the step budget) in a wrapper makes the protocol the same for every agent,
our own and stable-baselines3's alike: the agent just steps its environment, and the wrapper

- seeds the environment on its first ``reset`` with the run's seed,
- counts steps and refuses a step past the budget (:class:`BudgetExhausted`),
- records one row per finished episode, and the partial one the budget cuts,
- times the environment's own ``step``/``reset``, and drives the run's progress bar,
- keeps what it takes to *replay* the episode in progress (the environment generator's state
  before its ``reset``, the reset's arguments, the actions since), so that a checkpoint can
  restore any environment to the step (:meth:`EpisodeRecorder.snapshot`).
"""

from __future__ import annotations

import copy
import time
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm


class BudgetExhausted(RuntimeError):
    """Raised by a step past the run's budget; the training protocol catches it."""


class EpisodeRecorder(gym.Wrapper):
    """Record every episode of a training run and enforce its step budget.

    ``rows`` holds one dict per episode: ``episode, step, return, length, terminated, cut``, where
    ``step`` is the number of training steps at the episode's end and ``cut`` marks the partial
    episode that the budget ended (added by :meth:`finish`).
    """

    def __init__(
        self, env: gym.Env, budget: int, seed: int, progress: bool = False, desc: str = ""
    ):
        super().__init__(env)
        self.budget = int(budget)
        self.seed = int(seed)
        self.steps = 0
        self.rows: list[dict[str, Any]] = []
        self.env_seconds = 0.0
        self._ret = 0.0
        self._len = 0
        self._seeded = False
        self.last_obs: Any = None
        """The last observation ``reset`` or ``step`` returned (a checkpoint checks its replay)."""
        self._episode: dict[str, Any] = {"seed": None, "options": None, "rng": None, "actions": []}
        self.before_step: Any = None
        """Called as ``before_step(steps, evaluations)`` at the top of every step (a run's
        :class:`~fml.experiment.evaluation.Evaluator`); None: nothing."""
        self.evaluations: list[dict[str, Any]] = []
        """Rows of the run's evaluation episodes so far (checkpointed with the rest)."""
        self._bar = tqdm(
            total=self.budget, disable=not progress, desc=desc, unit="step", mininterval=0.5
        )

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if not self._seeded:
            seed = self.seed if seed is None else seed
            self._seeded = True
        self._episode = {
            "seed": seed, "options": copy.deepcopy(options), "rng": self._rng_state(),
            "actions": [],
        }  # fmt: skip
        t0 = time.perf_counter()
        out = self.env.reset(seed=seed, options=options)
        self.env_seconds += time.perf_counter() - t0
        self._ret, self._len = 0.0, 0
        self.last_obs = out[0]
        return out

    def step(self, action):
        if self.steps >= self.budget:
            raise BudgetExhausted(f"step budget of {self.budget} reached")
        if self.before_step is not None:
            self.before_step(self.steps, self.evaluations)
        t0 = time.perf_counter()
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.env_seconds += time.perf_counter() - t0
        self._episode["actions"].append(copy.deepcopy(action))
        self.last_obs = obs
        self.steps += 1
        self._ret += float(reward)
        self._len += 1
        self._bar.update(1)
        if terminated or truncated:
            self._record(terminated=bool(terminated), cut=False)
        return obs, reward, terminated, truncated, info

    def _record(self, terminated: bool, cut: bool) -> None:
        self.rows.append(
            {
                "episode": len(self.rows),
                "step": self.steps,
                "return": self._ret,
                "length": self._len,
                "terminated": terminated,
                "cut": cut,
            }
        )
        self._bar.set_postfix(ep=len(self.rows), ret=f"{self._ret:.1f}", refresh=False)
        self._ret, self._len = 0.0, 0

    # -- checkpoints ---------------------------------------------------------------------------
    def _rng_state(self) -> dict[str, Any] | None:
        rng = getattr(self.env.unwrapped, "_np_random", None)
        return None if rng is None else copy.deepcopy(rng.bit_generator.state)

    def snapshot(self) -> dict[str, Any]:
        """Everything needed to put a fresh recorder (and its environment) where this one is."""
        space = self.env.action_space
        space_rng = getattr(space, "_np_random", None)
        return {
            "budget": self.budget, "seed": self.seed, "steps": self.steps,
            "rows": copy.deepcopy(self.rows), "env_seconds": self.env_seconds,
            "evaluations": copy.deepcopy(self.evaluations),
            "ret": self._ret, "len": self._len, "seeded": self._seeded,
            "episode": copy.deepcopy(self._episode),
            "action_space_rng": None if space_rng is None else copy.deepcopy(
                space_rng.bit_generator.state),
        }  # fmt: skip

    def restore(self, snap: dict[str, Any]) -> np.ndarray | None:
        """Restore :meth:`snapshot` into this (fresh) recorder: replay the episode in progress in
        the environment and return its current observation (None if it was never reset)."""
        if (snap["budget"], snap["seed"]) != (self.budget, self.seed):
            raise ValueError(
                f"checkpoint for budget {snap['budget']} and seed {snap['seed']}, "
                f"this run has {self.budget} and {self.seed}"
            )
        ep = snap["episode"]
        obs = None
        if snap["seeded"]:
            if ep["rng"] is not None:
                self.env.unwrapped.np_random.bit_generator.state = copy.deepcopy(ep["rng"])
            obs, _ = self.env.reset(seed=ep["seed"], options=copy.deepcopy(ep["options"]))
            for action in ep["actions"]:
                obs, *_ = self.env.step(copy.deepcopy(action))
        if snap["action_space_rng"] is not None:
            self.env.action_space.np_random.bit_generator.state = snap["action_space_rng"]
        self.steps, self.rows = snap["steps"], copy.deepcopy(snap["rows"])
        self.evaluations = copy.deepcopy(snap.get("evaluations", []))
        self.env_seconds, self._ret, self._len = snap["env_seconds"], snap["ret"], snap["len"]
        self._seeded, self._episode = snap["seeded"], copy.deepcopy(ep)
        self.last_obs = obs
        self._bar.update(self.steps)
        return None if obs is None else np.asarray(obs, dtype=np.float64).ravel()

    def finish(self) -> None:
        """Record the episode in progress (if any) as cut by the budget; close the progress bar."""
        if self._len > 0:
            self._record(terminated=False, cut=True)
        self._bar.close()


class TrajectoryRecorder(gym.Wrapper):
    """Keep every step's observation, action and reward, as :class:`fml.analysis.model_error.Trajectory`
    episodes (``trajectories``, finished episodes only)."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.trajectories: list = []
        self._obs: list = []
        self._act: list = []
        self._rew: list = []

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs, self._act, self._rew = [np.asarray(obs, dtype=np.float64).ravel()], [], []
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._act.append(np.asarray(action, dtype=np.float64).reshape(-1))
        self._rew.append(float(reward))
        self._obs.append(np.asarray(obs, dtype=np.float64).ravel())
        if terminated or truncated:
            from fml.types import Trajectory

            self.trajectories.append(
                Trajectory(
                    np.array(self._obs),
                    np.array(self._act),
                    np.array(self._rew),
                    bool(terminated),
                    bool(truncated),
                )  # fmt: skip
            )
        return obs, reward, terminated, truncated, info
