"""Write the README's interim Table II from ``figures/table2.csv`` (made by
``make reproduce SCALE=paper``): one compact row per cell, between the README's
``<!-- table2 -->`` and ``<!-- /table2 -->`` markers. Run it after regenerating the paper-scale
figures, so that the README shows what the committed runs give:

    .venv/bin/python tools/readme_table.py
"""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
ORDER = ["CartPole-v1", "fml/AcrobotHeight-v1", "LunarLander-v3", "Pendulum-v1", "Swimmer-v5"]


def _num(x: float) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.1f}"


def _with_ci(mean: float, lo: float, hi: float, runs: int) -> str:
    if runs < 2 or math.isnan(lo):
        return _num(mean)
    return f"{_num(mean)} ({_num(lo)}..{_num(hi)})"


def table(path: Path = ROOT / "figures" / "table2.csv") -> str:
    """The compact Markdown table of Table II's cells."""
    t = pd.read_csv(path)
    t["order"] = t["task"].map(lambda x: ORDER.index(x) if x in ORDER else len(ORDER))
    lines = [
        "| task | agent | runs | ours: last-10 mean (95% CI) | paper | the original's runs (95% CI) "
        "| ours − original (95% CI) | verdict |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in t.sort_values(["order", "agent"]).itertuples():
        both = min(r.runs, r.orig_runs)
        lines.append(
            f"| {r.task} | {r.agent} | {r.runs} | {_with_ci(r.last10_mean, r.ci_low, r.ci_high, r.runs)} "
            f"| {_num(r.paper)} | {_with_ci(r.orig_mean, r.orig_ci_low, r.orig_ci_high, r.orig_runs)} "
            f"| {_with_ci(r.diff, r.diff_ci_low, r.diff_ci_high, both)} | {r.verdict} |"
        )
    return "\n".join(lines)


def main() -> int:
    readme = ROOT / "README.md"
    text = readme.read_text()
    pattern = re.compile(r"(<!-- table2 -->\n)(?:.*?\n)?(<!-- /table2 -->)", re.S)
    if not pattern.search(text):
        print("README.md has no <!-- table2 --> ... <!-- /table2 --> block", file=sys.stderr)
        return 1
    readme.write_text(pattern.sub(lambda m: m.group(1) + table() + "\n" + m.group(2), text))
    print("README.md: Table II rewritten from figures/table2.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
