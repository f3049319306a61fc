"""What a stored result records about where it came from."""

from __future__ import annotations

import platform
import subprocess
from functools import cache
from importlib import metadata

from fml.paths import PROJECT_ROOT

TRACKED_PACKAGES = (
    "fml", "numpy", "scipy", "pandas", "scikit-learn", "numba", "gymnasium", "mujoco", "box2d",
    "torch", "stable-baselines3", "statsmodels",
)  # fmt: skip


@cache
def package_versions() -> dict[str, str]:
    """Versions of the packages that decide a run's numbers, plus Python's."""
    out = {"python": platform.python_version()}
    for name in TRACKED_PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


@cache
def lock_hash() -> str:
    """SHA-256 (16 hex digits) of the project's ``environment.lock``, or ``unknown``."""
    import hashlib

    try:
        return hashlib.sha256((PROJECT_ROOT / "environment.lock").read_bytes()).hexdigest()[:16]
    except OSError:
        return "unknown"


def cpu_line() -> str:
    """The CPU model and core count, for benchmark reports and stored runs."""
    import os

    model = platform.processor() or platform.machine()
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores"


@cache
def git_commit() -> str:
    """The project's git commit (with ``-dirty`` if the tree has changes), or ``unknown``."""
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=PROJECT_ROOT,
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=PROJECT_ROOT,
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
        return sha + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def machine_report() -> str:
    """One line for benchmark reports: CPU, cores, load average and the date, so that two reports
    can be compared (a ratio from a loaded or another machine is not the same measurement)."""
    import os
    import time

    try:
        load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        load = "unknown"
    return f"machine: {cpu_line()}; load average (1, 5, 15 min) {load}; {time.strftime('%Y-%m-%d %H:%M')}"
