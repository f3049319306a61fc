"""The training protocol, as the paper ran it.

One agent trains continuously on one task for a budget of environment steps, and every episode is
recorded. The result is a tidy table with one row per episode (see :data:`EPISODE_COLUMNS`).

Seeds: the run's ``seed`` seeds the environment's first reset and its action space; the agent
draws from its own generator, spawned from the same seed. The same seed gives the same table.
"""

from __future__ import annotations

import copy
import numbers
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from fml.agents import AGENTS, check_agent_for, make_agent, space_kind
from fml.envs import check_task, make_env
from fml.experiment import checkpoint
from fml.experiment.evaluation import Evaluation, Evaluator, check_evaluation
from fml.experiment.identity import run_hash, run_id, run_identity
from fml.experiment.recorder import BudgetExhausted, EpisodeRecorder, TrajectoryRecorder
from fml.settings import ConfigError, as_dict

EPISODE_COLUMNS = [
    "task",
    "agent",
    "seed",
    "episode",
    "step",
    "return",
    "length",
    "terminated",
    "cut",
]
"""Columns of an episode table. ``step``: training steps at the episode's end; ``cut``: the budget
ended the episode early (only ever the last one of a run)."""

EPISODE_DTYPES = {"task": "str", "agent": "str", "seed": "int64", "episode": "int64",
                  "step": "int64", "return": "float64", "length": "int64", "terminated": bool,
                  "cut": bool}  # fmt: skip
"""The dtype of each of :data:`EPISODE_COLUMNS` (as the store writes them)."""


def empty_episodes(extra: Sequence[str] = ()) -> pd.DataFrame:
    """An episode table with no rows but typed columns (plus ``extra`` string columns), so that
    concatenating it with real ones keeps their dtypes (an untyped empty frame turns every
    column into ``object``, and scipy's tests then fail on the returns)."""
    columns = {c: pd.Series(dtype=t) for c, t in EPISODE_DTYPES.items()}
    columns.update({c: pd.Series(dtype="str") for c in extra})
    return pd.DataFrame(columns)


@dataclass(frozen=True)
class RunSpec:
    """A validated training run: what :func:`train` will do."""

    task: str
    """Gymnasium id of the task (resolved from a study name, paper name or alias)."""
    agent: str
    """Registry name of the agent."""
    steps: int
    """Environment-step budget."""
    seed: int
    """Seed of the environment and the agent."""
    config: Any
    """The agent's frozen config, overrides applied."""
    evaluation: Evaluation | None = None
    """Deterministic evaluation episodes during training (:mod:`fml.experiment.evaluation`)."""

    @property
    def identity(self) -> dict[str, Any]:
        """The run's canonical identity payload (:mod:`fml.experiment.identity`)."""
        return run_identity(self.task, self.agent, self.config, self.steps, self.evaluation)

    @property
    def run_id(self) -> str:
        """``<task>__<agent>__<hash>__s<seed>``, as the results store names the run."""
        return run_id(self.task, self.agent, run_hash(self.identity), self.seed)

    def as_dict(self) -> dict[str, Any]:
        cfg = self.config
        ident = self.identity
        return {
            "task": self.task,
            "agent": self.agent,
            "steps": self.steps,
            "seed": self.seed,
            "config": as_dict(cfg) if hasattr(cfg, "__dataclass_fields__") else cfg,
            "identity": ident,
            "config_hash": run_hash(ident),
            "run_id": self.run_id,
        }


@dataclass
class RunResult:
    """The episode table of a run, with its spec and timings (seconds)."""

    spec: RunSpec
    episodes: pd.DataFrame
    wall_seconds: float
    timings: dict[str, float] = field(default_factory=dict)
    agent: Any = None
    trajectories: list = field(default_factory=list)
    evaluations: pd.DataFrame | None = None
    """With ``spec.evaluation``: one row per evaluation episode (:data:`evaluation.COLUMNS`)."""
    swaps: pd.DataFrame | None = None
    """With ``spec.evaluation.swaps``: one row per condition and episode
    (:data:`evaluation.SWAP_COLUMNS`)."""


def check_steps(steps: Any, key: str = "steps") -> int:
    """A positive integer step budget, or a :class:`ConfigError` naming ``key``."""
    if isinstance(steps, bool) or not isinstance(steps, numbers.Integral):
        raise ConfigError(f"{key} must be a positive integer, got {steps!r}")
    if steps <= 0:
        raise ConfigError(f"{key} must be a positive integer, got {steps!r}")
    return int(steps)


def check_seed(seed: Any, key: str = "seed") -> int:
    """A non-negative integer seed, or a :class:`ConfigError` naming ``key``."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ConfigError(f"{key} must be a non-negative integer, got {seed!r}")
    return int(seed)


def prepare(
    agent: str, task: str, steps: int, seed: int, params: Mapping[str, Any] | None = None,
    evaluate_at: Any = None, evaluate_episodes: Any = 10, evaluate_swaps: Any = (),
    evaluate_swaps_at: Any = (), evaluate_swaps_episodes: Any = 0,
) -> RunSpec:  # fmt: skip
    """Validate everything about a run before any compute; raise naming the bad value.
    ``evaluate_at`` (steps) and ``evaluate_episodes``: evaluations during training;
    ``evaluate_swaps``, ``evaluate_swaps_at`` and ``evaluate_swaps_episodes``: the swapped
    ones beside them
    (:mod:`fml.experiment.evaluation`)."""
    steps = check_steps(steps)
    evaluation = None
    if evaluate_at is not None:
        evaluation = check_evaluation(evaluate_at, evaluate_episodes, steps,
                                      swaps=evaluate_swaps, swaps_at=evaluate_swaps_at,
                                      swaps_episodes=evaluate_swaps_episodes)  # fmt: skip
    seed = check_seed(seed)
    entry = AGENTS.get(agent)
    env_id = check_task(task)
    config = entry.make_config(params)  # bad keys fail before an environment is made
    env = make_env(env_id)
    try:
        check_agent_for(agent, env.action_space)
        config = entry.make_config(params, space_kind(env.action_space))
        if "check" in entry.meta:
            entry.meta["check"](config, env)
    finally:
        env.close()
    if evaluation is not None and evaluation.swaps and not hasattr(config, "planner_config"):
        raise ConfigError(f"evaluate swaps: agent {agent!r} does not plan on a model (only "
                          "forward-model agents, dfm and dfm_plus, can be swapped)")  # fmt: skip
    return RunSpec(task=env_id, agent=agent, steps=steps, seed=seed, config=config,
                   evaluation=evaluation)  # fmt: skip


def agent_rng(seed: int) -> np.random.Generator:
    """The agent's generator for run seed ``seed`` (independent of the environment's stream)."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])


def _payload(recorder: EpisodeRecorder, agent: Any, wall: float) -> bytes:
    hook, agent.pause_point = agent.pause_point, None
    try:
        state = {
            "agent": agent.checkpoint_state(), "recorder": recorder.snapshot(),
            "obs": copy.deepcopy(recorder.last_obs), "wall": wall,
            "global_rng": checkpoint.global_rng_state(),
        }  # fmt: skip
        return checkpoint.dumps(state, recorder)
    finally:
        agent.pause_point = hook


def _header(spec: RunSpec) -> dict[str, Any]:
    return {"run_id": spec.run_id, "identity": spec.identity, "seed": spec.seed,
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}  # fmt: skip


def _checkpointer(spec, policy, recorder, agent, t0: float, wall_before: float):
    return checkpoint.Checkpointer(
        policy, _header(spec),
        capture=lambda obs: _payload(recorder, agent, wall_before + time.perf_counter() - t0),
        step_of=lambda: recorder.steps,
    )  # fmt: skip


def _resume(spec: RunSpec, policy: checkpoint.Checkpointing, recorder: EpisodeRecorder,
            agent: Any) -> tuple[Any, np.ndarray | None, float]:  # fmt: skip
    """The agent to train, the observation to continue from (None: start fresh) and the wall
    seconds already spent, from the newest valid checkpoint in ``policy.folder``."""
    found = checkpoint.latest(policy.folder) if policy.resume else None
    if found is None:
        return agent, None, 0.0
    path, head, payload = found
    diff = checkpoint.differing_keys(head.get("identity", {}), spec.identity)
    if head.get("seed") != spec.seed:
        diff.append("seed")
    if diff:
        raise ConfigError(
            f"cannot resume {path}: it was made with a different config; differing keys: "
            f"{', '.join(diff)} (delete the folder {policy.folder} to start afresh)"
        )
    state = checkpoint.loads(payload, recorder)
    obs = recorder.restore(state["recorder"])
    if obs is None or not np.array_equal(np.asarray(recorder.last_obs), np.asarray(state["obs"])):
        raise checkpoint.CheckpointError(
            f"{path}: replaying the episode in progress did not give the checkpointed "
            "observation (the environment is not deterministic here)"
        )
    resumed = agent.restore_checkpoint(state["agent"])
    checkpoint.set_global_rng_state(state["global_rng"])
    if hasattr(resumed, "rewind_noise"):
        resumed.rewind_noise()
    return resumed, obs, float(state["wall"])


def run(
    spec: RunSpec, progress: bool = False, keep_agent: bool = False,
    callback: Any = None, checkpointing: checkpoint.Checkpointing | None = None,
) -> RunResult:  # fmt: skip
    """Train ``spec.agent`` on ``spec.task`` for exactly ``spec.steps`` steps; record episodes.

    The trained agent is on the result (``result.agent``); with ``keep_agent`` every step's data
    too, as trajectories (``result.trajectories``), for notebooks that look inside.
    ``callback`` goes to the agent's ``learn`` (for SB3 agents an SB3 callback, for the others
    ``callback(agent, step)``).

    ``checkpointing`` (step-wise agents; see :mod:`fml.experiment.checkpoint`): continue from the
    newest checkpoint in its folder if there is one, write checkpoints as it says, delete them
    when the run ends; at its ``stop_at``/``stop_file`` the run checkpoints and raises
    :class:`~fml.experiment.checkpoint.RunInterrupted`. The episodes equal an uninterrupted run's.
    """
    env = make_env(spec.task, seed=spec.seed)
    traj = None
    if keep_agent:
        env = traj = TrajectoryRecorder(env)
    recorder = EpisodeRecorder(
        env, spec.steps, spec.seed, progress=progress, desc=f"{spec.agent} on {spec.task}"
    )
    agent = make_agent(spec.agent, recorder, agent_rng(spec.seed), spec.config)
    evaluator = None
    if spec.evaluation is not None:
        evaluator = Evaluator(spec.evaluation, spec.task, spec.agent, spec.seed)
        evaluator.agent = agent
        recorder.before_step = evaluator.before_step
    t0 = time.perf_counter()
    ck = None
    learn_kw: dict[str, Any] = {}
    wall_before = 0.0
    try:
        if checkpointing is not None and not hasattr(agent, "checkpoint_state"):
            warnings.warn(f"{spec.agent}: this agent cannot checkpoint; running without",
                          stacklevel=2)  # fmt: skip
        if checkpointing is not None and not keep_agent and hasattr(agent, "checkpoint_state"):
            agent, start_obs, wall_before = _resume(spec, checkpointing, recorder, agent)
            if evaluator is not None:
                evaluator.agent = agent
            ck = _checkpointer(spec, checkpointing, recorder, agent, t0, wall_before)
            agent.pause_point = ck
            learn_kw["start_obs"] = start_obs
        agent.learn(total_timesteps=spec.steps - recorder.steps, callback=callback, **learn_kw)
    except BudgetExhausted:
        pass  # agents that overshoot (e.g. rollout-based SB3 ones) stop exactly at the budget
    finally:
        recorder.before_step = None
        recorder.finish()
        env.close()
    if evaluator is not None:
        evaluator.finish(recorder.steps, recorder.evaluations)
    wall = wall_before + time.perf_counter() - t0
    table = pd.DataFrame(recorder.rows, columns=EPISODE_COLUMNS[3:])
    table.insert(0, "seed", spec.seed)
    table.insert(0, "agent", spec.agent)
    table.insert(0, "task", spec.task)
    table = table.astype(
        {"seed": "int64", "episode": "int64", "step": "int64", "length": "int64", "return": float}
    )
    timings = {"env": recorder.env_seconds}
    timings.update(getattr(agent, "timings", dict)())
    if evaluator is not None:
        timings["evaluate"] = evaluator.seconds
        if evaluator.swap_seconds:
            timings["evaluate_swaps"] = evaluator.swap_seconds
    if ck is not None:
        timings["checkpoint"] = ck.write_seconds
        timings["checkpoints"] = float(len(ck.written))
        if wall_before:
            timings["resumed_from_seconds"] = wall_before
        checkpoint.clear(checkpointing.folder)  # type: ignore[union-attr]
    result = RunResult(spec=spec, episodes=table, wall_seconds=wall, timings=timings, agent=agent)
    if evaluator is not None:
        result.evaluations = Evaluator.table(recorder.evaluations)
        if spec.evaluation is not None and spec.evaluation.swaps:
            result.swaps = Evaluator.swap_table(recorder.evaluations)
    if keep_agent:
        assert traj is not None
        result.trajectories = traj.trajectories
    return result


def train(
    agent: str,
    task: str,
    steps: int,
    seed: int,
    params: Mapping[str, Any] | None = None,
    progress: bool = False,
) -> pd.DataFrame:
    """Train agent ``agent`` on ``task`` for ``steps`` environment steps with ``seed``.

    Returns the episode table (:data:`EPISODE_COLUMNS`), one row per episode. ``params`` overrides
    the agent's hyperparameters (unknown keys are an error naming the key).
    """
    return run(prepare(agent, task, steps, seed, params), progress=progress).episodes
