"""Running the study notebooks with papermill from parameter files.

``params/<notebook>/<scale>.yaml`` (scales: smoke, default, paper) hold each notebook's parameters.
Keys are checked against the notebook's ``parameters`` cell before anything runs (papermill alone
would silently ignore a misspelled one). Executed copies go to ``results/notebooks/`` (git-ignored);
figures and tables to the scale's folder (``paths.SCALE_FIGURES``: ``figures/`` for paper scale,
``figures/default/`` for the default scale, the git-ignored ``results/figures/<scale>/``
otherwise), each stamped with its scale, steps and seeds.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from fml.paths import NOTEBOOKS_DIR, PARAMS_DIR, RESULTS_DIR, SCALE_FIGURES, SCALE_REPORTS
from fml.settings import ConfigError, unknown_key_error

NOTEBOOKS = (
    "00_quickstart",
    "01_model_accuracy",
    "02_planner_comparison",
    "03_benchmark",
    "04_beyond_the_paper",
    "05_build_it_yourself",
)
"""The study's notebooks, in reading order (one per section of the paper)."""
TEACHING = ("00_quickstart", "05_build_it_yourself")
"""Teaching notebooks: one run explained, no study of the paper's. ``reproduce`` at paper scale
leaves them out unless named (their paper-scale counterpart is 03's Table II and Figure 2), so
that the paper scale computes no run."""
SCALES = ("smoke", "default", "paper")
"""smoke: seconds to minutes (tests); default: what ``make reproduce`` runs; paper: full protocol."""
EXECUTED_DIR = RESULTS_DIR / "notebooks"
"""Executed copies of the notebooks (git-ignored, with the other products of a reproduction)."""


def notebook_path(name: str) -> Path:
    if name not in NOTEBOOKS:
        raise ConfigError(f"unknown notebook {name!r}; accepted: {', '.join(NOTEBOOKS)}")
    return NOTEBOOKS_DIR / f"{name}.ipynb"


def notebook_parameters(name: str) -> dict[str, Any]:
    """The names and defaults of a notebook's ``parameters`` cell (papermill's inspection)."""
    import papermill

    info = papermill.inspect_notebook(str(notebook_path(name)))
    return {k: v.get("default") for k, v in info.items()}


def load_params(name: str, scale: str) -> dict[str, Any]:
    """A notebook's parameters at ``scale``, every key checked against its parameters cell."""
    if scale not in SCALES:
        raise ConfigError(f"unknown scale {scale!r}; accepted: {', '.join(SCALES)}")
    path = PARAMS_DIR / name / f"{scale}.yaml"
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc}") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: must be a mapping of parameter names to values")
    accepted = list(notebook_parameters(name))
    for key in data:
        if key not in accepted:
            raise unknown_key_error(key, accepted, str(path))
    return data


def render_html(executed: str | Path, target: str | Path) -> Path:
    """Write an executed notebook as one self-contained HTML page (figures inline)."""
    import nbformat
    from nbconvert import HTMLExporter

    nb = nbformat.read(str(executed), as_version=4)
    body, _ = HTMLExporter().from_notebook_node(nb)
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(body, encoding="utf-8")
    return target


def parameterized_copy(name: str, scale: str, target_dir: str | Path) -> Path:
    """Write notebook ``name`` into ``target_dir`` with its ``scale`` parameters injected as
    papermill does (an ``injected-parameters`` cell after the ``parameters`` cell), unexecuted:
    what a person opens in JupyterLab to run a scale by hand (the browser test opens one)."""
    import nbformat
    from papermill.iorw import load_notebook_node
    from papermill.parameterize import parameterize_notebook

    params = load_params(name, scale)
    params.setdefault("scale", scale)
    params.setdefault("figures_dir", str(SCALE_FIGURES[scale]))
    nb = parameterize_notebook(load_notebook_node(str(notebook_path(name))), params)
    target = Path(target_dir) / f"{name}.ipynb"
    target.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, str(target))
    return target


def run_notebook(
    name: str,
    scale: str = "default",
    overrides: Mapping[str, Any] | None = None,
    out_dir: str | Path | None = None,
    report_dir: str | Path | None = None,
) -> Path:
    """Execute notebook ``name`` with its ``scale`` parameters (``overrides`` win); return the
    executed copy's path. Runs with the notebooks folder as working directory. With
    ``report_dir``, the executed copy is also rendered there as ``<name>.html``."""
    import papermill

    params = load_params(name, scale)
    accepted = notebook_parameters(name)
    for key in overrides or {}:
        if key not in accepted:
            raise unknown_key_error(key, list(accepted), f"{name} overrides")
    params.update(overrides or {})
    # figures know their scale: each scale writes to its own folder (paths.SCALE_FIGURES)
    params.setdefault("scale", scale)
    params.setdefault("figures_dir", str(SCALE_FIGURES[scale]))
    out = Path(out_dir) if out_dir else EXECUTED_DIR
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"{name}.{scale}.ipynb"
    papermill.execute_notebook(
        str(notebook_path(name)), str(target), parameters=params, cwd=str(NOTEBOOKS_DIR),
        kernel_name="python3", progress_bar=False, log_output=False,
    )  # fmt: skip
    if report_dir is not None:
        render_html(target, Path(report_dir) / f"{name}.html")
    return target


def reproduce(
    scale: str = "default", names: Sequence[str] | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> list[tuple[str, float]]:  # fmt: skip
    """Run every notebook (or ``names``) at ``scale``, each rendered as HTML into the scale's
    reports folder (``paths.SCALE_REPORTS``); all parameter files (and ``overrides``, parameters
    over them that every notebook run must have) are checked first. At paper scale the
    :data:`TEACHING` notebooks are left out unless named."""
    if not names and scale == "paper":
        print(f"paper scale: the teaching notebooks ({', '.join(TEACHING)}) are left out; name "
              "them with --notebooks to run them", flush=True)  # fmt: skip
        names = [n for n in NOTEBOOKS if n not in TEACHING]
    names = list(names or NOTEBOOKS)
    for n in names:
        load_params(n, scale)
        accepted = notebook_parameters(n)
        for key in overrides or {}:
            if key not in accepted:
                raise unknown_key_error(key, list(accepted), f"{n} overrides")
    done = []
    for n in names:
        t0 = time.perf_counter()
        print(f"[{time.strftime('%H:%M:%S')}] {n} ({scale}) ...", flush=True)
        run_notebook(n, scale, overrides, report_dir=SCALE_REPORTS.get(scale))
        done.append((n, time.perf_counter() - t0))
        print(f"[{time.strftime('%H:%M:%S')}] {n} done in {done[-1][1]:.0f}s", flush=True)
    return done
