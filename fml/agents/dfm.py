"""The forward model learning agent (DFM): a decomposed forward model plus a planner.

Faithful to the original study by default: a decomposed *differential* model of fully grown
decision trees over ``[s(t-1), s(t), a(t-1), a(t)]``, refit from scratch on all data every 100 steps
and at every episode end, and a single-generation RHEA (horizon 40, 100 candidates, mutation 0.7,
discount 0.9). The agent acts uniformly at random until the model's first fit, then plans every
step and takes the first action of the chosen plan.

Parameters are flat (``--set horizon=20 --set memory=3``): each key goes to the agent
(:class:`DFMConfig`), the model (:class:`~fml.models.ModelConfig`) or the chosen planner's config,
whichever has it; a key none of them has is an error naming it.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import gymnasium as gym
import numpy as np

from fml.agents.base import StepAgent
from fml.models import DecomposedForwardModel, ModelConfig
from fml.models.regressors import ENSEMBLE_REGRESSORS
from fml.models.shaped import ShapedModel, Shaping
from fml.models.simulator import SimulatorModel
from fml.models.value import FittedValue, ValueConfig
from fml.planners import PLANNERS
from fml.settings import ConfigError, added, apply_overrides, restore_fields, unknown_key_error
from fml.types import History, Plan


@dataclass(frozen=True)
class DFMConfig:
    """Hyperparameters of the DFM agent (defaults: the original study's)."""

    planner: str = "rhea"
    """Registry name of the planner."""
    world: Literal["learned", "simulator"] = "learned"
    """Plan on the learned model, or on the true simulator (to judge planners apart from models;
    classic-control and MuJoCo tasks only)."""
    refit: Literal["fixed", "growing"] = "fixed"
    """Refit schedule: every ``refit_interval`` steps, or an interval growing with the data
    (``max(refit_interval, refit_growth * rows)``; the same as ``fixed`` until the rows reach
    ``refit_interval / refit_growth``, and from there on episode ends no longer refit). A refit
    costs the same whatever the rows since the last (the trees are regrown on all rows), so
    the growing schedule cuts a long run's fitting by the refits it skips."""
    refit_interval: int = 100
    """Steps between refits (the minimum interval for ``refit="growing"``)."""
    refit_growth: float = 0.1
    """For ``refit="growing"``: refit once the new rows reach this fraction of all rows."""
    refit_on_episode_end: bool = True
    """Also refit at every episode end (the original did); with ``refit="growing"`` only while
    the interval has not grown."""
    pessimism: float = added(0.0)
    """Subtract this times the model's disagreement (in units of the reward's standard deviation
    over the data) from each predicted reward (beyond the paper; needs an ensemble regressor, ``extra_trees`` or ``forest``: :mod:`fml.models.shaped`).
    0: the paper's pure predicted reward."""
    optimism: float = added(0.0)
    """While training, add this times the disagreement (in the reward's standard deviations) to
    each predicted reward (exploration),
    decaying with the data (``optimism_halflife``); never when acting for evaluation. Ensemble
    regressors only."""
    optimism_halflife: int = added(10_000)
    """Rows of data at which the exploration bonus has fallen to half: ``optimism / (1 + n /
    optimism_halflife)``."""
    max_disagreement: float = added(float("inf"))
    """Adaptive horizon: a plan's predicted rewards stop counting once its summed disagreement
    exceeds this (inf: the whole horizon). Ensemble regressors only."""
    value: Literal["none", "fitted"] = added("none")
    """A learned value at each plan's horizon end: ``fitted`` (fitted value iteration with extra
    trees on the agent's transitions, :mod:`fml.models.value`, at the planner's discount), or
    ``none`` (the paper: predicted rewards only)."""
    value_interval: int = added(2000)
    """Steps between value refits (one fitted-value iteration each)."""
    value_members: int = added(20)
    """Extra trees in the value's ensemble."""
    value_iterations: int = added(1)
    """Fitted-value iterations at each value refit (each bootstraps from the one before, so the
    value's targets reach ``value_iterations`` more steps ahead per refit)."""
    model: ModelConfig = field(default_factory=ModelConfig)
    """The forward model's hyperparameters (set its fields by name, e.g. ``memory=3``)."""
    planner_config: Any = None
    """The planner's hyperparameters (set its fields by name, e.g. ``horizon=20``)."""

    def __setstate__(self, state: dict[str, Any]) -> None:
        restore_fields(self, state)  # a checkpoint of an earlier version: later fields' defaults

    def __post_init__(self) -> None:
        if self.refit_interval < 1:
            raise ValueError(f"refit_interval must be >= 1, got {self.refit_interval}")
        if self.refit_growth < 0:
            raise ValueError(f"refit_growth must be >= 0, got {self.refit_growth}")
        if self.value not in ("none", "fitted"):
            raise ValueError(f"value must be 'none' or 'fitted', got {self.value!r}")
        for key in ("value_interval", "value_members", "value_iterations"):
            if getattr(self, key) < 1:
                raise ValueError(f"{key} must be >= 1, got {getattr(self, key)}")
        if self.optimism_halflife < 1:
            raise ValueError(f"optimism_halflife must be >= 1, got {self.optimism_halflife}")
        for key in ("pessimism", "optimism", "max_disagreement"):
            if not getattr(self, key) >= 0:
                raise ValueError(f"{key} must be >= 0, got {getattr(self, key)}")
        shaping = self.shaping(training=True)
        if shaping.active and self.model.regressor not in ENSEMBLE_REGRESSORS:
            used = [k for k in ("pessimism", "optimism", "max_disagreement")
                    if getattr(self, k) != getattr(DFMConfig, k)]  # fmt: skip
            raise ValueError(
                f"{used[0]} needs an ensemble regressor ({', '.join(ENSEMBLE_REGRESSORS)}) to "
                f"measure disagreement; regressor is {self.model.regressor!r}"
            )
        entry = PLANNERS.get(self.planner)
        if self.planner_config is None:
            object.__setattr__(self, "planner_config", entry.config_cls())
        elif not isinstance(self.planner_config, entry.config_cls):
            raise ValueError(
                f"planner_config is a {type(self.planner_config).__name__}, "
                f"planner {self.planner!r} needs {entry.config_cls.__name__}"
            )

    def shaping(self, training: bool) -> Shaping:
        """How disagreement shapes the rewards planned on (the bonus only ``training``)."""
        return Shaping(self.pessimism, self.optimism if training else 0.0, self.max_disagreement)


_AGENT_KEYS = [
    f.name for f in dataclasses.fields(DFMConfig) if f.name not in ("model", "planner_config")
]
_MODEL_KEYS = [f.name for f in dataclasses.fields(ModelConfig)]


def configure(params: Mapping[str, Any], space: str | None = None, name: str = "dfm") -> DFMConfig:
    """Split flat ``params`` between the agent, its model and its planner; build the config
    (``space``, the task's action-space kind, is not needed: the faithful agent is one for all;
    ``name``: the agent named in errors)."""
    params = dict(params)
    planner = params.pop("planner", "rhea")
    entry = PLANNERS.get(planner)
    planner_keys = [f.name for f in dataclasses.fields(entry.config_cls)]
    agent_p, model_p, planner_p = {}, {}, {}
    for key, value in params.items():
        if key in _AGENT_KEYS:
            agent_p[key] = value
        elif key in _MODEL_KEYS:
            model_p[key] = value
        elif key in planner_keys:
            planner_p[key] = value
        else:
            raise unknown_key_error(key, _AGENT_KEYS + _MODEL_KEYS + planner_keys, name)
    try:
        model = apply_overrides(ModelConfig(), model_p, where=f"{name} (model)")
        planner_config = apply_overrides(entry.config_cls(), planner_p, where=f"{name} ({planner})")
        return apply_overrides(
            DFMConfig(planner=planner, model=model, planner_config=planner_config),
            agent_p,
            where=name,
        )
    except ValueError as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(f"{name}: {exc}") from exc


DFM_PLUS_VERSIONS: dict[int, dict[str, dict[str, Any]]] = {
    1: {
        "box": {
            "planner": "cem",
            "iterations": 2,
            "population": 50,
            "regressor": "extra_trees",
            "regressor_params": {"n_estimators": 5},
        },
        "discrete": {"value": "fitted", "value_interval": 250},
    },
    2: {
        "box": {
            "planner": "cem",
            "iterations": 2,
            "population": 50,
            "regressor": "extra_trees",
            "regressor_params": {"n_estimators": 5},
        },
        "discrete": {
            "regressor": "extra_trees",
            "regressor_params": {"n_estimators": 5},
            "pessimism": 1.0,
        },
    },
    3: {
        "box": {
            "planner": "cem",
            "iterations": 2,
            "population": 50,
            "regressor": "extra_trees",
            "regressor_params": {"n_estimators": 5},
            "discount": 0.99,
        },
        "discrete": {
            "regressor": "extra_trees",
            "regressor_params": {"n_estimators": 5},
            "pessimism": 1.0,
        },
    },
}
"""Every version of the ``dfm_plus`` preset, oldest first: flat DFM parameters over the faithful
defaults, by the task's kind of actions (one rule for any task, nothing per task). A version is
never edited once runs of it are stored; a re-chosen preset is a new version, and a sweep that
made runs of an older one pins it (``preset: 1``), so that its stored runs keep their
identities (a run's identity is its resolved config: ``preset`` itself is not in it).

Version 1: on box actions iCEM (2 iterations of 50 plans) on 5 extra trees per dimension, for
the one-generation RHEA on one tree; on discrete actions a fitted value at the horizon's end
(single trees, refit every 250 steps). docs/beyond-the-paper.md ("The dfm_plus preset") says
how it was chosen, on tuning seeds 100-102 of ``params/sweeps/beyond-tuning.yaml`` and probes,
and what it reached on seeds 0-4 (``params/sweeps/beyond-goals.yaml``).

Version 2 (2026-12-20): the discrete half re-chosen on all three discrete tasks (CartPole, the
Acrobot, LunarLander; tuning seeds 100-102, evaluations at 5k, 10k and 20k) by the rule of
docs/beyond-the-paper.md ("Re-choosing the preset on all its tasks"): 5 extra trees per
dimension, plans scored with pessimism 1 (minus the members' disagreement), no value. The box
half is version 1's (its re-choice waits for the Swimmer's runs).

Version 3 (2026-12-21): the box half re-chosen on both box tasks (the Pendulum, the Swimmer;
tuning seeds 100-102, evaluations at 5k, 10k and 20k) by the same rule: version 1's box half
with the planner's discount 0.99 for 0.9 (``params/sweeps/beyond-box-discount.yaml``). The
discrete half is version 2's, so the discrete runs of either version are the same runs."""

DFM_PLUS_VERSION = max(DFM_PLUS_VERSIONS)
"""The version ``dfm_plus`` is unless a run names another (``--set preset=N``)."""

DFM_PLUS: dict[str, dict[str, Any]] = DFM_PLUS_VERSIONS[DFM_PLUS_VERSION]
"""The ``dfm_plus`` preset (its newest version, :data:`DFM_PLUS_VERSIONS`). Parameters given
with it win (``--set value=none``)."""


def configure_plus(params: Mapping[str, Any], space: str | None = None) -> DFMConfig:
    """:func:`configure` on the ``dfm_plus`` preset for ``space`` overridden by ``params``;
    ``params["preset"]`` picks a version of :data:`DFM_PLUS_VERSIONS` (default the newest).
    With no ``space`` (validating params before a task is known) each half is checked and the
    discrete one returned."""
    params = dict(params)
    version = params.pop("preset", DFM_PLUS_VERSION)
    if isinstance(version, bool) or version not in DFM_PLUS_VERSIONS:
        raise ConfigError(f"dfm_plus: preset must be one of the versions "
                          f"{sorted(DFM_PLUS_VERSIONS)}, got {version!r}")  # fmt: skip
    halves = DFM_PLUS_VERSIONS[version]
    if space is None:
        configure({**halves["box"], **params}, name="dfm_plus")
    return configure({**halves[space or "discrete"], **params}, name="dfm_plus")


class ForwardModelAgent(StepAgent):
    """Learns a decomposed forward model while acting, and plans every step with it.

    After each decision, ``last_plan`` holds the planner's :class:`~fml.types.Plan` (chosen
    actions, its predicted trajectory, the final population and scores) and ``last_history`` the
    :class:`~fml.types.History` it planned from.
    """

    def __init__(self, env: gym.Env, rng: np.random.Generator, config: DFMConfig | None = None):
        super().__init__(env, rng)
        self.config = config or DFMConfig()
        m = self.config.model.memory
        self.model = DecomposedForwardModel(self.obs_dim, self.spec.act_dim, self.config.model, rng)
        self.world: Any = self.model
        if self.config.world == "simulator":
            self.world = SimulatorModel(env.spec.id if env.spec else "")
        self.eval_world: Any = self.world  # what policy() plans on (no exploration bonus)
        c = self.config
        self.value: FittedValue | None = None
        if c.value == "fitted":
            discount = float(c.planner_config.discount)
            vc = ValueConfig(discount, c.value_members, iterations_per_fit=c.value_iterations)
            self.value = FittedValue(self.obs_dim, vc, int(rng.integers(0, 2**31 - 1)))
        if (c.shaping(training=True).active or self.value is not None) and c.world == "learned":
            d = float(c.planner_config.discount)
            unit = self.model.reward_scale
            self.world = ShapedModel(self.model, c.shaping(True), self._bonus_scale, self.value, d,
                                     unit)  # fmt: skip
            self.eval_world = ShapedModel(self.model, c.shaping(False), None, self.value, d, unit)
        self._since_value = 0
        self.planner = PLANNERS.get(self.config.planner).factory(
            self.spec, self.config.planner_config
        )
        self.memory = self.history_length = m
        self._window = History.start(np.zeros(self.obs_dim), m, self.spec.act_dim)
        self._since_fit = 0
        self.last_plan: Plan | None = None
        self.last_history: History | None = None
        self.plan_seconds = 0.0
        self.decisions = 0
        self.model_steps = 0

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore a pickled agent (a checkpoint). An agent pickled by an earlier version lacks
        the attributes of options added since (all off in it): they take their off values."""
        state.setdefault("value", None)
        state.setdefault("_since_value", 0)
        state.setdefault("eval_world", state.get("world"))
        self.__dict__.update(state)

    # -- history -------------------------------------------------------------------------------
    def begin_episode(self, obs: np.ndarray) -> None:
        self._window = History.start(obs, self.memory, self.spec.act_dim)
        self.planner.reset()

    def history(self) -> History:
        """The current conditioning window, batch 1."""
        return self._window

    # -- acting ----------------------------------------------------------------------------------
    def act(self, obs: np.ndarray) -> np.ndarray:
        if not self.world.is_fitted:
            return self.spec.sample(self.rng, ())
        t0 = time.perf_counter()
        hist = self.history()
        plan = self.planner.plan(self.world, hist, self.rng)
        self.plan_seconds += time.perf_counter() - t0
        self.decisions += 1
        self.model_steps += plan.model_steps
        self.last_plan, self.last_history = plan, hist
        return np.asarray(plan.actions[0], dtype=np.float64)

    def _bonus_scale(self) -> float:
        """The exploration bonus's decay with the data: ``1 / (1 + n / optimism_halflife)``."""
        return 1.0 / (1.0 + self.model.n / self.config.optimism_halflife)

    def new_extra(self):
        """A fresh planner of this agent's kind (its own warm start) for one environment."""
        return PLANNERS.get(self.config.planner).factory(self.spec, self.config.planner_config)

    def policy(self, obs, window, extra, rng, deterministic) -> np.ndarray:
        """Plan from ``window`` with this environment's planner and the acting generator; the
        model is read, never changed (random actions before its first fit)."""
        if not self.eval_world.is_fitted:
            return self.spec.sample(rng, ())
        return np.asarray(extra.plan(self.eval_world, window, rng).actions[0], dtype=np.float64)

    def observe(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        ended = terminated or truncated
        w = self._window
        if self.config.world == "learned":
            x = np.concatenate([w.obs[0].ravel(), w.act[0].ravel(), action])
            self.model.add(x, obs, next_obs, reward, terminated, ended)
            self._since_fit += 1
        self._window = w.slide(action[None], next_obs[None])
        if self._refit_due(ended):
            self.model.fit()
            self._since_fit = 0
        if self.value is not None:
            self.value.add(obs, reward, next_obs, terminated)
            self._since_value += 1
            if self._since_value >= self.config.value_interval:
                self.value.fit()
                self._since_value = 0

    def _refit_due(self, ended: bool) -> bool:
        c = self.config
        if self._since_fit == 0:
            return False
        interval = c.refit_interval
        if c.refit == "growing":
            interval = max(interval, int(c.refit_growth * self.model.n))
        if ended and c.refit_on_episode_end and interval == c.refit_interval:
            return True
        return self._since_fit >= interval

    def timings(self) -> dict[str, float]:
        out = {
            "plan": self.plan_seconds,
            "fit": self.model.fit_seconds,
            "fits": float(self.model.n_fits),
            "decisions": float(self.decisions),
        }
        if isinstance(self.world, ShapedModel):  # the mean horizon used by the plans scored
            h = self.world.horizons
            out["horizon_used"] = h["sum"] / max(h["n"], 1)
        if self.value is not None:
            out["value_fit"] = self.value.fit_seconds
        return out


def check_for_env(config: DFMConfig, env: gym.Env) -> None:
    """Raise before any compute if the planner or the world cannot serve ``env``."""
    from fml.agents import space_kind
    from fml.models.simulator import SETTERS

    kind = space_kind(env.action_space)
    entry = PLANNERS.get(config.planner)
    if kind not in entry.meta.get("spaces", ()):
        raise ConfigError(
            f"dfm: planner={config.planner!r} supports {list(entry.meta['spaces'])} actions, "
            f"not {kind}; planners for {kind} actions: "
            f"{[e.name for e in PLANNERS if kind in e.meta.get('spaces', ())]}"
        )
    task = env.spec.id if env.spec else "?"
    if config.world == "simulator" and task not in SETTERS:
        raise ConfigError(
            f"dfm: world='simulator' cannot set the state of {task!r}; supported: {sorted(SETTERS)}"
        )
