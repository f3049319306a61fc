"""Project paths, resolved from the package location, never from the working directory."""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
"""The installed ``fml`` package folder."""

PROJECT_ROOT = PACKAGE_DIR.parent
"""The repository root (the folder holding ``pyproject.toml``) for an editable install."""

DATA_DIR = PACKAGE_DIR / "data"
"""Reference data shipped inside the package."""

FIGURES_DIR = PROJECT_ROOT / "figures"
PARAMS_DIR = PROJECT_ROOT / "params"
NOTEBOOKS_DIR = PROJECT_ROOT / "notebooks"
RESULTS_DIR = PROJECT_ROOT / "results"
