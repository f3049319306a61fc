"""The results store: one parquet file per run, episodes and metadata together, written atomically.

A run's file ``<store>/<run_id>.parquet`` holds its episode table (see
:data:`fml.experiment.train.EPISODE_COLUMNS`) and, in the parquet schema metadata under ``fml``, a
JSON record: the full config, its identity payload and hash, seed, steps, status (``ok`` or
``failed``, with the traceback), wall time and its split, package versions, git commit, the
lock's hash and the CPU. A failed run's file has an empty episode table.

What enters a run's identity (the hash in its id) is defined in :mod:`fml.experiment.identity`:
task, agent, steps and the result-affecting config — never implementation choices (builders,
kernels, thread counts) nor provenance (versions, commit). See ``docs/reproducibility.md``.

Files are written to a temporary name in the same folder and renamed into place, so a killed
process never leaves a torn ``.parquet`` file; stray temporary files are removed on the next open.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from fml.experiment.train import EPISODE_COLUMNS

META_KEY = b"fml"
TMP_PREFIX = ".tmp-"


class ResultsStore:
    """A folder of run files. ``path`` is created on first write."""

    def __init__(self, path: str | Path):
        self.path = Path(path)

    # -- writing ---------------------------------------------------------------------------------
    def file(self, run_id: str) -> Path:
        return self.path / f"{run_id}.parquet"

    def write(self, run_id: str, episodes: pd.DataFrame, meta: dict[str, Any]) -> Path:
        """Atomically write one run's episodes and metadata; returns the file's path."""
        self.path.mkdir(parents=True, exist_ok=True)
        table = pa.Table.from_pandas(episodes.reset_index(drop=True), preserve_index=False)
        schema_meta = dict(table.schema.metadata or {})
        schema_meta[META_KEY] = json.dumps(meta, default=str).encode()
        table = table.replace_schema_metadata(schema_meta)
        final = self.file(run_id)
        tmp = self.path / f"{TMP_PREFIX}{os.getpid()}-{run_id}.parquet"
        pq.write_table(table, tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, final)
        return final

    def clean_partial(self) -> list[Path]:
        """Remove temporary files left by a killed writer; returns what was removed."""
        removed = []
        if self.path.exists():
            for p in self.path.glob(f"{TMP_PREFIX}*"):
                p.unlink(missing_ok=True)
                removed.append(p)
        return removed

    # -- reading ---------------------------------------------------------------------------------
    def files(self) -> list[Path]:
        if not self.path.exists():
            return []
        return sorted(p for p in self.path.glob("*.parquet") if not p.name.startswith("."))

    @staticmethod
    def read_meta(path: Path) -> dict[str, Any]:
        meta = pq.read_schema(path).metadata or {}
        return json.loads(meta[META_KEY])

    def index(self) -> pd.DataFrame:
        """One row per stored run: run_id, task, agent, seed, steps, config_hash, status, wall."""
        rows = []
        for p in self.files():
            m = self.read_meta(p)
            rows.append({
                "run_id": p.stem, "task": m.get("task"), "agent": m.get("agent"),
                "seed": m.get("seed"), "steps": m.get("steps"),
                "config_hash": m.get("config_hash"), "status": m.get("status"),
                "episodes": m.get("episodes"), "wall_s": m.get("wall_seconds"),
                "created": m.get("created"),
            })  # fmt: skip
        cols = ["run_id", "task", "agent", "seed", "steps", "config_hash", "status", "episodes",
                "wall_s", "created"]  # fmt: skip
        return pd.DataFrame(rows, columns=cols)

    def status(self, run_id: str) -> str | None:
        """``"ok"``, ``"failed"`` or None when the run is not stored."""
        p = self.file(run_id)
        if not p.exists():
            return None
        return self.read_meta(p).get("status")

    def load(self, run_ids: list[str] | None = None) -> pd.DataFrame:
        """All successful runs' episodes as one tidy table (plus ``config_hash`` and ``run_id``)."""
        tables = []
        wanted = None if run_ids is None else set(run_ids)
        for p in self.files():
            if wanted is not None and p.stem not in wanted:
                continue
            meta = self.read_meta(p)
            if meta.get("status") != "ok":
                continue
            df = pq.read_table(p).to_pandas()
            df["config_hash"] = meta.get("config_hash")
            df["run_id"] = p.stem
            tables.append(df)
        if not tables:
            return pd.DataFrame(columns=EPISODE_COLUMNS + ["config_hash", "run_id"])
        return pd.concat(tables, ignore_index=True)
