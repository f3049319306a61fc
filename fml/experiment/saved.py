"""Saved agents: keep a trained agent in its run folder, load it back, evaluate it.

``python -m fml train ... --save`` writes ``<out>/agent/`` beside ``run.json``; what goes in
depends on the agent, in each case the smallest faithful form:

- ``dfm``: its data (``data.npz``: input rows, targets, how many rows the trees were last fitted
  on) and its tree seeds; loading rebuilds the trees from that data, identical to the trained ones
  (the tree builder is exact and the seeds are fixed);
- ``dqn``, ``ppo``, ``sac``: stable-baselines3's own ``model.zip``;
- ``sarsa``, ``naf``: the state dicts of the agent's torch networks and optimiser (``torch.pt``);
- ``cem``: the search distribution and the best parameters seen (``cem.npz``);
- ``random``: nothing.

:func:`load_run` rebuilds the agent from ``run.json`` (its task, agent, config, seed) and the
saved files; :func:`evaluate` runs deterministic episodes through the agent's SB3-style
``predict`` without learning.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

FORMAT = 1


def _torch_state(agent: Any) -> dict[str, Any]:
    import torch

    return {
        k: v.state_dict()
        for k, v in vars(agent).items()
        if isinstance(v, torch.nn.Module | torch.optim.Optimizer)
    }


def save_agent(agent: Any, folder: str | Path) -> Path:
    """Write ``agent``'s saved form into ``folder`` (created); returns the folder."""
    from fml.agents.base import StepAgent
    from fml.agents.cem import CEMAgent
    from fml.agents.dfm import ForwardModelAgent
    from fml.agents.sb3 import _SB3Agent

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    kind = "none"
    if isinstance(agent, ForwardModelAgent):
        m = agent.model
        np.savez_compressed(folder / "data.npz", X=m.X, Y=m.Y, fitted_on=m.fitted_on,
                            seeds=m._seeds)  # fmt: skip
        kind = "dfm-data"
    elif isinstance(agent, _SB3Agent):
        agent.model.save(folder / "model.zip")
        kind = "sb3-zip"
    elif isinstance(agent, CEMAgent):
        best = agent.best_seen
        np.savez_compressed(folder / "cem.npz", mean=agent.mean, std=agent.std,
                            has_best=best is not None,
                            best_return=best[0] if best else np.nan,
                            best_theta=best[1] if best else np.zeros(0))  # fmt: skip
        kind = "cem-npz"
    elif isinstance(agent, StepAgent) and "torch" in vars(agent):
        import torch

        torch.save(_torch_state(agent), folder / "torch.pt")
        kind = "torch-state-dicts"
    (folder / "agent.json").write_text(json.dumps({"format": FORMAT, "kind": kind}) + "\n")
    return folder


def restore_agent(agent: Any, folder: str | Path) -> Any:
    """Load the saved form in ``folder`` into ``agent``, freshly built with the run's config and
    seed (:func:`load_run` does both); returns the agent."""
    folder = Path(folder)
    info = json.loads((folder / "agent.json").read_text())
    kind = info["kind"]
    if kind == "dfm-data":
        data = np.load(folder / "data.npz")
        m = agent.model
        if not np.array_equal(m._seeds, data["seeds"]):
            raise ValueError(f"{folder}: tree seeds differ from the run's (another seed?)")
        X, Y, k = data["X"], data["Y"], int(data["fitted_on"])
        for i in range(len(X)):
            if i == k:
                m.fit()  # the trees as last fitted during training
            m._append_row(X[i], Y[i])
        if k == len(X) and k > 0:
            m.fit()
    elif kind == "sb3-zip":
        agent.model.set_parameters(str(folder / "model.zip"), exact_match=True, device="cpu")
    elif kind == "cem-npz":
        data = np.load(folder / "cem.npz")
        agent.mean, agent.std = data["mean"], data["std"]
        agent.best_seen = ((float(data["best_return"]), data["best_theta"])
                           if bool(data["has_best"]) else None)  # fmt: skip
    elif kind == "torch-state-dicts":
        import torch

        for name, state in torch.load(folder / "torch.pt", weights_only=True).items():
            getattr(agent, name).load_state_dict(state)
    elif kind != "none":
        raise ValueError(f"{folder}: unknown saved agent kind {kind!r}")
    return agent


def load_run(run_dir: str | Path, env: Any = None) -> tuple[Any, dict[str, Any]]:
    """The trained agent of ``train --save --out RUN_DIR`` and its ``run.json``; ``env`` (default:
    a fresh environment of the run's task) is the one the agent is bound to."""
    from fml.agents import make_agent
    from fml.envs import make_env
    from fml.experiment.train import agent_rng, prepare

    run_dir = Path(run_dir)
    if not (run_dir / "agent" / "agent.json").exists():
        raise FileNotFoundError(
            f"{run_dir}: no saved agent (agent/agent.json); train it with --save --out {run_dir}"
        )
    meta = json.loads((run_dir / "run.json").read_text())
    spec = prepare(meta["agent"], meta["task"], meta["steps"], meta["seed"], meta.get("params"))
    env = make_env(spec.task, seed=spec.seed) if env is None else env
    agent = make_agent(spec.agent, env, agent_rng(spec.seed), spec.config)
    return restore_agent(agent, run_dir / "agent"), meta


def load_checkpoint(
    path: str | Path, params: dict[str, Any] | None = None
) -> tuple[Any, dict[str, Any]]:
    """The agent of a training run's checkpoint, as it was at the checkpoint's step, and
    ``{run_id, task, agent, seed, step}``. ``path``: a checkpoint file
    (``<store>/.checkpoints/<run_id>/checkpoint-*.pkl``) or a carried one (``.pkl.xz``,
    :mod:`fml.experiment.carry`). ``params``: the run's agent parameters (as its sweep gives
    them); the run they make must be the checkpoint's (a :class:`ConfigError` naming both run
    ids otherwise, before the agent is rebuilt). The agent is bound to a fresh environment of
    the run's task; its trees are grown again from its rows, as on resuming."""
    from fml.agents import make_agent
    from fml.envs import make_env
    from fml.experiment import checkpoint
    from fml.experiment.train import agent_rng, prepare
    from fml.settings import ConfigError

    head, payload = checkpoint.read(Path(path))
    ident = head.get("identity", {})
    try:
        task, agent_name, steps = ident["task"], ident["agent"], int(ident["steps"])
    except (KeyError, TypeError, ValueError):
        raise ConfigError(f"{path}: not a training run's checkpoint (no run identity)") from None
    ev = ident.get("evaluation") or {}  # a run's evaluations are part of its identity
    spec = prepare(agent_name, task, steps, int(head["seed"]), params,
                   evaluate_at=ev.get("at"), evaluate_episodes=ev.get("episodes", 10),
                   evaluate_swaps=ev.get("swaps", ()), evaluate_swaps_at=ev.get("swaps_at", ()),
                   evaluate_swaps_episodes=ev.get("swaps_episodes", 0))  # fmt: skip
    if spec.run_id != head["run_id"]:
        raise ConfigError(f"{path}: the parameters {dict(params or {})} make run {spec.run_id}, "
                          f"the checkpoint is of run {head['run_id']} (give the parameters "
                          "its sweep file gives it)")  # fmt: skip
    env = make_env(spec.task, seed=spec.seed)
    fresh = make_agent(spec.agent, env, agent_rng(spec.seed), spec.config)
    state = checkpoint.loads(payload, env)
    agent = fresh.restore_checkpoint(state["agent"])
    info = {"run_id": spec.run_id, "task": spec.task, "agent": spec.agent, "seed": spec.seed,
            "step": int(head["step"])}  # fmt: skip
    return agent, info


def evaluate(agent: Any, task: str, episodes: int, seed: int = 0, env: Any = None) -> pd.DataFrame:
    """``episodes`` deterministic episodes of ``agent`` on ``task`` (a fresh environment, or
    ``env``, e.g. wrapped to record the episodes; the first reset seeded with ``seed``),
    acting through ``predict`` without learning. Returns one row per episode: ``episode,
    return, length``."""
    from fml.envs import make_env
    from fml.experiment.train import check_seed, check_steps

    check_steps(episodes, "episodes")
    seed = check_seed(seed)
    env = make_env(task, seed=seed) if env is None else env
    state = agent.acting_state(1, seed=seed) if hasattr(agent, "acting_state") else None
    rows = []
    try:
        for ep in range(episodes):
            obs, _ = env.reset(seed=seed if ep == 0 else None)
            start, ret, length, done = True, 0.0, 0, False
            while not done:
                action, state = agent.predict(obs, state, np.array([start]), deterministic=True)
                obs, reward, terminated, truncated, _ = env.step(action)
                ret, length, start = ret + float(reward), length + 1, False
                done = bool(terminated or truncated)
            rows.append({"episode": ep, "return": ret, "length": length})
    finally:
        env.close()
    return pd.DataFrame(rows, columns=["episode", "return", "length"])


def evaluate_run(run_dir: str | Path, episodes: int = 10, seed: int = 0) -> pd.DataFrame:
    """Load ``run_dir``'s saved agent and :func:`evaluate` it on its task (one call)."""
    agent, meta = load_run(run_dir)
    return evaluate(agent, meta["task"], episodes, seed)
