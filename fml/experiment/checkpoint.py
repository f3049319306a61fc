"""Checkpoints: continue an interrupted training run to the step, with nothing changed.

A checkpoint holds everything a run needs to go on exactly as if it had never stopped:

- the agent, pickled whole (for DFM its data, fitted trees, the generator that seeds its trees,
  warm-up actions and the planner's draws, the planner's warm start and the refit counter; for the
  torch baselines their networks, optimisers, replay memories and schedules). References to the
  run's environment and to modules are written as placeholders and re-bound on load, so an agent
  that holds some *other* environment is refused rather than silently copied;
- the episode recorder's counters and rows (the episode table so far, the step count, timings);
- the environment, replayed: the recorder keeps the environment generator's state before the
  current episode's ``reset`` and the actions taken since. Resuming restores that state, resets
  and steps through the actions again, then checks the observation is the checkpointed one bit
  for bit. This works for every task, Box2D's LunarLander (whose world cannot be set) included,
  and at any step, not only at episode ends;
- the process-global generators an agent may draw from (numpy's legacy one, Python's ``random``,
  torch's).

Files: ``<folder>/checkpoint-<step>.pkl``, each a JSON header line (format, the run's identity
and seed, the step, the payload's size and SHA-256) then the pickled payload. They are written to
a temporary name and renamed into place; the newest two are kept; a torn or unreadable one is
detected (size or digest) and the previous one used. A finished run's checkpoints are deleted.

Which agents: every step-wise agent (:class:`fml.agents.base.StepAgent`: dfm, sarsa, cem, naf,
random). The stable-baselines3 agents (dqn, ppo, sac) run without checkpoints for now; a sweep
restarts them from the beginning (they are the short runs).
"""

from __future__ import annotations

import hashlib
import importlib
import io
import json
import lzma
import os
import pickle
import random
import re
import sys
import time
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from fml.settings import ConfigError

FORMAT = 1
PREFIX = "checkpoint-"
KEEP = 2


class CheckpointError(RuntimeError):
    """A checkpoint cannot be written, read or resumed from (the message says why)."""


class RunInterrupted(RuntimeError):  # noqa: N818 (it is a signal, not a failure)
    """A run stopped at a deadline or on request after writing a checkpoint at ``step``."""

    def __init__(self, step: int, path: Path | None):
        super().__init__(f"interrupted at step {step}; checkpoint {path}")
        self.step = step
        self.path = path


@dataclass(frozen=True)
class Checkpointing:
    """When and where a run checkpoints, and when it stops. Not part of a run's identity."""

    folder: Path
    """Where the run's ``checkpoint-*.pkl`` files go (created on first write)."""
    every_steps: int | None = None
    """Checkpoint every this many environment steps; None: by wall time (``every_seconds``)."""
    every_seconds: float = 300.0
    """With ``every_steps=None``: checkpoint once this many seconds passed since the last one."""
    resume: bool = True
    """Continue from the newest valid checkpoint in ``folder`` when there is one."""
    stop_at: float | None = None
    """A ``time.time()``: at the first step after it, checkpoint and raise :class:`RunInterrupted`."""
    stop_file: Path | None = None
    """When this file exists, checkpoint and raise :class:`RunInterrupted` (polled every ~2 s)."""

    def __post_init__(self) -> None:
        if self.every_steps is not None and self.every_steps < 1:
            raise ValueError(f"checkpoint every_steps must be >= 1, got {self.every_steps}")
        if self.every_seconds <= 0:
            raise ValueError(f"checkpoint every_seconds must be > 0, got {self.every_seconds}")


def parse_every(text: str | None, key: str = "--checkpoint-every") -> tuple[int | None, float]:
    """``--checkpoint-every``: ``N`` steps, or a wall time ``5m``/``300s``/``1h``, as
    ``(every_steps, every_seconds)``; ``0`` turns checkpoints off (``(0, 0)``)."""
    if text is None:
        return None, 300.0
    m = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([hms])\s*", text)
    if m:
        secs = float(m.group(1)) * {"h": 3600, "m": 60, "s": 1}[m.group(2)]
        if secs <= 0:
            raise ConfigError(f"{key}: a wall time must be positive, got {text!r}")
        return None, secs
    if re.fullmatch(r"\s*\d+\s*", text):
        n = int(text)
        return (0, 0.0) if n == 0 else (n, 300.0)
    raise ConfigError(f"{key}: expected a step count (e.g. 10000), a time (5m, 300s) or 0 (off), "
                      f"got {text!r}")  # fmt: skip


# -- pickling an agent without its environment -------------------------------------------------
class _AgentPickler(pickle.Pickler):
    def __init__(self, file: io.BytesIO, env: gym.Env):
        super().__init__(file, protocol=5)
        self._env = env

    def persistent_id(self, obj: Any) -> Any:
        if obj is self._env:
            return ("env",)
        if isinstance(obj, types.ModuleType):
            return ("module", obj.__name__)
        if isinstance(obj, gym.Env):
            raise CheckpointError(
                f"the agent holds an environment other than its run's ({type(obj).__name__}); "
                "it cannot be checkpointed"
            )
        return None


class _AgentUnpickler(pickle.Unpickler):
    def __init__(self, file: io.BytesIO, env: gym.Env):
        super().__init__(file)
        self._env = env

    def persistent_load(self, pid: Any) -> Any:
        if pid[0] == "env":
            return self._env
        if pid[0] == "module":
            return importlib.import_module(pid[1])
        raise pickle.UnpicklingError(f"unknown persistent id {pid!r}")


def dumps(obj: Any, env: gym.Env) -> bytes:
    """Pickle ``obj`` with ``env`` (and any module) written as a placeholder."""
    buf = io.BytesIO()
    _AgentPickler(buf, env).dump(obj)
    return buf.getvalue()


def loads(data: bytes, env: gym.Env) -> Any:
    """Unpickle what :func:`dumps` wrote, binding the placeholder to ``env``."""
    return _AgentUnpickler(io.BytesIO(data), env).load()


# -- process-global generators --------------------------------------------------------------------
def global_rng_state() -> dict[str, Any]:
    """The states of numpy's legacy generator, Python's ``random`` and (if loaded) torch's."""
    # the legacy global generator is what third-party code (SB3 replay sampling) draws from
    state: dict[str, Any] = {"numpy": np.random.get_state(), "python": random.getstate()}  # noqa: NPY002
    if "torch" in sys.modules:
        state["torch"] = sys.modules["torch"].get_rng_state()
    return state


def set_global_rng_state(state: dict[str, Any]) -> None:
    np.random.set_state(state["numpy"])  # noqa: NPY002
    random.setstate(state["python"])
    if "torch" in state:
        import torch

        torch.set_rng_state(state["torch"])


# -- files ------------------------------------------------------------------------------------------
def _path(folder: Path, step: int) -> Path:
    return folder / f"{PREFIX}{step:010d}.pkl"


def checkpoints(folder: Path) -> list[Path]:
    """The checkpoint files in ``folder``, oldest first."""
    if not folder.exists():
        return []
    return sorted(p for p in folder.glob(f"{PREFIX}*.pkl"))


def checkpoint_step(path: Path) -> int:
    return int(path.stem[len(PREFIX) :])


def write(folder: Path, step: int, header: dict[str, Any], payload: bytes) -> Path:
    """Atomically write one checkpoint; keep the newest :data:`KEEP`; return its path."""
    folder.mkdir(parents=True, exist_ok=True)
    head = dict(header, format=FORMAT, step=int(step), size=len(payload),
                sha256=hashlib.sha256(payload).hexdigest())  # fmt: skip
    final = _path(folder, step)
    tmp = folder / f".tmp-{os.getpid()}-{final.name}"
    with open(tmp, "wb") as fh:
        fh.write(json.dumps(head, default=str).encode() + b"\n")
        fh.write(payload)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, final)
    for old in checkpoints(folder)[:-KEEP]:
        old.unlink(missing_ok=True)
    return final


def read(path: Path) -> tuple[dict[str, Any], bytes]:
    """``(header, payload)`` of one checkpoint; :class:`CheckpointError` if torn or unreadable.
    A carried one (``.pkl.xz``, :mod:`fml.experiment.carry`) is decompressed first."""
    path = Path(path)
    try:
        raw = path.read_bytes()
        if path.suffix == ".xz":
            raw = lzma.decompress(raw)
        line, _, payload = raw.partition(b"\n")
        head = json.loads(line)
    except (OSError, ValueError, lzma.LZMAError) as exc:
        raise CheckpointError(f"{path}: unreadable ({exc})") from exc
    if head.get("format") != FORMAT:
        raise CheckpointError(f"{path}: format {head.get('format')!r}, expected {FORMAT}")
    if len(payload) != head.get("size") or hashlib.sha256(payload).hexdigest() != head.get(
        "sha256"
    ):
        raise CheckpointError(f"{path}: torn (size or digest does not match its header)")
    return head, payload


def latest(folder: Path) -> tuple[Path, dict[str, Any], bytes] | None:
    """The newest valid checkpoint in ``folder`` (skipping torn ones, with a warning), or None."""
    import warnings

    for path in reversed(checkpoints(folder)):
        try:
            head, payload = read(path)
        except CheckpointError as exc:
            warnings.warn(f"skipping a bad checkpoint: {exc}", stacklevel=2)
            continue
        return path, head, payload
    return None


def latest_step(folder: Path) -> int:
    """The step of the newest checkpoint file in ``folder`` (by name; 0 when none)."""
    files = checkpoints(folder)
    return checkpoint_step(files[-1]) if files else 0


def clear(folder: Path) -> None:
    """Delete a finished run's checkpoints (and the folder when it is left empty)."""
    for p in checkpoints(folder):
        p.unlink(missing_ok=True)
    for p in folder.glob(".tmp-*") if folder.exists() else []:
        p.unlink(missing_ok=True)
    try:
        folder.rmdir()
    except OSError:
        pass


def _flatten(d: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(d, dict):
        out: dict[str, Any] = {}
        for k, v in d.items():
            out.update(_flatten(v, f"{prefix}{k}."))
        return out
    return {prefix.rstrip("."): d}


def differing_keys(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    """The dotted keys whose values differ between two (nested) identity payloads."""
    fa, fb = (
        _flatten(json.loads(json.dumps(a, default=str))),
        _flatten(json.loads(json.dumps(b, default=str))),
    )
    return sorted(k for k in set(fa) | set(fb) if fa.get(k, "<absent>") != fb.get(k, "<absent>"))


# -- the hook a step-wise agent calls at the top of every step ----------------------------------
STOP_REQUESTED = False
"""Set by a sweep's SIGTERM handler in this process: running runs checkpoint and stop at their
next step (other processes learn of it through the sweep's stop file)."""


class Checkpointer:
    """Decides, at the top of each step, whether to checkpoint (and whether to stop).

    ``capture(obs)`` returns the payload bytes to write, given the step's observation (the
    caller knows what a run's state is); ``step_of()`` the run's step count.
    """

    def __init__(self, policy: Checkpointing, header: dict[str, Any], capture: Any, step_of: Any):
        self.policy = policy
        self.header = header
        self.capture = capture
        self.step_of = step_of
        self.last_step = step_of()
        self.last_time = time.monotonic()
        self._next_poll = 0.0
        self.written: list[Path] = []
        self._obs: np.ndarray | None = None
        self.write_seconds = 0.0

    def _stop_requested(self) -> bool:
        p = self.policy
        if STOP_REQUESTED:
            return True
        if p.stop_at is not None and time.time() >= p.stop_at:
            return True
        if p.stop_file is not None:
            now = time.monotonic()
            if now >= self._next_poll:
                self._next_poll = now + 2.0
                return p.stop_file.exists()
        return False

    def _due(self, step: int) -> bool:
        p = self.policy
        if step <= self.last_step:
            return False
        if p.every_steps is not None:
            return step - self.last_step >= p.every_steps
        return time.monotonic() - self.last_time >= p.every_seconds

    def checkpoint(self) -> Path:
        t0 = time.perf_counter()
        step = self.step_of()
        path = write(self.policy.folder, step, self.header, self.capture(self._obs))
        self.written.append(path)
        self.last_step, self.last_time = step, time.monotonic()
        self.write_seconds += time.perf_counter() - t0
        return path

    def __call__(self, obs: np.ndarray) -> None:
        step = self.step_of()
        self._obs = obs
        if self._stop_requested():
            path = self.checkpoint() if step > self.last_step else self._newest()
            raise RunInterrupted(step, path)
        if self._due(step):
            self.checkpoint()

    def _newest(self) -> Path | None:
        files = checkpoints(self.policy.folder)
        return files[-1] if files else None
