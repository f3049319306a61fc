"""Score a probe store against the original's runs, one row per task, agent and variant.

A probe (e.g. params/sweeps/paper-cem-quirk.yaml, paper-sarsa-quirks.yaml) runs an agent with
one of the original's details switched on, into results/paper-probes/. This prints, per variant
(the settings in which it differs from the agent's defaults): runs, our last-10 mean with its 95%
bootstrap CI, the per-seed scores, the original's runs' mean, the difference ours - original with
its CI and Table II's verdict, each computed by Table II's own code with the variant's runs in
the cell's place among the paper-scale runs (so the margin and bootstrap are Table II's), plus
the paper-scale cell itself. A markdown table, ready for docs/results.md.

    .venv/bin/python tools/probe_table.py [STORE] [--agent sarsa] [--task LunarLander-v3]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq

from fml.analysis import tables
from fml.analysis.metrics import run_scores
from fml.experiment.store import ResultsStore
from fml.reference import original_episodes

TOP = Path(__file__).resolve().parents[1]
N_BOOT = 10_000
"""Bootstrap resamples, as notebook 03 at paper scale (its ``n_boot`` x 10)."""


def identity_config(store: Path, task: str, agent: str, config_hash: str = "*") -> dict:
    """The identity config (what enters the run id) of one stored run of the cell."""
    name = f"{task.replace('/', '-')}__{agent}__{config_hash}__s*.parquet"
    f = next(store.glob(name))
    return json.loads(pq.read_schema(f).metadata[b"fml"])["identity"]["config"]


def variant_label(ident: dict, default: dict) -> str:
    """The settings in which a variant's identity differs from the paper-scale cell's."""
    keys = [k for k in ident if default.get(k) != ident[k]]
    return ", ".join(f"{k}: {ident[k]}" for k in keys) or "defaults"


def fmt(x: float) -> str:
    return f"{x:.1f}".replace("-", "−")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store", nargs="?", default=str(TOP / "results/paper-probes"))
    ap.add_argument("--agent", default="sarsa")
    ap.add_argument("--task", default=None)
    args = ap.parse_args()
    store = Path(args.store)
    eps = ResultsStore(store).load()
    eps = eps[eps["agent"] == args.agent]
    if args.task:
        eps = eps[eps["task"] == args.task]
    paper = ResultsStore(TOP / "results/paper").load()
    original = original_episodes(drop_duplicates=True)
    print("| task | variant | runs | last-10 mean (95% CI) | per seed | the original's runs "
          "| ours − original (95% CI) | verdict |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    for task in sorted(eps["task"].unique()):
        cell = (paper.task == task) & (paper.agent == args.agent)
        default = identity_config(TOP / "results/paper", task, args.agent)
        groups = [("Table II (ours, defaults)", paper[cell])]
        for h, g in eps[eps.task == task].groupby("config_hash", sort=False):
            groups.append((variant_label(identity_config(store, task, args.agent, h), default), g))
        for label, g in groups:
            # the variant in the cell's place among every paper-scale run: Table II's own
            # computation (margin from the task's best agent, bootstrap as notebook 03's)
            both = pd.concat([paper[~cell], g[paper.columns]], ignore_index=True)
            t = tables.reproduction_table(both, original, n_boot=N_BOOT)
            r = t[(t.task == task) & (t.agent == args.agent)].iloc[0]
            s = run_scores(g, n=10).droplevel(["task", "agent"]).sort_index()
            seeds = ", ".join(fmt(x) for x in s.to_numpy())
            print(f"| {task} | {label} | {r.runs} | {fmt(r.last10_mean)} ({fmt(r.ci_low)} .. "
                  f"{fmt(r.ci_high)}) | {seeds} | {fmt(r.orig_mean)} | {fmt(r['diff'])} "
                  f"({fmt(r.diff_ci_low)} .. {fmt(r.diff_ci_high)}) | {r.verdict} |")  # fmt: skip
        margin = r.margin
    print(f"\n(margin {margin:.1f}; {len(eps)} probe episodes from {store})")


if __name__ == "__main__":
    main()
