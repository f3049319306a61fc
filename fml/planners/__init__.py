"""Planners over forward models, behind one interface (:class:`fml.types.Planner`).

Every planner is registered here, in one place: ``rhea`` (the paper's), ``random_shooting``,
``cem`` (iCEM), ``mppi`` (box actions), ``mcts`` (discrete actions). Each counts its model steps
(:func:`model_steps_per_decision` says how many from a config) and accepts a ``budget``.
``PLANNERS.get(name).factory(spec, config)`` builds one.
"""

from fml.planners.base import PLANNERS, discounted_scores, evaluate, model_steps_per_decision
from fml.planners.cem import CEM, CEMConfig
from fml.planners.mcts import MCTS, MCTSConfig
from fml.planners.mppi import MPPI, MPPIConfig
from fml.planners.random_shooting import RandomShooting, RandomShootingConfig
from fml.planners.rhea import RHEA, RHEAConfig

PLANNERS.register("rhea", RHEA, RHEAConfig,
                  "rolling horizon evolution; defaults are the original study's (1 generation, "
                  "no elitism)", spaces=("discrete", "box"))  # fmt: skip
PLANNERS.register("random_shooting", RandomShooting, RandomShootingConfig,
                  "best of uniformly random plans", spaces=("discrete", "box"))  # fmt: skip
PLANNERS.register("cem", CEM, CEMConfig,
                  "cross-entropy method over plans with iCEM refinements (coloured noise, kept "
                  "elites, shift)", spaces=("discrete", "box"))  # fmt: skip
PLANNERS.register("mppi", MPPI, MPPIConfig,
                  "model predictive path integral control (box actions)", spaces=("box",))  # fmt: skip
PLANNERS.register("mcts", MCTS, MCTSConfig,
                  "open-loop UCT over action sequences (discrete actions); depth grows with the "
                  "budget", spaces=("discrete",))  # fmt: skip

__all__ = [
    "CEM", "MCTS", "MPPI", "PLANNERS", "RHEA", "CEMConfig", "MCTSConfig", "MPPIConfig",
    "RHEAConfig", "RandomShooting", "RandomShootingConfig", "discounted_scores", "evaluate",
    "model_steps_per_decision",
]  # fmt: skip
