"""Experiments: the training protocol, params files, the results store, sweeps."""

from fml.experiment.train import EPISODE_COLUMNS, RunResult, RunSpec, prepare, run, train

__all__ = ["EPISODE_COLUMNS", "RunResult", "RunSpec", "prepare", "run", "train"]
