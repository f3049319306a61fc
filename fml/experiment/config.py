"""Params files for sweeps: read with YAML's safe loader, validated before any run starts.

A sweep file::

    tasks: [CartPole-v1, Pendulum-v1]     # study names, paper names or gymnasium ids
    agents:                               # agent -> overrides, or a list of override sets
      random: {}
      dfm: [{horizon: 20}, {horizon: 40}]
    seeds: [0, 1, 2]                      # or per agent: {default: [0, 1, 2], sac: [0]}
    steps: 5000
    # optional:
    name: my-sweep
    store: results/my-sweep               # relative paths are relative to the project root
    n_jobs: 2                             # local processes (default: all cores)
    scheduler: tcp://host:8786            # run on a Dask cluster instead
    skip_incompatible: true               # drop agent/task pairs whose action spaces differ
    checkpoint_every: 10m                 # or a step count; 0: no checkpoints (default 5m)
    evaluate: {at: [5000, 10000], episodes: 10}   # deterministic evaluations during training

Every error names the file and the key, and says what is accepted.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from fml.agents import AGENTS, space_kind
from fml.envs import UnknownTaskError, check_task, make_env
from fml.experiment.checkpoint import parse_every
from fml.experiment.evaluation import Evaluation, check_evaluation
from fml.experiment.identity import run_hash, run_id, run_identity
from fml.paths import PROJECT_ROOT, RESULTS_DIR
from fml.registry import UnknownNameError
from fml.settings import ConfigError, as_dict, unknown_key_error

SWEEP_KEYS = {
    "tasks": "list of task names",
    "agents": "mapping of agent name to overrides (a mapping, or a list of mappings)",
    "seeds": "list of non-negative integers, or a mapping of agent name (or 'default') to one",
    "steps": "positive integer step budget per run",
    "name": "label of the sweep",
    "store": "results folder",
    "n_jobs": "local worker processes (positive integer)",
    "scheduler": "Dask scheduler address, e.g. tcp://host:8786",
    "skip_incompatible": "true/false: skip agent-task pairs whose action spaces differ",
    "checkpoint_every": "steps (e.g. 10000), a wall time (5m, 300s) or 0 for none",
    "evaluate": "mapping {at: [steps...], episodes: N, swaps: [conditions...], swaps_at: [steps...],"
    " swaps_episodes: N}:"
    " deterministic evaluations during training (swaps: fml.experiment.shortfall's, DFM agents)",
}
REQUIRED_KEYS = ("tasks", "agents", "seeds", "steps")


def _planner_space_mismatch(config: Any, kind: str) -> str | None:
    """The name of ``config``'s planner (an agent that plans, e.g. dfm) where that planner
    cannot act in ``kind`` actions (mcts on box, mppi on discrete), else None."""
    from fml.planners import PLANNERS

    name = getattr(config, "planner", None)
    if not isinstance(name, str) or name not in PLANNERS.names():
        return None
    return None if kind in PLANNERS.get(name).meta.get("spaces", ()) else name


@dataclass(frozen=True)
class RunRequest:
    """One run of a sweep, fully resolved and validated."""

    task: str
    """Gymnasium id of the task."""
    agent: str
    """Agent registry name."""
    params: dict
    """The overrides as written (kept for display)."""
    config: dict
    """The agent's full config after overrides (plain dict)."""
    seed: int
    """Run seed."""
    steps: int
    """Step budget."""
    identity: dict = field(default_factory=dict)
    """The run's canonical identity payload (:mod:`fml.experiment.identity`)."""
    evaluation: Evaluation | None = None
    """Evaluations during training (the sweep's ``evaluate``), or None."""

    @property
    def config_hash(self) -> str:
        """Hash of the identity: what decides the run's results, except the seed."""
        return run_hash(self.identity)

    @property
    def run_id(self) -> str:
        """File-name-safe identity: task, agent, hash, seed."""
        return run_id(self.task, self.agent, self.config_hash, self.seed)


@dataclass(frozen=True)
class SweepConfig:
    """A validated sweep."""

    source: str
    """Where it came from (file path or ``<dict>``)."""
    runs: tuple[RunRequest, ...]
    """Every run, in a stable order (task, agent, config, seed)."""
    store: Path
    """Results folder."""
    name: str = "sweep"
    """Label of the sweep."""
    n_jobs: int | None = None
    """Local worker processes (None: all cores)."""
    scheduler: str | None = None
    """Dask scheduler address, or None for local processes."""
    skipped: tuple[str, ...] = field(default_factory=tuple)
    """Agent/task pairs left out because their action spaces differ."""
    checkpoint_every: str | None = None
    """How often runs checkpoint, as written (``train --checkpoint-every``'s forms); None: the
    default (every five minutes). Not part of any run's identity."""


def _err(where: str, key: str, msg: str) -> ConfigError:
    return ConfigError(f"{where}: {key}: {msg}")


def _seed_list(where: str, key: str, seeds: Any) -> list[int]:
    if (
        not isinstance(seeds, list)
        or not seeds
        or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)
    ):
        raise _err(where, key, f"expected a list of non-negative integers, got {seeds!r}")
    if len(set(seeds)) != len(seeds):
        raise _err(where, key, f"repeated seeds in {seeds!r}")
    return list(seeds)


def _seeds(where: str, seeds: Any) -> dict[str, list[int]]:
    """``seeds`` as ``{"default": [...], agent: [...]}`` (a plain list is everyone's)."""
    if not isinstance(seeds, Mapping):
        return {"default": _seed_list(where, "seeds", seeds)}
    out = {str(k): _seed_list(where, f"seeds.{k}", v) for k, v in seeds.items()}
    if "default" not in out:
        raise _err(where, "seeds", "a mapping of seeds needs a 'default' list")
    return out


def load_sweep(source: str | Path | Mapping[str, Any], **overrides: Any) -> SweepConfig:
    """Read and validate a sweep from a YAML file or a mapping; ``overrides`` win over the file."""
    if isinstance(source, Mapping):
        where, data = "<dict>", dict(source)
    else:
        where = str(source)
        path = Path(source)
        if not path.is_absolute() and not path.exists() and (PROJECT_ROOT / path).exists():
            path = PROJECT_ROOT / path  # a project path (params/sweeps/...) from any folder
        try:
            data = yaml.safe_load(path.read_text())
        except OSError as exc:
            raise ConfigError(f"{where}: cannot read: {exc}") from exc
        except yaml.YAMLError as exc:
            raise ConfigError(f"{where}: not valid YAML: {exc}") from exc
        if not isinstance(data, dict):
            raise ConfigError(f"{where}: a sweep file must be a mapping of keys, got {data!r}")
    data.update({k: v for k, v in overrides.items() if v is not None})
    for key in data:
        if key not in SWEEP_KEYS:
            raise unknown_key_error(key, list(SWEEP_KEYS), where)
    for key in REQUIRED_KEYS:
        if key not in data:
            raise _err(where, key, f"missing; expected {SWEEP_KEYS[key]}")

    tasks = data["tasks"]
    if not isinstance(tasks, list) or not tasks or not all(isinstance(t, str) for t in tasks):
        raise _err(where, "tasks", f"expected {SWEEP_KEYS['tasks']}, got {tasks!r}")
    task_ids = []
    for t in tasks:
        try:
            task_ids.append(check_task(t))
        except UnknownTaskError as exc:
            raise _err(where, "tasks", str(exc)) from None

    seeds_by_agent = _seeds(where, data["seeds"])
    steps = data["steps"]
    if isinstance(steps, bool) or not isinstance(steps, int) or steps <= 0:
        raise _err(where, "steps", f"expected {SWEEP_KEYS['steps']}, got {steps!r}")

    n_jobs = data.get("n_jobs")
    if n_jobs is not None and (
        isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs < 1
    ):
        raise _err(where, "n_jobs", f"expected {SWEEP_KEYS['n_jobs']}, got {n_jobs!r}")
    scheduler = data.get("scheduler")
    if scheduler is not None and not isinstance(scheduler, str):
        raise _err(where, "scheduler", f"expected {SWEEP_KEYS['scheduler']}, got {scheduler!r}")
    every = data.get("checkpoint_every")
    if every is not None:
        every = str(every)
        try:
            parse_every(every, key=f"{where}: checkpoint_every")
        except ConfigError as exc:
            raise ConfigError(str(exc)) from None
    evaluation = None
    if data.get("evaluate") is not None:
        ev = data["evaluate"]
        if not isinstance(ev, Mapping):
            raise _err(where, "evaluate", f"expected {SWEEP_KEYS['evaluate']}, got {ev!r}")
        keys = ["at", "episodes", "swaps", "swaps_at", "swaps_episodes"]
        extra = set(ev) - set(keys)
        if extra:
            raise unknown_key_error(sorted(extra)[0], keys, f"{where}: evaluate")
        try:
            evaluation = check_evaluation(ev.get("at"), ev.get("episodes", 10), steps,
                                          swaps=ev.get("swaps", ()),
                                          swaps_at=ev.get("swaps_at", ()),
                                          swaps_episodes=ev.get("swaps_episodes", 0))  # fmt: skip
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    skip = data.get("skip_incompatible", True)
    if not isinstance(skip, bool):
        raise _err(where, "skip_incompatible", f"expected true or false, got {skip!r}")

    agents = data["agents"]
    if not isinstance(agents, Mapping) or not agents:
        raise _err(where, "agents", f"expected {SWEEP_KEYS['agents']}, got {agents!r}")
    kinds = {}
    for t in task_ids:
        env = make_env(t)
        kinds[t] = space_kind(env.action_space)
        env.close()

    for name in seeds_by_agent:
        if name != "default" and name not in agents:
            raise _err(
                where, f"seeds.{name}", f"not an agent of this sweep; agents: {list(agents)}"
            )
    runs: list[RunRequest] = []
    skipped: list[str] = []
    for name, variants in agents.items():
        key = f"agents.{name}"
        try:
            entry = AGENTS.get(name)
        except UnknownNameError as exc:
            raise _err(where, "agents", str(exc)) from None
        if variants is None:
            variants = [{}]
        elif isinstance(variants, Mapping):
            variants = [variants]
        if not isinstance(variants, list) or not all(isinstance(v, Mapping) for v in variants):
            raise _err(where, key, f"expected a mapping or a list of mappings, got {variants!r}")
        for params in variants:
            try:
                entry.make_config(dict(params))  # bad keys: one error, before any task
            except ConfigError as exc:
                raise _err(where, key, str(exc)) from None
            for t in task_ids:
                if kinds[t] not in entry.meta.get("spaces", ()):
                    if not skip:
                        raise _err(where, key, f"agent {name!r} cannot act in {t} ({kinds[t]})")
                    skipped.append(f"{name} on {t} ({kinds[t]} actions)")
                    continue
                try:
                    task_config = entry.make_config(dict(params), kinds[t])  # a preset by actions
                except ConfigError as exc:
                    raise _err(where, key, f"{t}: {exc}") from None
                planner = _planner_space_mismatch(task_config, kinds[t])
                if planner:
                    if not skip:
                        raise _err(
                            where, key, f"planner {planner!r} cannot act in {t} ({kinds[t]})"
                        )
                    skipped.append(f"{name} with planner {planner} on {t} ({kinds[t]} actions)")
                    continue
                if evaluation is not None and evaluation.swaps and not hasattr(
                        task_config, "planner_config"):  # fmt: skip
                    raise _err(where, "evaluate.swaps", f"agent {name!r} does not plan on a "
                               "model: only forward-model agents (dfm, dfm_plus) can be swapped")  # fmt: skip
                ident = run_identity(t, name, task_config, steps, evaluation)
                for s in seeds_by_agent.get(name, seeds_by_agent["default"]):
                    runs.append(RunRequest(t, name, dict(params), as_dict(task_config), s, steps,
                                           ident, evaluation))  # fmt: skip
    store = Path(data.get("store") or RESULTS_DIR)
    if not store.is_absolute():
        store = PROJECT_ROOT / store
    return SweepConfig(
        source=where,
        runs=tuple(runs),
        store=store,
        name=str(data.get("name", Path(where).stem if where != "<dict>" else "sweep")),
        n_jobs=n_jobs,
        scheduler=scheduler,
        skipped=tuple(dict.fromkeys(skipped)),
        checkpoint_every=every,
    )
