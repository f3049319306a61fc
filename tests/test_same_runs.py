"""tools/same_runs.py replays the beginnings of stored runs with this checkout's code: a run this
code made is identical, and a stored run whose episodes differ is reported and fails it."""

import json
import runpy
import sys
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from fml.experiment.sweep import sweep

TOP = Path(__file__).resolve().parents[1]


def _main(monkeypatch, *args: str) -> int:
    monkeypatch.setattr(sys, "argv", ["same_runs.py", *args])
    with pytest.raises(SystemExit) as exc:
        runpy.run_path(str(TOP / "tools/same_runs.py"), run_name="__main__")
    return exc.value.code


def test_same_runs_finds_a_stored_run_identical_and_a_changed_one_different(
    tmp_path, monkeypatch, capsys
):
    store = tmp_path / "store"
    spec = {"tasks": ["CartPole-v1"], "agents": {"dfm": {"value": "fitted", "value_interval": 100}},
            "seeds": [3], "steps": 400, "store": str(store)}  # fmt: skip
    sweep(spec, n_jobs=1, progress=False)
    (path,) = store.glob("*.parquet")
    assert _main(monkeypatch, str(store), "--tasks", "CartPole-v1", "--steps", "300") == 0
    out = capsys.readouterr().out
    assert "episodes identical" in out and out.rstrip().endswith("1 runs compared, 0 different")
    table = pq.read_table(path)
    episodes = table.to_pandas()
    episodes.loc[1, "return"] += 1.0  # an episode the code no longer plays
    changed = pa.Table.from_pandas(episodes, preserve_index=False)
    meta = json.loads(table.schema.metadata[b"fml"])
    pq.write_table(changed.replace_schema_metadata({b"fml": json.dumps(meta).encode()}), path)
    assert _main(monkeypatch, str(store), "--tasks", "CartPole-v1", "--steps", "300") == 1
    assert "DIFFERENT" in capsys.readouterr().out


def test_same_runs_refuses_a_missing_store(tmp_path, monkeypatch):
    assert _main(monkeypatch, str(tmp_path / "nowhere")) == 2
