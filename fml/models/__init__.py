"""Forward models: the decomposed model, its regressors, compiled tree inference."""

from fml.models.decomposed import DecomposedForwardModel, ModelConfig
from fml.models.regressors import REGRESSORS, make_regressor

MODELS = REGRESSORS
"""The model registry: per-target regressors of the decomposed model, by name."""

__all__ = ["MODELS", "REGRESSORS", "DecomposedForwardModel", "ModelConfig", "make_regressor"]
