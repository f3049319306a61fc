"""Experiments: the training protocol, params files, the results store, sweeps."""

from fml.experiment.config import RunRequest, SweepConfig, load_sweep
from fml.experiment.saved import evaluate, evaluate_run, load_run, save_agent
from fml.experiment.store import ResultsStore
from fml.experiment.sweep import SweepReport, execute, sweep
from fml.experiment.train import EPISODE_COLUMNS, RunResult, RunSpec, prepare, run, train

__all__ = [
    "EPISODE_COLUMNS", "ResultsStore", "RunRequest", "RunResult", "RunSpec", "SweepConfig",
    "SweepReport", "evaluate", "evaluate_run", "execute", "load_run", "load_sweep", "prepare",
    "run", "save_agent", "sweep", "train",
]  # fmt: skip
