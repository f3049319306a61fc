"""Planners over forward models, behind one interface (:class:`fml.types.Planner`).

Registry names: ``rhea`` (the paper's), ``random_shooting``, ``cem`` (iCEM), ``mppi`` (box
actions), ``mcts`` (discrete actions). Each counts its model steps and accepts a ``budget``.
"""

# isort: off
from fml.planners import rhea, random_shooting, cem, mppi, mcts  # registration order

# isort: on
from fml.planners.base import PLANNERS, discounted_scores, evaluate
from fml.planners.cem import CEM, CEMConfig
from fml.planners.mcts import MCTS, MCTSConfig
from fml.planners.mppi import MPPI, MPPIConfig
from fml.planners.random_shooting import RandomShooting, RandomShootingConfig
from fml.planners.rhea import RHEA, RHEAConfig

__all__ = [
    "CEM", "MCTS", "MPPI", "PLANNERS", "RHEA", "CEMConfig", "MCTSConfig", "MPPIConfig",
    "RHEAConfig", "RandomShooting", "RandomShootingConfig", "cem", "discounted_scores",
    "evaluate", "mcts", "mppi", "random_shooting", "rhea",
]  # fmt: skip
