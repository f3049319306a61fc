"""The regressor registry: scikit-learn estimators a decomposed model can use per target.

Each factory takes ``(params, random_state)`` and returns an unfitted estimator. ``params`` are
passed to the estimator's constructor (so any of its keyword arguments can be set from params
files), ``random_state`` is drawn from the run seed, which makes tree tie-breaking repeatable.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from sklearn.compose import TransformedTargetRegressor
from sklearn.ensemble import ExtraTreesRegressor, RandomForestRegressor
from sklearn.linear_model import Ridge
from sklearn.neighbors import KNeighborsRegressor
from sklearn.neural_network import MLPRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.tree import DecisionTreeRegressor

from fml.registry import Registry
from fml.settings import ConfigError


@dataclass(frozen=True)
class NoConfig:
    """Regressors take their estimator's own keyword arguments (``regressor_params``)."""


REGRESSORS: Registry = Registry("regressor")
"""Regressors by name; ``factory(params, random_state) -> estimator``."""


def _with_seed(
    cls,
    defaults: Mapping[str, Any] | None = None,
    scaled: bool = False,
    scaled_target: bool = False,
):
    accepted = set(inspect.signature(cls).parameters)

    def factory(params: Mapping[str, Any], random_state: int):
        kwargs = dict(defaults or {})
        kwargs.update(params or {})
        unknown = sorted(set(kwargs) - accepted)
        if unknown:
            raise ConfigError(
                f"regressor_params: {cls.__name__} has no parameter {unknown[0]!r}; "
                f"accepted: {', '.join(sorted(accepted))}"
            )
        if "random_state" in accepted and "random_state" not in kwargs:
            kwargs["random_state"] = random_state
        est = cls(**kwargs)
        if scaled:
            est = make_pipeline(StandardScaler(), est)
        if scaled_target:  # state changes are tiny (~1e-3): fit them standardised
            est = TransformedTargetRegressor(regressor=est, transformer=StandardScaler())
        return est

    factory.estimator_class = cls  # type: ignore[attr-defined]
    return factory


REGRESSORS.register(
    "tree",
    _with_seed(DecisionTreeRegressor),
    NoConfig,
    "sklearn DecisionTreeRegressor, defaults (fully grown): the paper's model",
)
REGRESSORS.register(
    "forest",
    _with_seed(RandomForestRegressor, {"n_estimators": 20}),
    NoConfig,
    "sklearn RandomForestRegressor (20 trees unless set)",
)
REGRESSORS.register(
    "extra_trees",
    _with_seed(ExtraTreesRegressor, {"n_estimators": 20}),
    NoConfig,
    "sklearn ExtraTreesRegressor (20 trees unless set)",
)
REGRESSORS.register(
    "knn",
    _with_seed(KNeighborsRegressor, {"n_neighbors": 5}, scaled=True),
    NoConfig,
    "k-nearest neighbours on standardised inputs",
)
REGRESSORS.register(
    "ridge", _with_seed(Ridge, scaled=True), NoConfig, "ridge regression on standardised inputs"
)
REGRESSORS.register(
    "mlp",
    _with_seed(
        MLPRegressor,
        {"hidden_layer_sizes": (64, 64), "max_iter": 100, "early_stopping": True},
        scaled=True,
        scaled_target=True,
    ),
    NoConfig,
    "sklearn MLPRegressor 64-64 (early stopping) on standardised inputs and targets",
)


ENSEMBLE_REGRESSORS = ("extra_trees", "forest")
"""Regressors made of several members (trees) whose disagreement a rollout can measure."""


def make_regressor(name: str, params: Mapping[str, Any] | None, random_state: int):
    """An unfitted estimator of registered regressor ``name``."""
    return REGRESSORS.get(name).factory(dict(params or {}), int(random_state))
