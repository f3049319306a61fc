"""A run's identity: what decides its results, hashed into the name it is stored under.

A stored run is reused instead of recomputed when its identity matches. The identity is a
canonical payload of exactly what changes results:

- ``task`` (gymnasium id), ``agent`` (registry name), ``steps`` (the budget);
- ``config``: the agent's config by :func:`fml.settings.identity` — every field by name and
  value, nested configs (DFM's model and planner) recursively, except *implementation* fields
  (tree builders, compiled kernels, thread counts: :func:`fml.settings.implementation`), which
  change how a result is computed but not the result, and except fields *added* after runs were
  stored (:func:`fml.settings.added`) while they are at their default;
- for agents whose hyperparameters are read per task at run time (``ppo``, ``sac``, from their
  tables in ``fml/data/agents/``), the resolved hyperparameters for that task (the registry
  entry's ``identity`` hook), so that editing those tables never reuses stale runs;
- for the torch agents (registry entries with ``torch=True``: dqn, sarsa, naf, ppo, sac),
  ``numerics``: the CPU pin's numeric level (:data:`fml.NUMERICS`), because their results depend
  on which code path MKL takes (``docs/reproducibility.md``);
- ``evaluation``, only for a run that evaluates its agent during training
  (:mod:`fml.experiment.evaluation`): the steps and the episodes per evaluation.

The seed is not in the hash; the run id is ``<task>__<agent>__<hash>__s<seed>``. Package versions
and the git commit are recorded beside each run (provenance), not in its identity: the
golden-episode tests (``tests/test_golden.py``) are what catch a change that alters results.
"""

from __future__ import annotations

from typing import Any

from fml.settings import digest, identity


def run_identity(
    task: str, agent: str, config: Any, steps: int, evaluation: Any = None
) -> dict[str, Any]:
    """The canonical payload of a run (without its seed); ``evaluation``: its
    :class:`~fml.experiment.evaluation.Evaluation`, if any."""
    import fml
    from fml.agents import AGENTS

    entry = AGENTS.get(agent)
    hook = entry.meta.get("identity")
    cfg = hook(config, task) if hook is not None else identity(config)
    payload = {"task": task, "agent": agent, "steps": int(steps), "config": cfg}
    if entry.meta.get("torch"):
        payload["numerics"] = fml.NUMERICS
    if evaluation is not None:
        payload["evaluation"] = evaluation.payload()
    return payload


def run_hash(payload: dict[str, Any]) -> str:
    """16 hex digits of the payload's SHA-256."""
    return digest(payload)


def run_id(task: str, agent: str, config_hash: str, seed: int) -> str:
    """File-name-safe identity: task, agent, hash, seed."""
    return f"{task.replace('/', '-')}__{agent}__{config_hash}__s{seed}"
