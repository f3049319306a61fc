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
