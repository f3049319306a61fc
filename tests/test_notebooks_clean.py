"""Notebooks are committed without outputs; executed copies are build products."""

import json
from pathlib import Path

import pytest

from fml.paths import NOTEBOOKS_DIR


def dirty_cells(path: Path) -> list[int]:
    """Indices of code cells that carry outputs or an execution count."""
    nb = json.loads(Path(path).read_text())
    return [
        i
        for i, cell in enumerate(nb.get("cells", []))
        if cell.get("cell_type") == "code" and (cell.get("outputs") or cell.get("execution_count"))
    ]


def committed_notebooks() -> list[Path]:
    return sorted(p for p in NOTEBOOKS_DIR.glob("*.ipynb"))


@pytest.mark.parametrize("path", committed_notebooks(), ids=lambda p: p.name)
def test_notebook_is_committed_without_outputs(path):
    assert dirty_cells(path) == [], f"{path.name} has outputs; clear them before committing"


def test_the_check_catches_a_notebook_with_outputs(tmp_path):
    nb = {
        "cells": [
            {"cell_type": "markdown", "source": "# t", "metadata": {}},
            {"cell_type": "code", "source": "1", "outputs": [], "execution_count": None, "metadata": {}},
            {"cell_type": "code", "source": "2", "execution_count": 3, "metadata": {},
             "outputs": [{"output_type": "execute_result", "data": {"text/plain": "2"}}]},
        ],
        "metadata": {}, "nbformat": 4, "nbformat_minor": 5,
    }  # fmt: skip
    p = tmp_path / "dirty.ipynb"
    p.write_text(json.dumps(nb))
    assert dirty_cells(p) == [2]


# -- teaching material: every notebook explains, says what to expect, and invites changes ----------

TEACHING = (
    "00_quickstart",
    "01_model_accuracy",
    "02_planner_comparison",
    "03_benchmark",
    "04_beyond_the_paper",
    "05_build_it_yourself",
)


def _cells(name: str) -> list[dict]:
    return json.loads((NOTEBOOKS_DIR / f"{name}.ipynb").read_text())["cells"]


def _text(cell: dict) -> str:
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else src


@pytest.mark.parametrize("name", TEACHING)
def test_notebook_says_what_you_should_see_with_numbers_and_invites_changes(name):
    cells = _cells(name)
    prose = [_text(c) for c in cells if c["cell_type"] == "markdown"]
    words = sum(len(p.split()) for p in prose)
    assert words >= 600, f"{name}: {words} words of prose"
    seen = [p for p in prose if "What you should see" in p]
    assert len(seen) >= 2, f"{name}: {len(seen)} 'What you should see' passages"
    # every such passage names a number from the default run (or the literal output to expect),
    # and no placeholder is left
    for p in seen:
        assert any(ch.isdigit() for ch in p) or "`" in p, p[:120]
    assert not any("_SENTENCE" in p or "TODO" in p for p in prose)
    # a "Try this" section with at least two code cells after it, each under its own question
    start = next(i for i, c in enumerate(cells) if c["cell_type"] == "markdown"
                 and "## Try this" in _text(c))  # fmt: skip
    # code cells after it (they run in the smoke test), or, where the agent is written in the
    # cells above (05), one-line edits listed in it
    tries = [c for c in cells[start:] if c["cell_type"] == "code"]
    edits = [ln for ln in _text(cells[start]).splitlines() if ln.startswith("- `")]
    assert len(tries) + len(edits) >= 2, f"{name}: {len(tries)} try-this cells, {len(edits)} edits"


def test_notebooks_name_the_project_kernel():
    for path in committed_notebooks():
        spec = json.loads(path.read_text())["metadata"]["kernelspec"]
        assert spec["name"] == "fml", f"{path.name}: kernel {spec['name']!r}"
