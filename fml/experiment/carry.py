"""Carry unfinished runs from one machine to the next: their newest checkpoints, compressed, in git.

A paper-scale DFM run on LunarLander or Swimmer takes longer than a working session, and a
session's machine may not be the next one's: checkpoints under ``<store>/.checkpoints/`` (ignored
by git) would be lost with it. :func:`save` copies each unfinished run's newest valid checkpoint
to ``<store>/carry/<run_id>/checkpoint-<step>.pkl.xz`` (tracked: commit it with the finished runs),
and drops the carried copies of runs that have since finished; :func:`restore` puts a carried
checkpoint back where the sweep looks for it, unless a newer one is there already. The file is
the checkpoint itself, byte for byte, xz-compressed; its header's size and digest are checked on
both sides. ``python -m fml carry save|restore STORE``; ``tools/paper_sweep.sh`` restores before
a sweep starts.

A DFM checkpoint holds its rows, not its trees (:meth:`DecomposedForwardModel.__getstate__`): a
100k-row LunarLander run carries ~15 MB before compression.
"""

from __future__ import annotations

import lzma
import os
from pathlib import Path

from fml.experiment.checkpoint import (
    PREFIX,
    CheckpointError,
    checkpoint_step,
    latest,
    latest_step,
    read,
)

CARRY = "carry"
"""The store's sub-folder of carried checkpoints (tracked by git, unlike ``.checkpoints``)."""
SUFFIX = ".pkl.xz"


def _finished(store: Path, run_id: str) -> bool:
    return (store / f"{run_id}.parquet").exists()


def _carried(folder: Path) -> list[Path]:
    """A run's carried checkpoints, oldest first."""
    return sorted(folder.glob(f"{PREFIX}*{SUFFIX}")) if folder.exists() else []


def _step(path: Path) -> int:
    return checkpoint_step(Path(path.name[: -len(SUFFIX)] + ".pkl"))


def _atomic_write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".tmp-{os.getpid()}-{path.name}")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _drop(folder: Path, keep: Path | None = None) -> None:
    for p in _carried(folder):
        if p != keep:
            p.unlink()
    if folder.exists() and not any(folder.iterdir()):
        folder.rmdir()


MAX_CARRY_BYTES = 100_000_000
"""The largest checkpoint :func:`save` carries (its size on disk, before compression). A DFM
checkpoint holds rows, ~15 MB at 100k steps; those of agents with large memories (SAC's replay
buffer, ~150 MB; CEM's episode-parameter memory, hundreds of MB) stay local: git is no place for
them, and such a run on another machine starts again from its last carried step or from zero."""


def save(store: Path, max_bytes: int = MAX_CARRY_BYTES) -> list[str]:
    """Carry each unfinished run's newest valid checkpoint up to ``max_bytes`` (larger ones are
    left local, with a line saying so); drop finished runs' carried ones.

    Returns one line per run touched (what was carried, left or dropped, and the size)."""
    store = Path(store)
    lines: list[str] = []
    carry = store / CARRY
    for folder in sorted(carry.iterdir()) if carry.exists() else []:
        if folder.is_dir() and _finished(store, folder.name):
            _drop(folder)
            lines.append(f"{folder.name}: finished, carried checkpoint dropped")
    root = store / ".checkpoints"
    for folder in sorted(root.iterdir()) if root.exists() else []:
        run_id = folder.name
        if not folder.is_dir() or _finished(store, run_id):
            continue
        found = latest(folder)
        if found is None:
            continue
        path, head, _ = found
        step = int(head["step"])
        target = carry / run_id / (path.stem + SUFFIX)
        carried = _carried(carry / run_id)
        if carried and _step(carried[-1]) >= step:
            lines.append(f"{run_id}: step {_step(carried[-1])} already carried")
            continue
        size = path.stat().st_size
        if size > max_bytes:
            lines.append(f"{run_id}: step {step} not carried ({size / 1e6:.1f} MB, over the "
                         f"{max_bytes / 1e6:.0f} MB limit; it stays in .checkpoints/ here)")  # fmt: skip
            continue
        data = lzma.compress(path.read_bytes(), preset=6)
        _atomic_write(target, data)
        _drop(carry / run_id, keep=target)
        lines.append(f"{run_id}: step {step} carried ({len(data) / 1e6:.1f} MB)")
    return lines


def restore(store: Path) -> list[str]:
    """Put each carried checkpoint back under ``<store>/.checkpoints/<run_id>/`` where that
    folder has none at least as new. Returns one line per run."""
    store = Path(store)
    lines: list[str] = []
    carry = store / CARRY
    for folder in sorted(carry.iterdir()) if carry.exists() else []:
        carried = _carried(folder)
        if not folder.is_dir() or not carried or _finished(store, folder.name):
            continue
        newest = carried[-1]
        step = _step(newest)
        dest = store / ".checkpoints" / folder.name
        have = latest_step(dest)
        if have >= step:
            lines.append(f"{folder.name}: step {have} here already (carried {step})")
            continue
        target = dest / newest.name[: -len(".xz")]
        _atomic_write(target, lzma.decompress(newest.read_bytes()))
        try:
            read(target)
        except CheckpointError:
            target.unlink()
            raise
        lines.append(f"{folder.name}: restored at step {step}")
    return lines
