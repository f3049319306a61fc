"""Table II, reproduced: mean of the last 10 training episodes per (task, agent), with a 95%
bootstrap confidence interval over runs and the interquartile mean of the runs' scores, beside the
paper's values; written as Markdown, CSV and LaTeX."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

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


RANDOM_PLAY = {
    "CartPole-v1": 22.74,
    "fml/AcrobotHeight-v1": -827.67,
    "LunarLander-v3": -198.91,
    "Pendulum-v1": -1237.86,
    "Swimmer-v5": -0.21,
}
"""Mean episode return of uniform random play per task (``train("random", task, 20000, seed=0)``,
finished episodes): the bottom of each task's return range for the equivalence margins."""

MARGIN_FRACTION = 0.10
"""A cell reproduces when the 95% CI of ours - original lies within +-this fraction of the task's
return range (random play to the best agent of the table, ours or the original's)."""

REPRODUCTION_COLUMNS = [
    "task", "agent", "runs", "last10_mean", "ci_low", "ci_high", "iqm", "paper", "orig_runs",
    "orig_mean", "orig_ci_low", "orig_ci_high", "diff", "diff_ci_low", "diff_ci_high",
    "welch_p", "margin", "verdict",
]  # fmt: skip


def _diff_ci(a: np.ndarray, b: np.ndarray, seed: int, n_boot: int) -> tuple[float, float]:
    """Percentile bootstrap CI of mean(a) - mean(b), resampling each side independently."""
    rng = np.random.default_rng(seed)
    da = rng.choice(a, size=(n_boot, a.size)).mean(axis=1)
    db = rng.choice(b, size=(n_boot, b.size)).mean(axis=1)
    lo, hi = np.percentile(da - db, [2.5, 97.5])
    return float(lo), float(hi)


def verdict(diff_lo: float, diff_hi: float, margin: float, runs: int, orig_runs: int) -> str:
    """*reproduced* (the CI of the difference lies within +-margin), *better* / *worse* (it lies
    above / below zero, not within the margin), else *inconclusive*; *too few runs* below two on
    either side."""
    if runs < 2 or orig_runs < 2 or not np.isfinite(margin):
        return "too few runs"
    if -margin <= diff_lo and diff_hi <= margin:
        return "reproduced"
    if diff_lo > 0:
        return "better"
    if diff_hi < 0:
        return "worse"
    return "inconclusive"


def reproduction_table(
    episodes: pd.DataFrame, original: pd.DataFrame, n: int = 10, seed: int = 0,
    n_boot: int = 2000,
) -> pd.DataFrame:  # fmt: skip
    """Table II against the original runs, per task and agent: ours (mean of each run's last
    ``n`` episodes, 95% bootstrap CI over runs, IQM), the paper's value, the original's runs
    recomputed from the shipped episodes (mean, CI), the difference ours - original with its
    bootstrap CI and Welch's test, the equivalence margin and a :func:`verdict`."""
    from scipy.stats import ttest_ind

    base = table2(episodes, n=n, seed=seed)
    ours = run_scores(episodes, n=n)
    orig = run_scores(original, n=n) if len(original) else pd.Series(dtype=float)
    best: dict[str, float] = {}
    for (task, _agent), v in list(ours.groupby(level=["task", "agent"]).mean().items()) + list(
        orig.groupby(level=["task", "agent"]).mean().items()
    ):
        best[task] = max(best.get(task, -np.inf), float(v))
    rows = []
    for r in base.itertuples(index=False):
        a = ours.xs((r.task, r.agent), level=("task", "agent")).to_numpy()
        try:
            b = orig.xs((r.task, r.agent), level=("task", "agent")).to_numpy()
        except KeyError:
            b = np.array([])
        row = r._asdict()
        lo_b, hi_b = bootstrap_ci(b, seed=seed) if b.size else (np.nan, np.nan)
        if a.size >= 2 and b.size >= 2:
            d_lo, d_hi = _diff_ci(a, b, seed, n_boot)
            p = float(ttest_ind(a, b, equal_var=False).pvalue)
        else:
            d_lo = d_hi = p = np.nan
        rand = RANDOM_PLAY.get(r.task, np.nan)
        margin = MARGIN_FRACTION * (best.get(r.task, np.nan) - rand)
        diff = float(a.mean() - b.mean()) if b.size else np.nan
        row.update(orig_runs=int(b.size), orig_mean=float(b.mean()) if b.size else np.nan,
                   orig_ci_low=lo_b, orig_ci_high=hi_b, diff=diff, diff_ci_low=d_lo,
                   diff_ci_high=d_hi, welch_p=p, margin=margin,
                   verdict=verdict(d_lo, d_hi, margin, a.size, b.size) if b.size
                   else "no original")  # fmt: skip
        rows.append(row)
    return pd.DataFrame(rows, columns=REPRODUCTION_COLUMNS)


SENSITIVITY_COLUMNS = [
    "task", "agent", "n", "runs", "orig_runs", "mean", "orig_mean", "diff", "diff_ci_low",
    "diff_ci_high", "margin", "verdict",
]  # fmt: skip
"""Columns of :func:`verdict_sensitivity`: one row per cell and number of last episodes ``n``."""


def verdict_sensitivity(
    episodes: pd.DataFrame, original: pd.DataFrame, ns: Sequence[int] = (10, 20, 50),
    seed: int = 0, n_boot: int = 2000,
) -> pd.DataFrame:  # fmt: skip
    """How much each verdict of :func:`reproduction_table` rests on the paper's window of 10
    episodes: the same comparison (ours - original, bootstrap CI over runs, verdict) with each
    run scored by the mean of its last ``n`` finished episodes, for every ``n`` in ``ns``. The
    margin is held at Table II's (``n = 10``, the first table's when 10 is not in ``ns``), so
    that only the window changes. Cells without the original's runs are left out. Columns:
    :data:`SENSITIVITY_COLUMNS`."""
    if not ns or any(int(n) < 1 for n in ns):
        raise ValueError(f"ns must be positive numbers of episodes, got {list(ns)}")
    tables = {int(n): reproduction_table(episodes, original, n=int(n), seed=seed, n_boot=n_boot)
              for n in ns}  # fmt: skip
    ref = tables.get(10, next(iter(tables.values())))
    margins = ref.set_index(["task", "agent"])["margin"]
    rows = []
    for n, t in tables.items():
        for r in t[t["orig_runs"] > 0].itertuples(index=False):
            m = float(margins.get((r.task, r.agent), r.margin))
            rows.append({"task": r.task, "agent": r.agent, "n": n, "runs": r.runs,
                         "orig_runs": r.orig_runs, "mean": r.last10_mean,
                         "orig_mean": r.orig_mean, "diff": r.diff,
                         "diff_ci_low": r.diff_ci_low, "diff_ci_high": r.diff_ci_high,
                         "margin": m,
                         "verdict": verdict(r.diff_ci_low, r.diff_ci_high, m, r.runs,
                                            r.orig_runs)})  # fmt: skip
    out = pd.DataFrame(rows, columns=SENSITIVITY_COLUMNS)
    return out.sort_values(["task", "agent", "n"], kind="stable").reset_index(drop=True)


SAMPLE_EFFICIENCY_STEPS = (5_000, 10_000, 20_000, 50_000, 100_000)
"""Training steps at which :func:`sample_efficiency` scores every run."""


AT_STEPS_COLUMNS = ["task", "agent", "steps", "runs", "mean", "ci_low", "ci_high"]
"""Columns of a table of scores at given training steps (sample efficiency, evaluations)."""


def _mean_ci_row(task: str, agent: str, steps: int, values: np.ndarray, seed: int) -> dict:
    """One row of :data:`AT_STEPS_COLUMNS`: the mean of per-run ``values`` and its 95% CI."""
    lo, hi = bootstrap_ci(values, seed=seed)
    return {"task": task, "agent": agent, "steps": int(steps), "runs": len(values),
            "mean": float(values.mean()), "ci_low": lo, "ci_high": hi}  # fmt: skip


def sample_efficiency(
    episodes: pd.DataFrame, at: Sequence[int] = SAMPLE_EFFICIENCY_STEPS, n: int = 10,
    seed: int = 0,
) -> pd.DataFrame:  # fmt: skip
    """Mean return (95% bootstrap CI over runs) of each task and agent after ``at`` training
    steps: a run's score at ``S`` is Table II's metric truncated there, the mean of its last
    ``n`` finished episodes that ended by step ``S``. Runs shorter than ``S`` do not count there.
    Columns: task, agent, steps, runs, mean, ci_low, ci_high."""
    rows = []
    done = episodes[~episodes["cut"].astype(bool)] if "cut" in episodes else episodes
    length = episodes.groupby(["task", "agent", "seed"])["step"].max()
    for S in at:
        long_enough = length[length >= S].index
        sub = done[done["step"] <= S].set_index(["task", "agent", "seed"])
        sub = sub[sub.index.isin(long_enough)].reset_index()
        if not len(sub):
            continue
        scores = run_scores(sub, n=n)
        for (task, agent), s in scores.groupby(level=["task", "agent"]):
            rows.append(_mean_ci_row(task, agent, S, s.to_numpy(), seed))
    return pd.DataFrame(rows, columns=AT_STEPS_COLUMNS)


def evaluation_table(evaluations: pd.DataFrame, seed: int = 0) -> pd.DataFrame:
    """Mean evaluation return (95% bootstrap CI over runs) per task, agent and training step: a
    run's score at a step is the mean of its deterministic evaluation episodes there
    (:mod:`fml.experiment.evaluation`). Columns as :func:`sample_efficiency`'s: task, agent,
    steps, runs, mean, ci_low, ci_high."""
    rows = []
    per_run = evaluations.groupby(["task", "agent", "step", "seed"])["return"].mean()
    for (task, agent, step), s in per_run.groupby(level=["task", "agent", "step"]):
        rows.append(_mean_ci_row(task, agent, step, s.to_numpy(), seed))
    return pd.DataFrame(rows, columns=AT_STEPS_COLUMNS)


HORIZON_COLUMNS = ["task", "horizon", "value", "steps", "runs", "mean", "ci_low", "ci_high"]
"""Columns of :func:`horizon_table`."""


def horizon_table(evaluations: pd.DataFrame, seed: int = 0) -> pd.DataFrame:
    """:func:`evaluation_table` of the variants of :func:`fml.experiment.studies.horizon_variants`,
    with their labels read back into ``horizon`` (int) and ``value`` (bool: a learned value at the
    horizon's end); rows of other labels are left out."""
    table = evaluation_table(evaluations, seed)
    parts = table["agent"].str.extract(r"^horizon (\d+)( \+ value)?$")
    keep = parts[0].notna()
    out = table[keep].assign(horizon=parts[0][keep].astype(int), value=parts[1][keep].notna())
    return (
        out[HORIZON_COLUMNS]
        .sort_values(["task", "steps", "value", "horizon"])
        .reset_index(drop=True)
    )


PLANNER_MODEL_SEP = " on "
"""Between the planner's and the model's label in a label of
:func:`fml.experiment.studies.planner_variants` (``"iCEM on 5 extra trees"``)."""

PLANNER_COLUMNS = [
    "task", "planner", "model", "steps", "runs", "mean", "ci_low", "ci_high", "ms_per_decision",
]  # fmt: skip
"""Columns of :func:`planner_table`."""


def planner_table(
    evaluations: pd.DataFrame, costs: pd.DataFrame | None = None, seed: int = 0,
    labels: Sequence[str] | None = None,
) -> pd.DataFrame:  # fmt: skip
    """:func:`evaluation_table` of the variants of :func:`fml.experiment.studies.planner_variants`,
    their labels (``"P on M"``) read back into ``planner`` and ``model`` (rows of other labels
    left out), with each variant's mean ms per decision from ``costs`` (an
    :func:`fml.experiment.studies.ablation_runs` cost table; NaN without it). Rows are in the
    order of ``labels`` (the variants' labels, so planners and models keep the order they were
    given in; rows of other labels are then left out too), else sorted by label."""
    table = evaluation_table(evaluations, seed)
    if labels is not None:
        rank = {label: i for i, label in enumerate(labels)}
        table = table[table["agent"].isin(rank)]
        table = table.sort_values(["task", "steps"]).sort_values(
            "agent", key=lambda a: a.map(rank), kind="stable"
        )
    parts = table["agent"].str.split(PLANNER_MODEL_SEP, n=1, expand=True, regex=False)
    if parts.shape[1] < 2:
        return pd.DataFrame(columns=PLANNER_COLUMNS)
    keep = parts[1].notna()
    out = table[keep].assign(planner=parts[0][keep], model=parts[1][keep])
    if costs is not None and len(costs):
        ms = costs.groupby(["task", "agent"])["ms_per_decision"].mean().rename("ms_per_decision")
        out = out.join(ms, on=["task", "agent"])
    else:
        out = out.assign(ms_per_decision=np.nan)
    return out[PLANNER_COLUMNS].reset_index(drop=True)


GOAL_COLUMNS = [
    "task", "steps", "goal", "runs", "candidate", "mean", "ci_low", "ci_high", "baseline",
    "baseline_mean", "baseline_ci_low", "baseline_ci_high", "diff", "diff_ci_low",
    "diff_ci_high", "seeds_better", "reached", "short_by",
]  # fmt: skip
"""Columns of :func:`goal_table`."""


def goal_table(
    evaluations: pd.DataFrame, candidate: str, baseline: str,
    goals: Mapping[str, Mapping[str, float]] | None = None, seed: int = 0,
) -> pd.DataFrame:  # fmt: skip
    """A candidate agent against a baseline on the same seeds, per task and evaluation step:
    each one's mean evaluation return over runs (95% bootstrap CI), the paired difference
    ``candidate - baseline`` (its CI resamples the per-seed differences), on how many of the
    paired seeds the candidate is better, and where ``goals`` has ``{task: {"steps": N, "goal":
    G}}`` for that step, whether the candidate's mean reaches ``G`` and by how much it falls
    short (0 when reached). ``evaluations`` as :func:`evaluation_table` takes them, with the
    variant's label in ``agent``."""
    per_run = evaluations.groupby(["task", "agent", "step", "seed"])["return"].mean()
    rows = []
    for (task, step), s in per_run.groupby(level=["task", "step"]):
        runs = s.droplevel(["task", "step"])
        if candidate not in runs.index.get_level_values("agent"):
            continue
        c = runs.xs(candidate, level="agent")
        b = runs.xs(baseline, level="agent") if baseline in runs.index.get_level_values(
            "agent") else pd.Series(dtype=float)  # fmt: skip
        lo, hi = bootstrap_ci(c.to_numpy(), seed=seed)
        row: dict[str, Any] = {"task": task, "steps": int(step), "runs": len(c),
                               "candidate": candidate, "mean": float(c.mean()), "ci_low": lo,
                               "ci_high": hi, "baseline": baseline}  # fmt: skip
        if len(b):
            blo, bhi = bootstrap_ci(b.to_numpy(), seed=seed)
            paired = (c - b).dropna()
            dlo, dhi = bootstrap_ci(paired.to_numpy(), seed=seed) if len(paired) else (
                np.nan, np.nan)  # fmt: skip
            row.update(baseline_mean=float(b.mean()), baseline_ci_low=blo, baseline_ci_high=bhi,
                       diff=float(paired.mean()) if len(paired) else np.nan, diff_ci_low=dlo,
                       diff_ci_high=dhi,
                       seeds_better=f"{int((paired > 0).sum())} of {len(paired)}")  # fmt: skip
        g = (goals or {}).get(task)
        if g is not None and int(g["steps"]) == int(step):
            row.update(goal=float(g["goal"]), reached=bool(c.mean() >= g["goal"]),
                       short_by=max(float(g["goal"] - c.mean()), 0.0))  # fmt: skip
        rows.append(row)
    return pd.DataFrame(rows, columns=GOAL_COLUMNS)


def preset_choice(
    evaluations: pd.DataFrame, baseline: str, goals: Mapping[str, float],
    candidates: Sequence[str] | None = None, steps: Sequence[int] | None = None,
    cost: Mapping[str, float] | None = None, tie: float = 0.02, max_cost: float | None = None,
) -> pd.DataFrame:  # fmt: skip
    """The rule that chooses one half of a preset over several tasks (docs/beyond-the-paper.md,
    "Re-choosing the preset on all its tasks"): each candidate's mean evaluation return ``R``
    per task (over seeds, episodes and the evaluation ``steps``, default all), normalised as
    ``(R - R_baseline) / (goal - R_baseline)`` (0: the baseline, 1: the goal), and its
    ``score``, the mean over the ``goals``' tasks. Only a candidate with runs on every one of
    those tasks at every one of those steps, on the baseline's seeds, is ``complete``; the
    chosen one is the complete candidate with the highest score, or, among those within
    ``tie`` of it, the cheapest by ``cost`` (e.g. a projected run's cost over the baseline's;
    no cost: the highest score). With ``max_cost``, a candidate whose cost exceeds it is not
    ``eligible`` (an unknown cost is). One row per candidate, best first."""
    ev = evaluations[evaluations["task"].isin(list(goals))]
    if steps is not None:
        ev = ev[ev["step"].isin(list(steps))]
    if baseline not in set(ev["agent"]):
        raise ValueError(f"no evaluations of the baseline {baseline!r} on {sorted(goals)}")
    base = ev[ev["agent"] == baseline]
    want = {t: set(map(tuple, g[["seed", "step"]].drop_duplicates().to_numpy()))
            for t, g in base.groupby("task")}  # fmt: skip
    missing = sorted(set(goals) - set(want))
    if missing:
        raise ValueError(f"no evaluations of the baseline {baseline!r} on {missing}")
    r_base = base.groupby("task")["return"].mean()
    names = list(candidates) if candidates is not None else sorted(set(ev["agent"]) - {baseline})
    rows = []
    for name in names:
        mine = ev[ev["agent"] == name]
        row: dict[str, Any] = {"candidate": name}
        complete = True
        for task, goal in goals.items():
            g = mine[mine["task"] == task]
            have = set(map(tuple, g[["seed", "step"]].drop_duplicates().to_numpy()))
            complete &= want[task] <= have
            r = g["return"].mean() if len(g) else np.nan
            row[task] = float((r - r_base[task]) / (float(goal) - r_base[task]))
        row["score"] = float(np.mean([row[t] for t in goals]))
        row["complete"] = bool(complete)
        row["cost"] = float((cost or {}).get(name, np.nan))
        rows.append(row)
    out = pd.DataFrame(rows, columns=["candidate", *goals, "score", "complete", "cost"])
    out = out.sort_values("score", ascending=False, na_position="last").reset_index(drop=True)
    out["eligible"] = ~(out["cost"] > max_cost) if max_cost is not None else True
    out["chosen"] = False
    done = out[out["complete"] & out["eligible"]]
    if len(done):
        near = done[done["score"] >= done["score"].max() - tie]
        pick = near["cost"].idxmin() if near["cost"].notna().any() else near.index[0]
        out.loc[pick, "chosen"] = True
    return out


def cost_table(costs: pd.DataFrame) -> pd.DataFrame:
    """Mean cost per task and agent over runs: ms per decision, fit seconds (model and value),
    wall seconds, and the mean planning horizon used (NaN where the horizon is fixed)."""
    cols = ["ms_per_decision", "fit_s", "wall_s", "horizon_used"]
    return costs.groupby(["task", "agent"], sort=False)[cols].mean().reset_index()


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
