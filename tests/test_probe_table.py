"""tools/probe_table.py scores a probe the way Table II scores its cells: on the committed CEM
probe (the original's double softmax) it gives docs/results.md's rows, and its row for the
defaults is Table II's own (notebook 03's computation on the committed paper-scale runs)."""

import runpy
import sys
from pathlib import Path

from fml.analysis import tables
from fml.experiment.store import ResultsStore
from fml.reference import original_episodes

TOP = Path(__file__).resolve().parents[1]


def test_probe_table_scores_the_cem_probe_as_table2(monkeypatch, capsys):
    argv = ["probe_table.py", str(TOP / "results/paper-probes"), "--agent", "cem",
            "--task", "CartPole-v1"]  # fmt: skip
    monkeypatch.setattr(sys, "argv", argv)
    runpy.run_path(str(TOP / "tools/probe_table.py"), run_name="__main__")
    rows = [r for r in capsys.readouterr().out.splitlines() if r.startswith("| CartPole-v1")]
    assert len(rows) == 2
    default, quirk = ([c.strip() for c in r.strip("|").split("|")] for r in rows)
    t2 = tables.reproduction_table(
        ResultsStore(TOP / "results/paper").load(),
        original_episodes(drop_duplicates=True),
        n_boot=10_000,
    ).set_index(["task", "agent"])
    cell = t2.loc[("CartPole-v1", "cem")]
    assert default[1] == "Table II (ours, defaults)" and default[-1] == cell["verdict"]
    assert default[3].startswith(f"{cell['last10_mean']:.1f} ({cell['ci_low']:.1f} ..")
    assert default[6].startswith(f"{cell['diff']:.1f} ({cell['diff_ci_low']:.1f} ..")
    assert quirk[1] == "double_softmax: True" and quirk[2] == "5"
    assert quirk[3] == "42.9 (40.4 .. 44.3)" and quirk[-1] == "reproduced"
