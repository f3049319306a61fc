"""A learned value of states, for the end of a planning horizon: fitted value iteration with
extra trees on the agent's own transitions (tree-based batch RL, Ernst, Geurts & Wehenkel 2005,
in the project's own model family).

Each refit makes one iteration: targets ``r + discount * V(s')`` (``r`` alone where the episode
terminated; a time-limit truncation is bootstrapped), ``V`` the previous fit (0 at first), and
fits an :class:`~sklearn.ensemble.ExtraTreesRegressor` of states to them. Refit every few
thousand steps, the iterations accumulate with the data: ``V`` approaches the discounted return
of the agent's recent behaviour. Batched: :meth:`FittedValue.predict` takes states
``(batch, obs_dim)``.

Each fit is packed for the compiled tree kernels (:mod:`fml.models.trees`), which predict what
sklearn's ``predict`` does bit for bit but without its per-call overhead (a planner asks for the
value of each plan's end state at every decision: ~3 ms a call through sklearn for 100 states).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from sklearn.ensemble import ExtraTreesRegressor

from fml.models import trees


@dataclass(frozen=True)
class ValueConfig:
    """Hyperparameters of :class:`FittedValue`."""

    discount: float = 0.9
    """Discount of the value's returns (the planner's, so that plan and value add up)."""
    members: int = 20
    """Extra trees in the value's ensemble."""
    min_samples_leaf: int = 5
    """Smallest leaf (smooths the value)."""
    iterations_per_fit: int = 1
    """Fitted-value iterations each :meth:`FittedValue.fit` makes, one after another on the same
    transitions (each one's targets from the previous one's fit)."""

    def __post_init__(self) -> None:
        if not 0 <= self.discount < 1:
            raise ValueError(f"value discount must be in [0, 1), got {self.discount}")
        if self.members < 1 or self.min_samples_leaf < 1 or self.iterations_per_fit < 1:
            raise ValueError("value members, min_samples_leaf and iterations_per_fit must be >= 1")


class FittedValue:
    """``V(s)`` by fitted value iteration (module docstring) on transitions added one by one."""

    def __init__(self, obs_dim: int, config: ValueConfig, seed: int):
        self.config = config
        self.seed = int(seed)
        self._S = np.empty((1024, obs_dim))
        self._S2 = np.empty((1024, obs_dim))
        self._r = np.empty(1024)
        self._end = np.empty(1024, dtype=bool)
        self.n = 0
        self.model: ExtraTreesRegressor | None = None
        self._packed: trees.PackedTrees | None = None
        self.iterations = 0
        self.fit_seconds = 0.0
        self._fit_rows = 0  # the transitions and targets of the last iteration's fit
        self._target: np.ndarray | None = None

    # -- pickling (checkpoints, copies) --------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        """The transitions (without the buffers' spare capacity), counters and the last
        iteration's targets; not its extra trees nor their packed copy, which are a function of
        those targets, the first ``_fit_rows`` states and the iteration's seed: kept as a digest,
        and :meth:`__setstate__` grows them again (20 trees on 100k states are ~100 MB; their
        targets 0.8 MB). A value pickled before the targets were kept holds its trees."""
        state = self.__dict__.copy()
        n = self.n
        for key in ("_S", "_S2", "_r", "_end"):
            state[key] = state[key][:n].copy()
        if self.model is not None and getattr(self, "_target", None) is not None:
            state["model"] = None
            state["_packed"] = None
            state["_regrow"] = trees.digest(self.model)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore; grow the last fit's trees again, checked against their digest (a difference
        is an error, never a silently different value)."""
        regrow = state.pop("_regrow", None)
        state.setdefault("_fit_rows", 0)
        state.setdefault("_target", None)
        self.__dict__.update(state)
        cap = 1024
        while cap < self.n:
            cap *= 2
        if self._r.size < cap:  # give back the buffers' capacity: appending goes on as before
            self._S, self._S2 = np.resize(self._S, (cap, self._S.shape[1])), np.resize(
                self._S2, (cap, self._S2.shape[1]))  # fmt: skip
            self._r, self._end = np.resize(self._r, cap), np.resize(self._end, cap)
        if regrow is not None:
            assert self._target is not None  # pickled only with its targets
            self._grow(self._target, self.iterations - 1)
            if trees.digest(self.model) != regrow:
                raise RuntimeError(
                    f"the value's trees grown again from a checkpoint's {self._fit_rows} "
                    "transitions differ from the checkpointed ones: this version does not "
                    "reproduce them"
                )

    @property
    def is_fitted(self) -> bool:
        return self.model is not None

    def add(self, obs: np.ndarray, reward: float, next_obs: np.ndarray, terminated: bool) -> None:
        """One transition (``terminated``: no value after it; a truncation is not an end)."""
        if self.n == self._r.size:
            grow = self._r.size * 2
            self._S = np.resize(self._S, (grow, self._S.shape[1]))
            self._S2 = np.resize(self._S2, (grow, self._S2.shape[1]))
            self._r = np.resize(self._r, grow)
            self._end = np.resize(self._end, grow)
        i = self.n
        self._S[i], self._S2[i], self._r[i], self._end[i] = obs, next_obs, reward, terminated
        self.n += 1

    def fit(self) -> None:
        """``config.iterations_per_fit`` fitted-value iterations on all transitions so far."""
        if self.n == 0:
            raise RuntimeError("no transitions to fit the value on")
        t0 = time.perf_counter()
        n = self.n
        S2, r, end = self._S2[:n], self._r[:n], self._end[:n]
        c = self.config
        for _ in range(c.iterations_per_fit):
            target = r.copy()
            if self.model is not None:
                target += c.discount * np.where(end, 0.0, self.predict(S2))
            self._fit_rows = n
            self._grow(target, self.iterations)
            self.iterations += 1
        self.fit_seconds += time.perf_counter() - t0

    def _grow(self, target: np.ndarray, iteration: int) -> None:
        """Fit iteration ``iteration``'s extra trees on the first ``_fit_rows`` states."""
        c = self.config
        model = ExtraTreesRegressor(n_estimators=c.members, min_samples_leaf=c.min_samples_leaf,
                                    random_state=self.seed + iteration)  # fmt: skip
        self.model = model.fit(self._S[: self._fit_rows], target)
        self._packed = trees.pack([self.model])
        self._target = target

    def predict(self, states: np.ndarray) -> np.ndarray:
        """``V`` at ``states (batch, obs_dim)``: ``(batch,)``; 0 before the first fit."""
        states = np.asarray(states, dtype=np.float64)
        if self.model is None:
            return np.zeros(states.shape[0])
        packed = getattr(self, "_packed", None)
        if packed is None:  # an agent saved before the value was packed
            packed = self._packed = trees.pack([self.model])
        return trees.predict(packed, states)[:, 0]
