"""Figures for the notebooks. Every function takes tables (or plain arrays) and returns a figure;
:func:`save` writes it to ``figures/`` as PNG and PDF."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from fml.analysis.curves import smoothed_curve
from fml.analysis.tables import resolve_folder

sns.set_theme(style="whitegrid", context="notebook")


def stamp_line(scale: str, **facts: object) -> str:
    """The line every figure and table carries: ``fml · scale default · steps 5000 · seeds [0, 1]``."""
    return " · ".join(["fml", f"scale {scale}", *(f"{k} {v}" for k, v in facts.items())])


def runs_stamp(scale: str, episodes: pd.DataFrame, variants: Sequence[str]) -> str:
    """:func:`stamp_line` with the budget and seeds of the runs in ``episodes`` (a store's
    episode table): what a figure read from a stored sweep shows, whatever the notebook's own
    ``steps`` and ``seeds`` parameters say."""
    steps = int(episodes["step"].max()) if len(episodes) else 0
    seeds = sorted(int(s) for s in episodes["seed"].unique()) if len(episodes) else []
    return stamp_line(scale, steps=steps, seeds=seeds, variants=list(variants))


def save(
    fig, name: str, folder: str | Path | None = None, formats: Sequence[str] = ("png", "pdf"),
    stamp: str = "",
) -> list[Path]:  # fmt: skip
    """Write ``fig`` as ``<folder>/<name>.<fmt>`` (folder default: the interactive scale's, under
    the git-ignored results/); ``stamp`` (see :func:`stamp_line`) is printed small in the bottom
    right corner and stored in the file's metadata. PDFs carry no creation date, so that
    regenerating an unchanged figure leaves its file unchanged in git."""
    folder = resolve_folder(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if stamp:  # wrapped to the figure's width (a long stamp would widen a tight bounding box)
        text = textwrap.fill(stamp, width=max(int(fig.get_figwidth() * 20), 40))
        fig.text(0.995, 0.0, text, ha="right", va="top", fontsize=6, color="0.45")
    paths = []
    for fmt in formats:
        p = folder / f"{name}.{fmt}"
        meta: dict[str, str | None] = {}
        if stamp:
            meta["Description" if fmt == "png" else "Subject"] = stamp
        if fmt == "pdf":
            meta["CreationDate"] = None  # no timestamp: the same figure gives the same bytes
        fig.savefig(p, dpi=130, bbox_inches="tight", metadata=meta or None)
        paths.append(p)
    return paths


def learning_curve(episodes: pd.DataFrame, title: str = "", span: float = 0.75):
    """Episode returns (dots) and their loess curve, per agent."""
    fig, ax = plt.subplots(figsize=(7, 4))
    if "cut" in episodes.columns:
        episodes = episodes[~episodes["cut"].astype(bool)]
    for agent, g in episodes.groupby("agent"):
        ax.scatter(g["step"], g["return"], s=8, alpha=0.35)
        cur = smoothed_curve(g, by=("agent",), span=span, n_boot=0)
        ax.plot(cur["step"], cur["mean"], lw=2, label=f"{agent} (loess)")
    ax.set_xlabel("training step")
    ax.set_ylabel("episode return")
    ax.set_title(title or "learning curve")
    ax.legend()
    return fig


def plan_snapshot(snap: dict, dims: Sequence[int] = (0, 2), dim_names: Sequence[str] | None = None):
    """One decision: candidate plans' predicted states (grey), the chosen plan's prediction
    (blue) and what the true simulator gives for the chosen actions (black), per state dim."""
    dims = list(dims)
    fig, axes = plt.subplots(1, len(dims) + 1, figsize=(4.2 * (len(dims) + 1), 3.6))
    H = snap["states"].shape[0]
    t = np.arange(1, H + 1)
    for ax, d in zip(axes, dims, strict=False):
        for s in snap["population_states"][:, :, d]:
            ax.plot(t, s, color="0.75", lw=0.6)
        ax.plot(t, snap["states"][:, d], color="tab:blue", lw=2, label="chosen plan (model)")
        ax.plot(t, snap["true_states"][:, d], color="k", lw=2, ls="--", label="same actions (true)")
        ax.set_title(dim_names[d] if dim_names else f"state dim {d}")
        ax.set_xlabel("steps ahead")
    axes[0].legend(fontsize=8)
    ax = axes[-1]
    ax.plot(t, snap["rewards"], color="tab:blue", lw=2, label="predicted")
    ax.plot(t, snap["true_rewards"], color="k", lw=2, ls="--", label="true")
    ax.set_title("reward")
    ax.set_xlabel("steps ahead")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def tree_figure(estimator, names: Sequence[str], depth: int = 2):
    """The top ``depth`` levels of one learned tree (sklearn's plot_tree)."""
    from sklearn.tree import plot_tree

    fig, ax = plt.subplots(figsize=(11, 4.5))
    plot_tree(estimator, max_depth=depth, feature_names=list(names), filled=True, impurity=False,
              proportion=False, precision=3, fontsize=8, ax=ax)  # fmt: skip
    return fig


def nothing_yet(text: str):
    """A figure that says ``text``: where a store-backed study has nothing stored yet."""
    fig, ax = plt.subplots(figsize=(6, 1.2))
    ax.axis("off")
    ax.text(0.5, 0.5, text, ha="center", va="center")
    return fig


def error_vs_depth(errors: pd.DataFrame, target: str = "state"):
    """Normalised open-loop error against rollout depth per model setup (band: range over seeds),
    one panel per task and data source."""
    d = errors[errors["target"] == target]
    if d.empty:
        return nothing_yet("no model errors computed yet (the missing datasets are listed above)")
    g = sns.relplot(data=d, x="depth", y="normalised", hue="setup", col="task", row="source",
                    kind="line", errorbar=("pi", 100), height=3.2, aspect=1.3,
                    facet_kws={"sharey": False})  # fmt: skip
    g.set_axis_labels("rollout length (steps)", f"normalised |error| ({target})")
    for ax in g.axes.flat:
        ax.set_yscale("log")
        lo, hi = ax.get_ylim()
        if hi > 100:  # a diverging model would squash the others: show up to 100x the std
            ax.set_ylim(lo, 100)
    g.figure.suptitle("open-loop error against rollout length (axis cut at 100)", y=1.02)
    return g.figure


def timing_bars(timings: pd.DataFrame):
    """Fit seconds and predict microseconds per (plan x step) for each model setup."""
    if timings.empty:
        return nothing_yet("no model timings computed yet (the missing datasets are listed above)")
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    sns.barplot(data=timings, x="setup", y="fit_s", hue="task", ax=axes[0])
    sns.barplot(data=timings, x="setup", y="predict_us_per_step", hue="task", ax=axes[1])
    axes[0].set_ylabel("fit time (s)")
    axes[1].set_ylabel("predict (µs per plan-step)")
    for ax in axes:
        ax.set_yscale("log")
        ax.tick_params(axis="x", rotation=30)
    fig.tight_layout()
    return fig


def planner_bars(results: pd.DataFrame):
    """Mean return (top) and ms per decision (bottom) per planner, budget and world, per task (a
    note instead where nothing is stored yet: a store-backed comparison at paper scale)."""
    tasks = list(results["task"].unique())
    if not tasks:
        return nothing_yet("no planner results stored yet (the missing ones are listed above)")
    fig, axes = plt.subplots(2, len(tasks), figsize=(6 * len(tasks), 6.5), squeeze=False)
    results = results.sort_values(["world", "budget"], ascending=[False, True]).assign(
        setting=lambda d: d["world"] + " model, budget " + d["budget"].astype(str)
    )
    # every panel the same colour per setting and order of planners, whatever it has stored
    order = list(dict.fromkeys(results["planner"]))
    hues = agent_palette(results["setting"])
    style = {"hue": "setting", "hue_order": list(hues), "palette": hues, "order": order}
    for j, task in enumerate(tasks):
        d = results[results["task"] == task]
        sns.barplot(data=d, x="planner", y="mean_return", ax=axes[0, j], **style)
        sns.barplot(data=d, x="planner", y="ms_per_decision", ax=axes[1, j], **style)
        axes[0, j].set_title(task)
        axes[0, j].set_ylabel("mean return")
        axes[1, j].set_ylabel("ms per decision")
        axes[1, j].set_yscale("log")
        for ax in axes[:, j]:
            ax.get_legend().remove()
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in hues.values()]
    fig.legend(handles, list(hues), loc="upper center", ncol=len(hues), bbox_to_anchor=(0.5, 1.04))
    fig.tight_layout()
    return fig


def horizon_plot(sweep: pd.DataFrame):
    """Return of the DFM agent against RHEA's horizon."""
    if sweep.empty:
        return nothing_yet("no horizon runs stored yet (the missing ones are listed above)")
    fig, ax = plt.subplots(figsize=(6, 3.8))
    sns.pointplot(data=sweep, x="horizon", y="last10_mean", errorbar=("pi", 100), ax=ax)
    ax.set_ylabel("mean return, last 10 episodes")
    ax.set_title(f"RHEA horizon, {sweep['task'].iloc[0]}")
    return fig


def horizon_value_plot(table: pd.DataFrame):
    """Mean evaluation return against the planning horizon (log axis), with and without a learned
    value at the horizon's end, CI bands over runs; one panel per task and evaluation step (from
    :func:`fml.analysis.tables.horizon_table`)."""
    panels = list(dict.fromkeys(zip(table["task"], table["steps"], strict=True)))
    n = max(len(panels), 1)
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.4), squeeze=False, sharey=True)
    for ax, (task, steps) in zip(axes[0], panels, strict=False):
        sub = table[(table["task"] == task) & (table["steps"] == steps)]
        for value, g in sub.groupby("value"):
            g = g.sort_values("horizon")
            label = "with a learned value" if value else "predicted rewards only"
            colour = "tab:orange" if value else "tab:blue"  # the same in every panel
            ax.plot(g["horizon"], g["mean"], marker="o", ms=4, label=label, color=colour,
                    ls="-" if value else "--")  # fmt: skip
            ax.fill_between(g["horizon"], g["ci_low"], g["ci_high"], color=colour, alpha=0.15,
                            lw=0)  # fmt: skip
        ax.set_xscale("log")
        hs = sorted(set(sub["horizon"]))
        ax.set_xticks(hs, [str(h) for h in hs])
        ax.minorticks_off()
        ax.set_title(f"{task}, after {int(steps):,} steps", fontsize=9)
        ax.set_xlabel("planning horizon (steps)")
    axes[0][0].set_ylabel("mean evaluation return")
    if len(table):  # both lines in the legend, whichever panels they are in
        found = {lab: h for ax in axes[0] for h, lab in zip(*ax.get_legend_handles_labels(),
                                                             strict=True)}  # fmt: skip
        axes[0][-1].legend(list(found.values()), list(found), fontsize=7, frameon=False)
    fig.tight_layout()
    return fig


def planner_model_plot(table: pd.DataFrame):
    """Mean evaluation return of each planner (x) on each model (one colour per model, side by
    side), with 95% intervals over runs as error bars; one panel per task and evaluation step
    (from :func:`fml.analysis.tables.planner_table`)."""
    panels = list(dict.fromkeys(zip(table["task"], table["steps"], strict=True)))
    if not panels:
        return nothing_yet("no planner runs stored yet (the missing ones are listed above)")
    order = list(dict.fromkeys(table["planner"]))
    models = list(dict.fromkeys(table["model"]))
    colours = agent_palette(models)
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n + 0.6, 3.4), squeeze=False)
    width = 0.8 / max(len(models), 1)
    for ax, (task, steps) in zip(axes[0], panels, strict=False):
        sub = table[(table["task"] == task) & (table["steps"] == steps)]
        planners = [p for p in order if p in set(sub["planner"])]  # those this task can use
        for j, model in enumerate(models):
            g = sub[sub["model"] == model].set_index("planner").reindex(planners).dropna(
                subset=["mean"])  # fmt: skip
            x = np.array([planners.index(p) for p in g.index]) + (j - (len(models) - 1) / 2) * width
            err = np.vstack([g["mean"] - g["ci_low"], g["ci_high"] - g["mean"]])
            ax.errorbar(x, g["mean"], yerr=err, fmt="o", ms=5, capsize=3, color=colours[model],
                        label=model)  # fmt: skip
        ax.set_xticks(range(len(planners)), planners)
        ax.set_xlim(-0.6, len(planners) - 0.4)
        ax.set_title(f"{task}, after {int(steps):,} steps", fontsize=9)
        ax.set_xlabel("planner (equal model steps per decision)", fontsize=8)
    axes[0][0].set_ylabel("mean evaluation return")
    found = {lab: h for ax in axes[0] for h, lab in zip(*ax.get_legend_handles_labels(),
                                                         strict=True)}  # fmt: skip
    axes[0][-1].legend(list(found.values()), list(found), fontsize=7, frameon=False)
    fig.tight_layout()
    return fig


def agent_palette(names: Sequence[str]) -> dict[str, Any]:
    """One colour per name, in the order given, the same in every panel of a figure (tab10, tab20
    beyond ten names)."""
    names = list(dict.fromkeys(names))
    colours = sns.color_palette("tab10" if len(names) <= 10 else "tab20", max(len(names), 1))
    return dict(zip(names, colours, strict=False))


def benchmark_curves(episodes: pd.DataFrame, reference: pd.DataFrame | None = None,
                     span: float = 0.75, n_boot: int = 50):  # fmt: skip
    """Per task: our loess curves with bootstrap bands (solid) and the original's (dashed)."""
    tasks = list(dict.fromkeys(episodes["task"]))
    n = len(tasks)
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(5.5 * cols, 3.8 * rows), squeeze=False)
    palette = agent_palette(sorted(set(episodes["agent"]) | set(reference["agent"] if reference is not None else [])))  # fmt: skip
    for ax, task in zip(axes.flat, tasks, strict=False):
        ours = smoothed_curve(
            episodes[episodes["task"] == task], by=("agent",), span=span, n_boot=n_boot
        )
        for agent, c in ours.groupby("agent"):
            ax.plot(c["step"], c["mean"], color=palette[agent], lw=2, label=f"{agent}")
            ax.fill_between(c["step"], c["low"], c["high"], color=palette[agent], alpha=0.2)
        if reference is not None:
            ref = reference[reference["task"] == task]
            if len(ref):
                top = episodes[episodes["task"] == task]["step"].max()
                ref = ref[ref["step"] <= max(top, 1)]
                rc = smoothed_curve(ref, by=("agent",), run_key="seed", span=span, n_boot=0)
                for agent, c in rc.groupby("agent"):
                    ax.plot(c["step"], c["mean"], color=palette.get(agent, "0.5"), lw=1.5, ls="--",
                            label=f"{agent} (original)")  # fmt: skip
        ax.set_title(task)
        ax.set_xlabel("training step")
        ax.set_ylabel("episode return")
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    return fig


def sample_efficiency_plot(table: pd.DataFrame,
                           ylabel: str = "mean return of the last 10 episodes", log: bool = True):  # fmt: skip
    """Mean return against training steps (log axis unless ``log=False``) per task, one line per
    agent, CI bands (from :func:`fml.analysis.tables.sample_efficiency` or
    :func:`~fml.analysis.tables.evaluation_table`)."""
    tasks = list(dict.fromkeys(table["task"]))
    palette = agent_palette(table["agent"])  # an agent keeps its colour in every panel
    handles: dict[str, Any] = {}
    fig, axes = plt.subplots(1, max(len(tasks), 1), figsize=(3.6 * max(len(tasks), 1), 3.4),
                             squeeze=False)  # fmt: skip
    for ax, task in zip(axes[0], tasks, strict=False):
        sub = table[table["task"] == task]
        for agent, g in sub.groupby("agent", sort=False):
            g = g.sort_values("steps")
            (handles[agent],) = ax.plot(g["steps"], g["mean"], marker="o", ms=3, label=agent,
                                        color=palette[agent])  # fmt: skip
            ax.fill_between(g["steps"], g["ci_low"], g["ci_high"], color=palette[agent],
                            alpha=0.15, lw=0)  # fmt: skip
        if log:
            ax.set_xscale("log")
        ax.set_title(task, fontsize=9)
        ax.set_xlabel("training steps")
    axes[0][0].set_ylabel(ylabel)
    fig.tight_layout()
    if handles:  # one legend of every agent, whichever panels it is in, above the panels
        labels = [a for a in palette if a in handles]
        ncol = min(len(labels), max(2, round(fig.get_figwidth() / 1.4)))  # rows, not overflow
        fig.legend([handles[a] for a in labels], labels, loc="lower center", ncol=ncol,
                   bbox_to_anchor=(0.5, 1.0), fontsize=8, frameon=False)  # fmt: skip
    return fig


def preset_choice_plot(table: pd.DataFrame):
    """The preset's re-choice (:func:`fml.experiment.studies.preset_rechoice`'s table): one
    panel per half, one row per candidate, best score first. Each task's normalised return is a
    dot (0: the faithful agent, 1: the goal), the score (their mean) a bar; the chosen candidate's
    bar is dark, a candidate that cannot be chosen (runs missing, or over the cost cap) is
    hatched and its label says why."""
    halves = list(dict.fromkeys(table["half"])) if len(table) else []
    if not halves:
        return nothing_yet("no half of the preset can be scored yet (no faithful runs)")
    fixed = {"half", "candidate", "score", "complete", "cost", "eligible", "chosen"}
    tasks = [c for c in table.columns if c not in fixed]
    colours = agent_palette(tasks)
    sizes = [int((table["half"] == h).sum()) for h in halves]
    fig, axes = plt.subplots(len(halves), 1, figsize=(7.5, 0.9 + 0.34 * sum(sizes) + 0.5 * len(halves)),
                             squeeze=False, gridspec_kw={"height_ratios": sizes})  # fmt: skip
    for ax, half in zip(axes[:, 0], halves, strict=True):
        sub = table[table["half"] == half].reset_index(drop=True)
        its = [t for t in tasks if sub[t].notna().any()]
        y = np.arange(len(sub))[::-1]
        for i, row in sub.iterrows():
            ok = bool(row["complete"]) and bool(row["eligible"])
            colour = "0.25" if row["chosen"] else ("0.75" if ok else "white")
            ax.barh(y[i], row["score"] if np.isfinite(row["score"]) else 0.0, height=0.6,
                    color=colour, edgecolor="0.5", hatch=None if ok else "///", zorder=1)  # fmt: skip
        for t in its:
            ax.scatter(sub[t], y, s=22, color=colours[t], label=t, zorder=3)
        names = []
        for _, row in sub.iterrows():
            why = [] if row["complete"] else ["runs missing"]
            if not row["eligible"]:
                why.append(f"cost {row['cost']:.1f}x")
            names.append(row["candidate"] + (f" ({', '.join(why)})" if why else ""))
        ax.set_yticks(y, names, fontsize=8)
        ax.axvline(0.0, color="0.3", lw=0.8)
        ax.axvline(1.0, color="0.3", lw=0.8, ls="--")
        chosen = sub.loc[sub["chosen"], "candidate"]
        state = f"chosen: {chosen.iloc[0]}" if len(chosen) else "no choice yet"
        ax.set_title(f"{half} half ({state})", fontsize=9)
        ax.legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    axes[-1, 0].set_xlabel("normalised evaluation return: 0 = the faithful agent, 1 = the goal "
                           "(bar: the mean over the half's tasks)", fontsize=8)  # fmt: skip
    fig.tight_layout()
    return fig
