"""A run cut off after a given step (as a crash would), leaving its checkpoints behind."""

from __future__ import annotations

from pathlib import Path

import pytest

from fml.experiment.checkpoint import Checkpointing
from fml.experiment.train import RunSpec, run


class _Stop(Exception):
    pass


def interrupted(spec: RunSpec, folder: Path, every: int, at: int) -> None:
    """Run ``spec`` checkpointing every ``every`` steps into ``folder`` and stop it at ``at``."""

    def stop(agent, step):
        if step == at:
            raise _Stop

    with pytest.raises(_Stop):
        run(spec, checkpointing=Checkpointing(folder, every_steps=every), callback=stop)
