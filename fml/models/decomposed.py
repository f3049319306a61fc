"""The decomposed forward model (the paper's Section III).

One regressor per state dimension predicts that dimension's change (``target="delta"``, the
paper's *differential* model) or its next value (``"absolute"``, the *component* model); one more
regressor predicts the reward. Every regressor sees the same input: the last ``memory`` states and
the ``memory`` actions taken in them, ``[s(t-m+1) .. s(t), a(t-m+1) .. a(t)]`` (states oldest first,
then actions oldest first; the original used memory 2: ``[s(t-1), s(t), a(t-1), a(t)]``).

Episode starts: a step with fewer than ``memory - 1`` predecessors in its episode repeats the
episode's first state for the missing past states and uses the all-zero action for the missing
past actions (the agent pads its history that way, so training and planning see the same inputs).

Episode ends (``termination``):
- ``"reward_zero"`` (faithful): the reward target of a step that ends an episode (terminated or
  truncated) is 0, and no termination is predicted: rollouts run the whole horizon. This is what
  lets a CartPole planner see falling coming (a +1 stream stops).
- ``"learned"``: the real reward is the target, and a decision-tree classifier on the same inputs
  predicts termination; a predicted terminal state is absorbing, with zero reward after it.
- ``"none"``: the real reward, no termination.

Shapes: see :mod:`fml.types`. ``rollout(history, actions (pop, H, A))`` returns states
``(pop, H, D)``, rewards ``(pop, H)`` and terminated ``(pop, H)``.
"""

from __future__ import annotations

import os
import time
import zlib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from sklearn.tree import DecisionTreeClassifier

from fml.models import trees
from fml.models.cart import GrownTree, SortedInputs, grow_tree
from fml.models.regressors import ENSEMBLE_REGRESSORS, REGRESSORS, make_regressor
from fml.settings import added, implementation, restore_fields
from fml.types import History, Rollout


@dataclass(frozen=True)
class ModelConfig:
    """Hyperparameters of the decomposed forward model."""

    memory: int = 2
    """How many past states (and actions) each regressor sees; the original used 2."""
    target: Literal["delta", "absolute"] = "delta"
    """Predict each dimension's change (the paper's differential model) or its next value."""
    regressor: str = "tree"
    """Registry name of the per-target regressor (see ``fml.models.regressors``)."""
    regressor_params: dict = field(default_factory=dict)
    """Keyword arguments for the regressor's constructor (sklearn defaults when empty)."""
    termination: Literal["reward_zero", "learned", "none"] = "reward_zero"
    """How episode ends are modelled: the original's zero reward, a learned classifier, or not."""
    tree_builder: Literal["strict", "replay", "sklearn"] = implementation("strict")
    """How default decision trees are grown: by fml's builder (:mod:`fml.models.cart`), sharing
    sorted inputs between targets and refits, or by scikit-learn itself. ``strict`` (the
    default): sklearn's trees (structure, thresholds, values, so predictions) bit for bit;
    ``replay``: every node field too (impurity included), slower — the builder's modes of the
    same names (``cart.build_tree``'s ``order``). Other regressors use their own ``fit``. An
    implementation choice: it changes no result and is not part of a run's identity."""
    incremental_refit: bool = implementation(False)
    """Grow each refit's trees from the previous ones where the new rows leave a node's samples
    unchanged (``cart.grow_tree``'s ``previous``): the same trees, bit for bit; 0.7-1.0x the
    speed of a full refit as measured, so off by default (``docs/tree-builder.md``, "Incremental
    refits"). Only with ``tree_builder="strict"``. An implementation choice: it changes no
    result and is not part of a run's identity."""
    ensemble_rollout: Literal["mean", "sample"] = added("mean")
    """How an ensemble regressor's members predict a rollout: ``mean`` (every plan through the
    members' mean, every member walked at every step), or ``sample`` (trajectory sampling:
    each plan through one member from its first step to its last, the members taken in turn
    over the population; one member walked per step: measured 1.7-1.9x a single tree's rollout
    against the mean's 5-6x, ``benchmarks/ensemble_rollout.py``). Ensemble regressors only
    (``extra_trees``, ``forest``)."""
    reward_from: Literal["state", "transition"] = added("state")
    """What the reward regressor sees: ``state``, the same inputs as the state's regressors
    (the states and actions up to the step; the original's), or ``transition``, those and the
    step's change of state (the recorded one when fitting; in a rollout the change the model
    has just predicted for that step). A reward that is a function of the state before and
    after the step (LunarLander's shaping) is then a function of the inputs, not a guess at
    where the step leads (``docs/beyond-the-paper.md``, "LunarLander at 100k")."""
    compiled: bool = implementation(True)
    """Use the compiled (numba) tree path for rollouts when the regressor is a tree model."""
    rollout_threads: int = implementation(1)
    """Threads for the compiled rollout (blocks of plans in parallel; 0: all cores). Results do
    not depend on it; 1 suits sweeps that already run one process per core."""
    fit_threads: int = implementation(0)
    """Threads fitting the per-target regressors in parallel (sklearn releases the GIL); 0: one
    per core, at most one per target. Results do not depend on it."""

    def __setstate__(self, state: dict[str, Any]) -> None:
        restore_fields(self, state)  # a checkpoint of an earlier version: later fields' defaults

    def __post_init__(self) -> None:
        if self.memory < 1:
            raise ValueError(f"memory must be >= 1, got {self.memory}")
        if self.rollout_threads < 0:
            raise ValueError(f"rollout_threads must be >= 0, got {self.rollout_threads}")
        if self.fit_threads < 0:
            raise ValueError(f"fit_threads must be >= 0, got {self.fit_threads}")
        REGRESSORS.get(self.regressor)
        if self.reward_from not in ("state", "transition"):
            raise ValueError(
                f"reward_from must be 'state' or 'transition', got {self.reward_from!r}"
            )
        if self.ensemble_rollout not in ("mean", "sample"):
            raise ValueError(
                f"ensemble_rollout must be 'mean' or 'sample', got {self.ensemble_rollout!r}"
            )
        if self.ensemble_rollout == "sample" and self.regressor not in ENSEMBLE_REGRESSORS:
            raise ValueError(
                f"ensemble_rollout='sample' needs an ensemble regressor "
                f"({', '.join(ENSEMBLE_REGRESSORS)}); regressor is {self.regressor!r}"
            )


class DecomposedForwardModel:
    """A forward model made of one regressor per state dimension plus a reward regressor.

    Data only grows: :meth:`add` appends a transition's feature row and targets to preallocated
    buffers (no re-stacking), :meth:`fit` refits every regressor on all rows so far.
    """

    def __init__(self, obs_dim: int, act_dim: int, config: ModelConfig, rng: np.random.Generator):
        self.obs_dim = int(obs_dim)
        self.act_dim = int(act_dim)
        self.memory = int(config.memory)
        self.config = config
        self.n_features = self.memory * (self.obs_dim + self.act_dim)
        self.learned_termination = config.termination == "learned"
        self.n_targets = self.obs_dim + 1 + (1 if self.learned_termination else 0)
        # one fixed random_state per target, drawn from the run's generator: refits repeat
        self._seeds = rng.integers(0, 2**31 - 1, size=self.n_targets)
        self._cap = 1024
        self._X = np.empty((self._cap, self.n_features))
        self._Y = np.empty((self._cap, self.n_targets))
        self.n = 0
        self._fitted: list[Any] = []  # per target: an estimator, or a cart.GrownTree
        self._estimators: list[Any] | None = None
        self.packed: trees.PackedTrees | None = None
        self.fitted_on = 0
        self._sorted: SortedInputs | None = None  # shared sorted inputs of the exact tree builder
        self.fit_seconds = 0.0
        self.n_fits = 0

    # -- pickling (checkpoints, copies) --------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        """Everything a refit cannot rebuild: the rows (without the buffers' spare capacity),
        seeds, counters, config. The packed trees are always left out (a function of the fitted
        trees); the fitted trees are left out too where every target's is a tree model
        (the exact builder's, or sklearn's trees, forests and extra trees), with a digest of
        each, and so are the builder's sorted inputs: they are a function of the first
        ``fitted_on`` rows and the fixed seeds, and :meth:`__setstate__` grows them again. A
        checkpoint of a 100k-row LunarLander model is then ~15 MB of rows instead of ~80 MB of
        rows, trees and orders; one of the Swimmer's 5 extra trees at 15k rows ~4 MB instead
        of ~100 MB."""
        state = self.__dict__.copy()
        state["packed"] = None
        state["_X"] = self._X[: self.n].copy()
        state["_Y"] = self._Y[: self.n].copy()
        fitted = self._fitted
        if fitted and self._regrowable():
            state["_fitted"] = None
            state["_regrow"] = [trees.digest(f) for f in fitted]
            state["_sorted"] = None
            state["_estimators"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore; grow again the trees :meth:`__getstate__` left out (checked against their
        digests: a difference is an error, never a silently different model), and pack the
        fitted trees in this version's layout (a checkpoint written by an earlier version holds
        its trees, and may hold packed ones in another layout)."""
        regrow = state.pop("_regrow", None)
        self.__dict__.update(state)
        cap = int(self._cap)
        if self._X.shape[0] < cap:  # the rows only: give back the buffers' capacity
            X = np.empty((cap, self.n_features))
            Y = np.empty((cap, self.n_targets))
            X[: self.n] = self._X[: self.n]
            Y[: self.n] = self._Y[: self.n]
            self._X, self._Y = X, Y
        self.packed = None
        if regrow is not None:
            self._regrow_trees(regrow)
        fitted = self._fitted
        if fitted and self.config.compiled and all(trees.is_packable(f) for f in fitted):
            self.packed = trees.pack(fitted)

    def _regrowable(self) -> bool:
        """Whether every fitted regressor is a tree model of the first ``fitted_on`` rows (the
        exact builder's, or an sklearn tree, forest or extra trees, each seeded by its fixed
        ``random_state``), so a refit on those rows grows it again, bit for bit."""
        return len(self._fitted) == self.n_targets and all(
            isinstance(f, GrownTree) or trees.tree_list(f) is not None for f in self._fitted
        )

    def refitted(self, config: ModelConfig) -> DecomposedForwardModel:
        """A model of ``config`` on this one's rows and seeds, fitted on the rows this model's
        trees were last fitted on (:attr:`fitted_on`): what other settings would have made of
        the same data at the same point. This model is left as it is."""
        other = object.__new__(type(self))
        other.__dict__.update(self.__dict__)
        other.__dict__.pop("_scale", None)
        other.config = config
        other._X, other._Y = self._X.copy(), self._Y.copy()
        other._fitted, other._estimators, other.packed, other._sorted = [], None, None, None
        n = other.n
        try:
            other.n = self.fitted_on
            other.fit()
        finally:
            other.n = n
        return other

    def _regrow_trees(self, digests: list[str]) -> None:
        """Grow the trees of the last refit again from its rows (counters left as they were)."""
        n, fits, secs = self.n, self.n_fits, self.fit_seconds
        self._sorted = None
        try:
            self.n = self.fitted_on
            self.fit()
        finally:
            self.n, self.n_fits, self.fit_seconds = n, fits, secs
        got = [trees.digest(f) for f in self._fitted]
        if got != digests:
            bad = [j for j, (a, b) in enumerate(zip(got, digests, strict=True)) if a != b]
            raise RuntimeError(
                f"the trees grown again from a checkpoint's {self.fitted_on} rows differ from the "
                f"checkpointed ones (targets {bad}): this version's builder does not reproduce them"
            )

    # -- data ----------------------------------------------------------------------------------
    def features(self, history: History, action: np.ndarray) -> np.ndarray:
        """Input rows ``(batch, n_features)`` for ``history`` and the ``action (batch, A)`` taken."""
        b = history.obs.shape[0]
        return np.concatenate(
            [
                history.obs.reshape(b, -1),
                history.act.reshape(b, -1),
                np.asarray(action, dtype=np.float64).reshape(b, self.act_dim),
            ],
            axis=1,
        )

    def add(
        self,
        x: np.ndarray,
        obs: np.ndarray,
        next_obs: np.ndarray,
        reward: float,
        terminated: bool,
        ended: bool,
    ) -> None:
        """Append one transition: input row ``x (n_features,)`` from ``obs`` to ``next_obs``.

        ``ended`` is True on the step that ends the episode (terminated or truncated).
        """
        y = np.empty(self.n_targets)
        D = self.obs_dim
        if self.config.target == "delta":
            y[:D] = next_obs - obs
        else:
            y[:D] = next_obs
        zero = ended and self.config.termination == "reward_zero"
        y[D] = 0.0 if zero else reward
        if self.learned_termination:
            y[D + 1] = 1.0 if terminated else 0.0
        self._append_row(x, y)

    def _append_row(self, x: np.ndarray, y: np.ndarray) -> None:
        """Append input row ``x (n_features,)`` with its targets ``y (n_targets,)``."""
        if self.n == self._cap:
            self._cap *= 2
            self._X = np.resize(self._X, (self._cap, self.n_features))
            self._Y = np.resize(self._Y, (self._cap, self.n_targets))
        self._X[self.n] = x
        self._Y[self.n] = y
        self.n += 1

    @property
    def X(self) -> np.ndarray:
        """All input rows so far ``(n, n_features)`` (a view)."""
        return self._X[: self.n]

    @property
    def Y(self) -> np.ndarray:
        """All targets so far ``(n, n_targets)``: state dims, reward, [termination] (a view)."""
        return self._Y[: self.n]

    # -- fitting -------------------------------------------------------------------------------
    @property
    def _order(self) -> str:
        return self.config.tree_builder  # the builder mode: "strict" or "replay"

    @property
    def uses_exact_builder(self) -> bool:
        """Whether default trees are grown by :mod:`fml.models.cart` (same trees as sklearn)."""
        c = self.config
        return c.tree_builder != "sklearn" and c.regressor == "tree" and not c.regressor_params

    @property
    def is_fitted(self) -> bool:
        return bool(self._fitted)

    @property
    def estimators(self) -> list[Any]:
        """The fitted sklearn estimators, one per target (those of the exact builder are made
        from its arrays on first access: the agent itself only needs the packed trees)."""
        if self._estimators is None:
            self._estimators = [f.estimator() if isinstance(f, GrownTree) else f
                                for f in self._fitted]  # fmt: skip
        return self._estimators

    def _make(self, j: int):
        if self.learned_termination and j == self.obs_dim + 1:
            return DecisionTreeClassifier(random_state=int(self._seeds[j]))
        return make_regressor(
            self.config.regressor, self.config.regressor_params, int(self._seeds[j])
        )

    def fit(self) -> None:
        """Refit every regressor from scratch on all data (in ``fit_threads`` threads)."""
        if self.n == 0:
            raise RuntimeError("no data to fit")
        t0 = time.perf_counter()
        X = self.X
        Y = self.Y

        exact = self.uses_exact_builder and bool(np.isfinite(X).all())
        if exact:
            if self._sorted is None:
                self._sorted = SortedInputs()
            self._sorted.update(X)  # merges the rows added since the last fit
        sorted_inputs = self._sorted
        # the previous trees, where this refit only adds rows to theirs (rows never change)
        previous: list[Any] = [None] * self.n_targets
        if (
            exact
            and self.config.incremental_refit
            and sorted_inputs is not None
            and sorted_inputs.kept > 0
            and len(self._fitted) == self.n_targets
        ):
            previous = [f if isinstance(f, GrownTree) and f.n_node_samples[0] <= sorted_inputs.kept
                        else None for f in self._fitted]  # fmt: skip

        def fit_one(j: int):
            y = Y[:, j]
            if self.learned_termination and j == self.obs_dim + 1:
                return self._make(j).fit(X, y.astype(bool))
            if j == self.obs_dim and self.reward_after:
                return self._make(j).fit(self.reward_inputs(X, self.changes(X, Y)), y)
            if exact:
                assert sorted_inputs is not None
                return grow_tree(sorted_inputs, y, int(self._seeds[j]), order=self._order,
                                 previous=previous[j],
                                 reusable=self.config.incremental_refit)  # fmt: skip
            return self._make(j).fit(X, y)

        threads = self.config.fit_threads or min(os.cpu_count() or 1, self.n_targets)
        if threads > 1:
            with ThreadPoolExecutor(threads) as pool:
                self._fitted = list(pool.map(fit_one, range(self.n_targets)))
        else:
            self._fitted = [fit_one(j) for j in range(self.n_targets)]
        self._estimators = None
        self.packed = None
        if self.config.compiled and all(trees.is_packable(f) for f in self._fitted):
            self.packed = trees.pack(self._fitted)
        self.fitted_on = self.n
        self.n_fits += 1
        self.fit_seconds += time.perf_counter() - t0

    @property
    def reward_after(self) -> bool:
        """Whether the reward is predicted from the step's change of state too
        (:attr:`ModelConfig.reward_from`)."""
        return self.config.reward_from == "transition"

    def changes(self, X: np.ndarray, out: np.ndarray) -> np.ndarray:
        """``(batch, obs_dim)``: each row's change of state, from its state targets ``out``
        (recorded or predicted) and, for absolute targets, its current state in ``X``."""
        D, m = self.obs_dim, self.memory
        if self.config.target == "delta":
            return out[:, :D]
        return out[:, :D] - X[:, (m - 1) * D : m * D]

    def reward_inputs(self, X: np.ndarray, change: np.ndarray) -> np.ndarray:
        """The reward regressor's inputs: ``X``, then with ``reward_from="transition"`` the
        step's ``change (batch, obs_dim)`` of state."""
        return np.concatenate([X, change], axis=1) if self.reward_after else X

    # -- prediction ----------------------------------------------------------------------------
    def predict_targets(self, X: np.ndarray) -> np.ndarray:
        """Raw target predictions ``(batch, n_targets)`` for input rows ``X (batch, n_features)``.

        The termination column (when learned) is 1.0 for a predicted terminal step, else 0.0.
        """
        if not self.is_fitted:
            raise RuntimeError("the model is not fitted yet")
        X = np.asarray(X, dtype=np.float64)
        if self.reward_after:  # the states first, then the reward from the change they make
            D = self.obs_dim
            wide = np.concatenate([X, np.zeros((X.shape[0], D))], axis=1)
            out = self._predict_all(wide)
            wide[:, -D:] = self.changes(X, out)
            out[:, D] = self._predict_all(wide)[:, D]
            return out
        return self._predict_all(X)

    def _predict_all(self, X: np.ndarray) -> np.ndarray:
        """Every target at input rows ``X`` (with ``reward_from="transition"`` their reward
        inputs: the state targets read only the first :attr:`n_features` columns)."""
        if self.packed is not None:
            out = trees.predict(self.packed, X)
            if self.learned_termination:
                out[:, -1] = out[:, -1] > 0.5
            return out
        n = self.n_features
        cols = [np.asarray(e.predict(X if j == self.obs_dim and self.reward_after else X[:, :n]),
                           dtype=np.float64) for j, e in enumerate(self.estimators)]  # fmt: skip
        return np.stack(cols, axis=1)

    def rollout(self, history: History, actions: np.ndarray, disagreement: bool = False) -> Rollout:
        """Predict ``actions (pop, H, A)`` forward from ``history`` (batch 1 or pop).

        Returns states ``(pop, H, D)``, rewards ``(pop, H)``, terminated ``(pop, H)``, and with
        ``disagreement`` the members' disagreement ``(pop, H)`` along each rollout (see
        :func:`fml.models.trees.rollout`; scaled by :meth:`disagreement_scale`; zeros for a
        model of single trees). Asking for it changes nothing else.
        """
        actions = np.asarray(actions, dtype=np.float64)
        pop, H, _ = actions.shape
        hist = history.repeat(pop)
        term_target = self.obs_dim + 1 if self.learned_termination else -1
        members = self.plan_members(history, pop)
        if self.packed is not None:
            s, r, t, u = trees.rollout(
                self.packed,
                hist.obs,
                hist.act,
                actions,
                absolute=self.config.target == "absolute",
                reward_target=self.obs_dim,
                term_target=term_target,
                threads=self.config.rollout_threads,
                scale=self.disagreement_scale() if disagreement else None,
                members=members,
                reward_after=self.reward_after,
            )
            return Rollout(s, r, t, u)
        return self._rollout_predict(hist, actions, disagreement, members)

    def plan_members(self, history: History, pop: int) -> np.ndarray | None:
        """With ``ensemble_rollout="sample"``, the member that predicts each of ``pop`` plans
        ``(pop,)``: the members in turn, ``(p + offset) % K``, from an offset that the
        conditioning window decides (a checksum of its bytes), so that a planner's plan at a
        fixed place in its population (an elite, say) meets every member over the steps, while
        the model keeps no state that acting for evaluation could change. ``None`` otherwise."""
        if self.config.ensemble_rollout != "sample":
            return None
        k = max(self.n_members(), 1)
        offset = zlib.crc32(np.ascontiguousarray(history.obs[:1]).tobytes()) % k
        return (np.arange(pop, dtype=np.int64) + offset) % k

    def n_members(self) -> int:
        """The most members any target's regressor has (1 for single trees)."""
        if not self.is_fitted:
            raise RuntimeError("the model is not fitted yet")
        return max(len(trees.tree_list(e) or [e]) for e in self.estimators)

    def reward_scale(self) -> float:
        """The reward target's standard deviation over the rows fitted on (1 where it is
        constant): the unit of :mod:`fml.models.shaped`'s pessimism and optimism."""
        if not self.is_fitted:
            raise RuntimeError("the model is not fitted yet")
        sd = float(self._Y[: self.fitted_on, self.obs_dim].std())
        return sd if sd > 0 else 1.0

    def disagreement_scale(self) -> np.ndarray:
        """``(obs_dim,)``: each state target's standard deviation over the rows fitted on (1
        where it is constant): the unit in which members' disagreement is measured."""
        if not self.is_fitted:
            raise RuntimeError("the model is not fitted yet")
        cached = getattr(self, "_scale", None)
        if cached is not None and cached[0] == self.fitted_on:
            return cached[1]
        sd = self._Y[: self.fitted_on, : self.obs_dim].std(axis=0)
        sd = np.where(sd > 0, sd, 1.0)
        self._scale = (self.fitted_on, sd)
        return sd

    def _members_spread(self, X: np.ndarray) -> np.ndarray:
        """``(batch,)`` the members' disagreement at inputs ``X`` (estimator path): per state
        target the standard deviation of its members' predictions, over its scale, averaged."""
        scale = self.disagreement_scale()
        total = np.zeros(X.shape[0])
        for j in range(self.obs_dim):
            members = trees.tree_list(self.estimators[j])
            if members is None or len(members) < 2:
                continue
            P = np.stack([np.asarray(t.predict(X.astype(np.float32)), np.float64)
                          for t in members])  # fmt: skip
            total += P.std(axis=0) / scale[j]
        return total / self.obs_dim

    def _predict_members(self, X: np.ndarray, members: np.ndarray) -> np.ndarray:
        """:meth:`predict_targets` with row ``i`` predicted by member ``members[i] % K`` of each
        target's ``K`` members alone (trajectory sampling, estimator path)."""
        out = np.empty((X.shape[0], self.n_targets))
        D = self.obs_dim
        order = list(range(self.n_targets))
        if self.reward_after:  # the reward last, from the change the states' members predict
            order = [j for j in order if j != D] + [D]
        for j in order:
            est = self.estimators[j]
            inp = self.reward_inputs(X, self.changes(X, out)) if j == D else X
            x32 = inp.astype(np.float32)
            trees_j = trees.tree_list(est)
            if not trees_j or len(trees_j) < 2:
                out[:, j] = np.asarray(est.predict(inp), dtype=np.float64)
                continue
            for k, tree in enumerate(trees_j):
                rows = members % len(trees_j) == k
                if rows.any():
                    out[rows, j] = np.asarray(tree.predict(x32[rows]), dtype=np.float64)
        if self.learned_termination:
            out[:, -1] = out[:, -1] > 0.5
        return out

    def _rollout_predict(
        self, hist: History, actions: np.ndarray, disagreement: bool = False,
        members: np.ndarray | None = None,
    ) -> Rollout:  # fmt: skip
        """The original's way: one ``predict`` per regressor per horizon step (with
        ``members``, each row by its member: :meth:`_predict_members`)."""
        pop, H, _ = actions.shape
        spread = np.zeros((pop, H)) if disagreement else None
        D, m = self.obs_dim, self.memory
        obs = hist.obs.astype(np.float64).copy()
        act = np.concatenate([hist.act, np.zeros((pop, 1, self.act_dim))], axis=1)
        states = np.empty((pop, H, D))
        rewards = np.empty((pop, H))
        term = np.zeros((pop, H), dtype=bool)
        done = np.zeros(pop, dtype=bool)
        for h in range(H):
            act[:, m - 1] = actions[:, h]
            X = np.concatenate([obs.reshape(pop, -1), act.reshape(pop, -1)], axis=1)
            out = self.predict_targets(X) if members is None else self._predict_members(X, members)
            if spread is not None:
                spread[:, h] = np.where(done, 0.0, self._members_spread(X))
            nxt = out[:, :D] if self.config.target == "absolute" else obs[:, m - 1] + out[:, :D]
            r = out[:, D]
            t = out[:, D + 1] > 0.5 if self.learned_termination else np.zeros(pop, dtype=bool)
            nxt = np.where(done[:, None], obs[:, m - 1], nxt)
            r = np.where(done, 0.0, r)
            t = t | done
            obs = np.concatenate([obs[:, 1:], nxt[:, None]], axis=1)
            act = np.concatenate([act[:, 1:], act[:, -1:]], axis=1)
            states[:, h], rewards[:, h], term[:, h] = nxt, r, t
            done = t
        return Rollout(states, rewards, term, spread)
