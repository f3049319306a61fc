"""Table II, reproduced: mean of the last 10 training episodes per (task, agent), with a 95%
bootstrap confidence interval over runs and the interquartile mean of the runs' scores, beside the
paper's values; written as Markdown, CSV and LaTeX."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from fml.analysis.metrics import bootstrap_ci, iqm, last_n_mean, run_scores
from fml.paths import PROJECT_ROOT, SCALE_FIGURES
from fml.reference import table2 as paper_table2


def resolve_folder(folder: str | Path | None) -> Path:
    """``folder`` (relative ones from the project root), or the interactive scale's folder
    (``results/figures/interactive/``, git-ignored: a session never overwrites published
    figures unless told to)."""
    if not folder:
        return SCALE_FIGURES["interactive"]
    folder = Path(folder)
    return folder if folder.is_absolute() else PROJECT_ROOT / folder


COLUMNS = ["task", "agent", "runs", "last10_mean", "ci_low", "ci_high", "iqm", "paper"]


def table2(episodes: pd.DataFrame, n: int = 10, seed: int = 0) -> pd.DataFrame:
    """Table II from an episode table (several runs per cell give the CI and IQM)."""
    pooled = last_n_mean(episodes, n=n)
    scores = run_scores(episodes, n=n)
    paper = paper_table2().set_index(["task", "agent"])["mean_return_last10"]
    rows = []
    for (task, agent), value in pooled.items():
        s = scores.xs((task, agent), level=("task", "agent")).to_numpy()
        lo, hi = bootstrap_ci(s, seed=seed)
        rows.append({"task": task, "agent": agent, "runs": len(s), "last10_mean": value,
                     "ci_low": lo, "ci_high": hi, "iqm": iqm(s),
                     "paper": paper.get((task, agent), np.nan)})  # fmt: skip
    return pd.DataFrame(rows, columns=COLUMNS)


def to_markdown(df: pd.DataFrame, digits: int = 2) -> str:
    """A GitHub-style Markdown table (no extra dependency)."""

    def fmt(v):
        if isinstance(v, float):
            return "—" if np.isnan(v) else f"{v:.{digits}f}"
        return str(v)

    head = "| " + " | ".join(df.columns) + " |"
    sep = "|" + "|".join("---" for _ in df.columns) + "|"
    body = ["| " + " | ".join(fmt(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, sep, *body]) + "\n"


def save_frame(
    df: pd.DataFrame, name: str, folder: str | Path | None = None, stamp: str = "",
    facts: dict | None = None,
) -> Path:  # fmt: skip
    """Write ``<folder>/<name>.csv`` and, beside it, ``<name>.json`` with its stamp and facts
    (scale, steps, seeds: what it was computed from). Returns the csv's path."""
    import json

    path = resolve_folder(folder) / f"{name}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(path, index=False)
    meta = {"stamp": stamp, **(facts or {})}
    path.with_suffix(".json").write_text(json.dumps(meta, indent=1, default=str) + "\n")
    return path


def load_frame(name: str, folder: str | Path | None, facts: dict) -> pd.DataFrame | None:
    """The table :func:`save_frame` wrote under ``name`` if it was computed from exactly
    ``facts``, else None (a cache for results computed inside notebooks)."""
    import json

    path = resolve_folder(folder) / f"{name}.csv"
    meta_path = path.with_suffix(".json")
    if not (path.exists() and meta_path.exists()):
        return None
    meta = json.loads(meta_path.read_text())
    if any(json.dumps(meta.get(k), default=str) != json.dumps(v, default=str)
           for k, v in facts.items()):  # fmt: skip
        return None
    return pd.read_csv(path)


def write_table(
    df: pd.DataFrame, name: str, folder: str | Path | None = None, stamp: str = ""
) -> list[Path]:
    """Write ``<folder>/<name>.md``, ``.csv`` (with its ``.json`` stamp) and ``.tex``; the
    markdown and LaTeX carry the stamp (scale, steps, seeds) too."""
    stem = resolve_folder(folder) / name
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_suffix(".md"), stem.with_suffix(".csv"), stem.with_suffix(".tex")]
    paths[0].write_text(to_markdown(df) + (f"\n_{stamp}_\n" if stamp else ""))
    save_frame(df, name, folder, stamp)
    tex = df.to_latex(index=False, float_format="%.2f", na_rep="--")
    paths[2].write_text((f"% {stamp}\n" if stamp else "") + tex)
    return paths
