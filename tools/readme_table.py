"""Write the README's Table II and sample-efficiency table from ``figures/table2.csv`` and
``figures/sample_efficiency.csv`` (made by ``make reproduce SCALE=paper``): compact rows between
the README's ``<!-- table2 -->`` / ``<!-- /table2 -->`` and ``<!-- efficiency -->`` /
``<!-- /efficiency -->`` markers. Run it after regenerating the paper-scale figures, so that the
README shows what the committed runs give:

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


def efficiency(path: Path = ROOT / "figures" / "sample_efficiency.csv") -> str:
    """The sample-efficiency table: each cell's mean return (Table II's metric) after each number
    of training steps, one column per checkpoint."""
    t = pd.read_csv(path)
    t["order"] = t["task"].map(lambda x: ORDER.index(x) if x in ORDER else len(ORDER))
    steps = sorted(set(t["steps"]))
    wide = t.pivot_table(index=["order", "task", "agent"], columns="steps", values="mean")
    runs = t.groupby(["task", "agent"])["runs"].max()
    head = " | ".join(f"{s // 1000}k" for s in steps)
    lines = [f"| task | agent | runs | {head} |", "|---|---|---|" + "---|" * len(steps)]
    for (_, task, agent), row in wide.sort_index().iterrows():
        cells = " | ".join(_num(row.get(s, float("nan"))) for s in steps)
        lines.append(f"| {task} | {agent} | {runs[(task, agent)]} | {cells} |")
    return "\n".join(lines)


def _fill(text: str, name: str, body: str) -> str:
    pattern = re.compile(rf"(<!-- {name} -->\n)(?:.*?\n)?(<!-- /{name} -->)", re.S)
    if not pattern.search(text):
        raise SystemExit(f"README.md has no <!-- {name} --> ... <!-- /{name} --> block")
    return pattern.sub(lambda m: m.group(1) + body + "\n" + m.group(2), text)


def main() -> int:
    readme = ROOT / "README.md"
    text = _fill(readme.read_text(), "table2", table())
    readme.write_text(_fill(text, "efficiency", efficiency()))
    print("README.md: Table II and the sample-efficiency table rewritten from figures/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
