"""Planners over forward models, behind one interface (:class:`fml.types.Planner`)."""

from fml.planners.base import PLANNERS, discounted_scores, evaluate
from fml.planners.rhea import RHEA, RHEAConfig

__all__ = ["PLANNERS", "RHEA", "RHEAConfig", "discounted_scores", "evaluate"]
