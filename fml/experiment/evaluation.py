"""Evaluation returns during training: deterministic episodes of the agent as it stands after N
training steps, without learning, beside the training-return metric of Table II.

A run with an :class:`Evaluation` plays, after exactly ``N`` training steps for each ``N`` in
``at`` (every transition up to ``N`` learned from, none after), ``episodes`` deterministic
episodes of a fresh copy of its task through the agent's ``predict``
(:func:`fml.experiment.saved.evaluate`). They
happen at the top of the environment step ``N + 1`` (or at the end of the run, for ``N`` equal to
the budget): for a DFM agent after its refit on transition ``N``, for stable-baselines3's after
the gradient steps that follow it. ``predict`` draws from generators of its own and leaves the
agent as it was, so the training episodes are those of the same run without evaluation
(tested for every agent). The evaluation environment's first reset is seeded with ``run seed +
SEED_OFFSET`` at every ``N``, so that the evaluations of one run share their start states.

An evaluation plan is part of a run's identity (a run with evaluations is another result than
one without; none leaves the identity as it was).

``swaps`` (forward-model agents): at each of ``swaps_at`` (default: every point) the same
evaluation episodes are also played by the agent with one part swapped
(:mod:`fml.experiment.shortfall`: the true simulator for the learned model, 4x the plans, no
value), so a long run says *why* its evaluation return is what it is without being trained
again. They are read only: the run's training and its own evaluations are unchanged. Their rows
carry a ``condition`` (:data:`SWAP_COLUMNS`; the store keeps them as the run's ``swaps``).
"""

from __future__ import annotations

import numbers
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import pandas as pd

from fml.settings import ConfigError

SEED_OFFSET = 1_000_000
"""Evaluation environments are seeded with the run's seed plus this (never a training seed)."""

COLUMNS = ["task", "agent", "seed", "step", "episode", "return", "length"]
"""Columns of an evaluation table: one row per evaluation episode."""
SWAP_COLUMNS = ["task", "agent", "seed", "step", "condition", "episode", "return", "length"]
"""Columns of a swaps table (``Evaluation.swaps``): one row per condition and episode."""


@dataclass(frozen=True)
class Evaluation:
    """When and how a run evaluates its agent."""

    at: tuple[int, ...]
    """Training steps after which to evaluate (sorted, distinct, each within the budget)."""
    episodes: int = 10
    """Deterministic episodes per evaluation."""
    swaps: tuple[str, ...] = ()
    """Conditions of :mod:`fml.experiment.shortfall` also evaluated (forward-model agents)."""
    swaps_at: tuple[int, ...] = ()
    """The points where the swaps are evaluated (a subset of ``at``; empty: every point)."""
    swaps_episodes: int = 0
    """Episodes per swap: the first this many of the evaluation's own (0: all ``episodes``);
    fewer keeps costly swaps (four times the plans) affordable on long episodes."""

    def payload(self) -> dict[str, Any]:
        """What enters the run's identity (the swaps only where there are some)."""
        out: dict[str, Any] = {"at": list(self.at), "episodes": self.episodes}
        if self.swaps:
            out["swaps"] = list(self.swaps)
            out["swaps_at"] = list(self.swaps_at or self.at)
            if self.swaps_episodes:
                out["swaps_episodes"] = self.swaps_episodes
        return out

    @property
    def episodes_per_swap(self) -> int:
        """Episodes each swap plays (the first of the evaluation's own)."""
        return self.swaps_episodes or self.episodes

    def swaps_due(self, step: int) -> bool:
        """Whether the swaps are evaluated at ``step``."""
        return bool(self.swaps) and step in (self.swaps_at or self.at)


def check_evaluation(
    at: Any, episodes: Any, steps: int, key: str = "evaluate", swaps: Any = (),
    swaps_at: Any = (), swaps_episodes: Any = 0,
) -> Evaluation:  # fmt: skip
    """A validated :class:`Evaluation`, or a :class:`ConfigError` naming ``key``."""

    def is_int(v: Any) -> bool:
        return isinstance(v, numbers.Integral) and not isinstance(v, bool)

    if isinstance(at, int | str) or not isinstance(at, Iterable):
        raise ConfigError(f"{key}.at must be a list of step counts, got {at!r}")
    points = list(at)
    if not points or not all(is_int(n) and 0 < n <= steps for n in points):
        raise ConfigError(
            f"{key}.at must be a list of step counts in 1..{steps} (the budget), got {points!r}"
        )
    if sorted(set(points)) != points:
        raise ConfigError(f"{key}.at must be increasing without repeats, got {points!r}")
    if not is_int(episodes) or episodes < 1:
        raise ConfigError(f"{key}.episodes must be a positive integer, got {episodes!r}")
    from fml.experiment.shortfall import check_conditions

    swaps = check_conditions(swaps, f"{key}.swaps", swaps_only=True)
    if isinstance(swaps_at, int | str) or not isinstance(swaps_at, Iterable):
        raise ConfigError(f"{key}.swaps_at must be a list of the points in {key}.at, got "
                          f"{swaps_at!r}")  # fmt: skip
    swaps_at = list(swaps_at)
    if any(n not in points for n in swaps_at) or (swaps_at and not swaps):
        raise ConfigError(f"{key}.swaps_at must list points of {key}.at {points} (and needs "
                          f"{key}.swaps), got {swaps_at!r}")  # fmt: skip
    if not is_int(swaps_episodes) or not 0 <= swaps_episodes <= episodes or (
            swaps_episodes and not swaps):  # fmt: skip
        raise ConfigError(f"{key}.swaps_episodes must be an integer in 0..{key}.episodes "
                          f"({episodes}; 0: all) and needs {key}.swaps, got {swaps_episodes!r}")  # fmt: skip
    return Evaluation(tuple(int(n) for n in points), int(episodes), swaps,
                      tuple(int(n) for n in sorted(set(swaps_at))), int(swaps_episodes))  # fmt: skip


class Evaluator:
    """Plays a run's evaluations when its step count reaches each point (the recorder calls
    :meth:`before_step` at the top of every step, the run calls :meth:`finish` at its end).
    ``rows`` is kept by the run's recorder, so that checkpoints carry the evaluations so far."""

    def __init__(self, plan: Evaluation, task: str, agent_name: str, seed: int):
        self.plan = plan
        self.task = task
        self.agent_name = agent_name
        self.seed = seed
        self.agent: Any = None
        """The agent to evaluate (set by the run; replaced when it resumes from a checkpoint)."""
        self.seconds = 0.0
        """Wall seconds spent evaluating (in this process), the swaps included."""
        self.swap_seconds = 0.0
        """Of which on the swaps."""

    def _evaluate(self, step: int, rows: list[dict[str, Any]]) -> None:
        from fml.experiment.saved import evaluate

        t0 = time.perf_counter()
        table = evaluate(self.agent, self.task, self.plan.episodes, self.seed + SEED_OFFSET)
        self.seconds += time.perf_counter() - t0
        for r in table.to_dict("records"):
            rows.append({"task": self.task, "agent": self.agent_name, "seed": self.seed,
                         "step": step, **r})  # fmt: skip
        if self.plan.swaps_due(step):
            from fml.experiment.shortfall import shortfall

            t0 = time.perf_counter()
            swapped = shortfall(self.agent, self.task, self.plan.episodes_per_swap,
                                self.seed + SEED_OFFSET, self.plan.swaps)  # fmt: skip
            self.swap_seconds += time.perf_counter() - t0
            self.seconds += time.perf_counter() - t0
            for r in swapped.to_dict("records"):
                rows.append({"task": self.task, "agent": self.agent_name, "seed": self.seed,
                             "step": step, **r})  # fmt: skip

    def due(self, steps: int, rows: list[dict[str, Any]]) -> bool:
        done = {r["step"] for r in rows if "condition" not in r}
        return steps in self.plan.at and steps not in done

    def before_step(self, steps: int, rows: list[dict[str, Any]]) -> None:
        """At the top of training step ``steps + 1``: evaluate if ``steps`` is a point."""
        if self.due(steps, rows):
            self._evaluate(steps, rows)

    def finish(self, steps: int, rows: list[dict[str, Any]]) -> None:
        """At the end of the run (``steps`` done): the evaluation at the budget, if asked."""
        self.before_step(steps, rows)

    @staticmethod
    def table(rows: list[dict[str, Any]]) -> pd.DataFrame:
        """The run's own evaluation episodes (:data:`COLUMNS`)."""
        df = pd.DataFrame([r for r in rows if "condition" not in r], columns=COLUMNS)
        return df.astype({"seed": "int64", "step": "int64", "episode": "int64",
                          "length": "int64", "return": float})  # fmt: skip

    @staticmethod
    def swap_table(rows: list[dict[str, Any]]) -> pd.DataFrame:
        """The swaps' episodes (:data:`SWAP_COLUMNS`)."""
        df = pd.DataFrame([r for r in rows if "condition" in r], columns=SWAP_COLUMNS)
        return df.astype({"seed": "int64", "step": "int64", "episode": "int64",
                          "length": "int64", "return": float})  # fmt: skip
