"""Forward models: the decomposed model, its regressors (``REGRESSORS``, the model registry),
compiled tree inference."""

from fml.models.decomposed import DecomposedForwardModel, ModelConfig
from fml.models.regressors import REGRESSORS, make_regressor

__all__ = ["REGRESSORS", "DecomposedForwardModel", "ModelConfig", "make_regressor"]
