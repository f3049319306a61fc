"""The results store: one parquet file per run, episodes and metadata together, written atomically.

A run's file ``<store>/<run_id>.parquet`` holds its episode table (see
:data:`fml.experiment.train.EPISODE_COLUMNS`) and, in the parquet schema metadata under ``fml``, a
JSON record: the full config, its identity payload and hash, seed, steps, status (``ok`` or
``failed``, with the traceback), wall time and its split, package versions, git commit, the
lock's hash and the CPU. A failed run's file has an empty episode table.

What enters a run's identity (the hash in its id) is defined in :mod:`fml.experiment.identity`:
task, agent, steps and the result-affecting config — never implementation choices (builders,
kernels, thread counts) nor provenance (versions, commit). See ``docs/reproducibility.md``.

Files are written to a temporary name in the same folder (``.tmp-<pid>@<host>--<name>``) and
renamed into place, so a killed process never leaves a torn ``.parquet`` file; a sweep removes
only the temporary files whose writer is gone (this host, process not alive), never those of a
sweep still writing. A run being computed is *claimed* (``.claims/<run_id>.lock``, created
exclusively, holding the owner's host and pid), so two sweeps on one store never compute a run
twice; a claim whose owner is gone is taken over. A file that cannot be read (corrupt, truncated)
is reported by :meth:`ResultsStore.check`, moved aside to ``.corrupt/``, and computed again.
"""

from __future__ import annotations

import json
import os
import socket
import time
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from fml.experiment.train import empty_episodes

META_KEY = b"fml"
TMP_PREFIX = ".tmp-"
HOST = socket.gethostname()
OTHER_HOST_STALE_SECONDS = 48 * 3600.0
"""A claim or temporary file of another host counts as abandoned after this long."""


def short_commit(commit: str | None) -> str:
    """A stored run's commit, shortened: 9 hex digits, ``-dirty`` kept."""
    c = str(commit or "")
    return c[:9] + ("-dirty" if c.endswith("-dirty") else "")


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _owner_gone(host: str, pid: int, age_seconds: float) -> bool:
    if host == HOST:
        return not pid_alive(pid)
    return age_seconds > OTHER_HOST_STALE_SECONDS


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
        tmp = self.path / f"{TMP_PREFIX}{os.getpid()}@{HOST}--{run_id}.parquet"
        pq.write_table(table, tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, final)
        return final

    def clean_partial(self) -> list[Path]:
        """Remove temporary files left by a writer that is gone (never those of a live one);
        returns what was removed."""
        removed = []
        if self.path.exists():
            for p in self.path.glob(f"{TMP_PREFIX}*"):
                owner = p.name[len(TMP_PREFIX) :].split("--", 1)[0]
                pid_text, _, host = owner.partition("@")
                try:
                    pid = int(pid_text if host else owner.split("-", 1)[0])
                except ValueError:
                    continue
                try:
                    age = time.time() - p.stat().st_mtime
                except FileNotFoundError:
                    continue  # renamed into place meanwhile
                if _owner_gone(host or HOST, pid, age):
                    p.unlink(missing_ok=True)
                    removed.append(p)
        return removed

    # -- claims: one computer of each run --------------------------------------------------------
    def _claim_file(self, run_id: str) -> Path:
        return self.path / ".claims" / f"{run_id}.lock"

    def claim(self, run_id: str) -> bool:
        """Claim ``run_id`` for this process (exclusive create); take over a claim whose owner is
        gone. False when a live owner holds it."""
        f = self._claim_file(run_id)
        f.parent.mkdir(parents=True, exist_ok=True)
        me = {"host": HOST, "pid": os.getpid(), "since": time.time()}
        for _ in range(2):
            try:
                fd = os.open(f, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                owner = self.claim_owner(run_id)
                if owner is None:
                    continue  # released meanwhile, or unreadable: try again
                if owner.get("host") == HOST and owner.get("pid") == os.getpid():
                    return True
                age = time.time() - float(owner.get("since", 0))
                if not _owner_gone(str(owner.get("host")), int(owner.get("pid", -1)), age):
                    return False
                # the owner is gone: take over atomically, then check we won
                tmp = f.with_name(f".{f.name}.{os.getpid()}")
                tmp.write_text(json.dumps(me))
                os.replace(tmp, f)
                won = self.claim_owner(run_id)
                return bool(won and won.get("pid") == me["pid"] and won.get("host") == HOST)
            with os.fdopen(fd, "w") as fh:
                fh.write(json.dumps(me))
            return True
        return False

    def claim_owner(self, run_id: str) -> dict[str, Any] | None:
        try:
            return json.loads(self._claim_file(run_id).read_text())
        except (FileNotFoundError, ValueError):
            return None

    def release(self, run_id: str) -> None:
        """Drop this process's claim on ``run_id`` (not another's)."""
        owner = self.claim_owner(run_id)
        if owner and owner.get("host") == HOST and owner.get("pid") == os.getpid():
            self._claim_file(run_id).unlink(missing_ok=True)

    # -- merging per-worker stores --------------------------------------------------------------
    def merge(self, sources: list[str | Path]) -> dict[str, list[str]]:
        """Copy every run of the ``sources`` stores into this one. A run already here (or in
        two sources) with identical episodes is kept once; with different episodes it is a
        conflict, and nothing is copied: :class:`ValueError` lists them. Returns the run ids
        ``copied`` and ``same``."""
        import shutil

        chosen: dict[str, Path] = {p.stem: p for p in self.files()}
        plan: dict[str, Path] = {}
        same, conflicts = [], []
        for src in sources:
            for p in ResultsStore(src).files():
                have = chosen.get(p.stem)
                if have is None:
                    chosen[p.stem] = plan[p.stem] = p
                elif _same_run(have, p):
                    same.append(p.stem)
                else:
                    conflicts.append(f"{p.stem} ({have} vs {p})")
        if conflicts:
            raise ValueError("conflicting runs (same id, different episodes); nothing merged:\n  "
                             + "\n  ".join(conflicts))  # fmt: skip
        self.path.mkdir(parents=True, exist_ok=True)
        for run_id, p in plan.items():
            tmp = self.path / f"{TMP_PREFIX}{os.getpid()}@{HOST}--{run_id}.parquet"
            shutil.copyfile(p, tmp)
            os.replace(tmp, self.file(run_id))
        return {"copied": sorted(plan), "same": sorted(set(same))}

    # -- corrupt files ---------------------------------------------------------------------------
    def check(self, move: bool = True) -> list[tuple[Path, str]]:
        """Read every run file whole; return ``(path, error)`` for each that cannot be read, and
        (``move``) move it to ``<store>/.corrupt/`` so that the next sweep computes it again."""
        bad = []
        for p in self.files():
            try:
                meta = self.read_meta(p)
                table = pq.read_table(p)
                if meta.get("status") == "ok" and table.num_rows != meta.get("episodes"):
                    raise ValueError(f"{table.num_rows} episodes, its metadata says "
                                     f"{meta.get('episodes')}")  # fmt: skip
            except Exception as exc:  # noqa: BLE001 (any failure to read is corruption here)
                bad.append((p, f"{type(exc).__name__}: {exc}"))
        if move and bad:
            aside = self.path / ".corrupt"
            aside.mkdir(exist_ok=True)
            for p, _ in bad:
                os.replace(p, aside / f"{p.name}.{int(time.time())}")
        return bad

    # -- reading ---------------------------------------------------------------------------------
    def files(self) -> list[Path]:
        if not self.path.exists():
            return []
        return sorted(p for p in self.path.glob("*.parquet") if not p.name.startswith("."))

    @staticmethod
    def read_meta(path: Path) -> dict[str, Any]:
        meta = pq.read_schema(path).metadata or {}
        return json.loads(meta[META_KEY])

    def _meta_or_warn(self, p: Path) -> dict[str, Any] | None:
        try:
            return self.read_meta(p)
        except Exception as exc:  # noqa: BLE001
            warnings.warn(f"{p}: unreadable ({type(exc).__name__}: {exc}); skipped — "
                          f"`python -m fml store {self.path} --check` moves it aside",
                          stacklevel=3)  # fmt: skip
            return None

    def index(self) -> pd.DataFrame:
        """One row per stored run: run_id, task, agent, seed, steps, config_hash, status, wall,
        its full config (a dict; None where the run has none) (unreadable files are skipped
        with a warning)."""
        rows = []
        for p in self.files():
            m = self._meta_or_warn(p)
            if m is None:
                continue
            rows.append({
                "run_id": p.stem, "task": m.get("task"), "agent": m.get("agent"),
                "seed": m.get("seed"), "steps": m.get("steps"),
                "config_hash": m.get("config_hash"), "status": m.get("status"),
                "episodes": m.get("episodes"), "wall_s": m.get("wall_seconds"),
                "created": m.get("created"), "config": m.get("config"),
            })  # fmt: skip
        cols = ["run_id", "task", "agent", "seed", "steps", "config_hash", "status", "episodes",
                "wall_s", "created", "config"]  # fmt: skip
        return pd.DataFrame(rows, columns=cols)

    def status(self, run_id: str) -> str | None:
        """``"ok"``, ``"failed"``, ``"corrupt"`` (unreadable: computed again) or None when the
        run is not stored."""
        p = self.file(run_id)
        if not p.exists():
            return None
        meta = self._meta_or_warn(p)
        return "corrupt" if meta is None else meta.get("status")

    def _ok_runs(self, run_ids: list[str] | None) -> Iterator[tuple[Path, dict[str, Any]]]:
        """``(file, metadata)`` of every successful stored run (of ``run_ids``, if given)."""
        wanted = None if run_ids is None else set(run_ids)
        for p in self.files():
            if wanted is not None and p.stem not in wanted:
                continue
            meta = self._meta_or_warn(p)
            if meta is not None and meta.get("status") == "ok":
                yield p, meta

    def load(self, run_ids: list[str] | None = None) -> pd.DataFrame:
        """All successful runs' episodes as one tidy table (plus ``config_hash``, ``run_id`` and the
        short ``git_commit`` the run was made from)."""
        tables = []
        for p, meta in self._ok_runs(run_ids):
            try:
                df = pq.read_table(p).to_pandas()
            except Exception as exc:  # noqa: BLE001
                warnings.warn(f"{p}: unreadable episodes ({exc}); skipped", stacklevel=2)
                continue
            df["config_hash"] = meta.get("config_hash")
            df["run_id"] = p.stem
            df["git_commit"] = short_commit(meta.get("git_commit"))
            tables.append(df)
        if not tables:
            return empty_episodes(["config_hash", "run_id", "git_commit"])
        return pd.concat(tables, ignore_index=True)

    def load_swaps(self, run_ids: list[str] | None = None) -> pd.DataFrame:
        """The swapped evaluations (``evaluate.swaps``: :mod:`fml.experiment.shortfall`) of every
        successful run that has them, one table (:data:`fml.experiment.evaluation.SWAP_COLUMNS`
        plus ``run_id``); kept in each run's metadata (``swaps``)."""
        from fml.experiment.evaluation import SWAP_COLUMNS, Evaluator

        return self._meta_rows("swaps", Evaluator.swap_table, SWAP_COLUMNS, run_ids)

    def load_evaluations(self, run_ids: list[str] | None = None) -> pd.DataFrame:
        """The evaluation episodes of every successful run that has them, one tidy table
        (:data:`fml.experiment.evaluation.COLUMNS` plus ``run_id``); kept in each run's
        metadata (``evaluations``)."""
        from fml.experiment.evaluation import COLUMNS, Evaluator

        return self._meta_rows("evaluations", Evaluator.table, COLUMNS, run_ids)

    def _meta_rows(self, key: str, table: Any, columns: list[str],
                   run_ids: list[str] | None) -> pd.DataFrame:  # fmt: skip
        """The rows kept under ``key`` in the successful runs' metadata, as one table
        (``table(rows)`` per run, plus ``run_id``; ``columns`` when there are none)."""
        tables = []
        for p, meta in self._ok_runs(run_ids):
            if meta.get(key):
                df = table(meta[key])
                df["run_id"] = p.stem
                tables.append(df)
        if not tables:
            return pd.DataFrame(columns=columns + ["run_id"])
        return pd.concat(tables, ignore_index=True)


def _same_run(a: Path, b: Path) -> bool:
    """Two files of one run id hold the same result: same status and identical episodes."""
    ma, mb = ResultsStore.read_meta(a), ResultsStore.read_meta(b)
    if ma.get("status") != mb.get("status"):
        return False
    return pq.read_table(a).equals(pq.read_table(b))
