"""Planners judged on their own: whole episodes with a fixed world (true simulator or a model).

:func:`evaluate_planner` plays ``episodes`` full episodes of ``task`` with the DFM agent planning on
the true simulator (``world="simulator"``), so planner quality is measured apart from model quality,
and reports the mean return and milliseconds per decision.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from fml.agents import make_agent
from fml.envs import make_env
from fml.experiment.train import agent_rng, check_seed, check_steps


def evaluate_planner(
    task: str,
    planner: str,
    budget: int,
    episodes: int = 5,
    seed: int = 0,
    params: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Mean return over ``episodes`` episodes of ``planner`` on the true simulator of ``task``.

    ``budget`` is the model steps per decision; ``params`` more planner parameters. Returns a dict:
    task, planner, budget, episodes, mean_return, std_return, returns, ms_per_decision.
    """
    check_steps(budget, "budget")
    check_steps(episodes, "episodes")
    seed = check_seed(seed)
    env = make_env(task, seed=seed)
    agent = make_agent("dfm", env, agent_rng(seed),
                       {"world": "simulator", "planner": planner, "budget": budget, **(params or {})})  # fmt: skip
    returns = []
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        obs = np.asarray(obs, dtype=np.float64).ravel()
        agent.begin_episode(obs)
        total, done = 0.0, False
        while not done:
            action = agent.act(obs)
            nxt, r, term, trunc, _ = env.step(agent.spec.to_env(action))
            nxt = np.asarray(nxt, dtype=np.float64).ravel()
            agent.observe(obs, action, float(r), nxt, bool(term), bool(trunc))
            total += float(r)
            done = term or trunc
            obs = nxt
        returns.append(total)
    env.close()
    ms = 1000.0 * agent.plan_seconds / max(agent.decisions, 1)
    return {
        "task": env.spec.id if env.spec else task, "planner": planner, "budget": budget,
        "episodes": episodes, "mean_return": float(np.mean(returns)),
        "std_return": float(np.std(returns)), "returns": returns, "ms_per_decision": ms,
        "model_steps_per_decision": agent.model_steps / max(agent.decisions, 1),
    }  # fmt: skip
