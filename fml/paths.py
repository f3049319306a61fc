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

SCALE_FIGURES = {
    "paper": FIGURES_DIR,
    "default": FIGURES_DIR / "default",
    "smoke": RESULTS_DIR / "figures" / "smoke",
    "interactive": RESULTS_DIR / "figures" / "interactive",
}
"""Where each scale's figures and tables go: ``figures/`` holds the published (paper-scale) ones,
``figures/default/`` the preview ``make reproduce`` regenerates (both tracked); smoke runs and
interactive sessions write under ``results/`` (git-ignored) unless given a folder."""

REPORTS_DIR = PROJECT_ROOT / "reports"
SCALE_REPORTS = {
    "paper": REPORTS_DIR / "paper",
    "default": REPORTS_DIR,
    "smoke": RESULTS_DIR / "reports" / "smoke",
}
"""Where ``make reproduce`` writes each executed notebook rendered as HTML (outputs and figures
inline, readable without running anything): ``reports/`` for the default scale and
``reports/paper/`` for the paper scale (tracked), smoke runs under ``results/`` (ignored)."""
