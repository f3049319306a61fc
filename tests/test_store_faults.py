"""Faults around the results store: live writers' temporary files, claims, two sweeps on one
store, corrupt files, merging per-worker stores, a Dask worker killed in the middle of a run."""

import json
import os
import subprocess
import sys
import textwrap
import threading
import time

import pandas as pd
import pytest

from fml.experiment import checkpoint
from fml.experiment.store import HOST, ResultsStore
from fml.experiment.sweep import sweep

TINY_DFM = {"population": 8, "horizon": 4, "refit_interval": 200}


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_clean_partial_spares_a_live_writer_and_removes_a_dead_ones(tmp_path):
    store = ResultsStore(tmp_path)
    tmp_path.mkdir(exist_ok=True)
    live = tmp_path / f".tmp-{os.getpid()}@{HOST}--run-a.parquet"
    dead = tmp_path / f".tmp-{_dead_pid()}@{HOST}--run-b.parquet"
    old_style = tmp_path / f".tmp-{_dead_pid()}-run-c.parquet"  # written before hosts were named
    for p in (live, dead, old_style):
        p.write_bytes(b"partial")
    removed = store.clean_partial()
    assert sorted(removed) == sorted([dead, old_style]) and live.exists()


def test_claims_are_exclusive_and_a_dead_owners_claim_is_taken_over(tmp_path):
    store = ResultsStore(tmp_path)
    assert store.claim("r1") and store.claim("r1")  # re-entrant for its owner
    other = tmp_path / ".claims" / "r2.lock"
    other.parent.mkdir(parents=True, exist_ok=True)
    other.write_text(json.dumps({"host": HOST, "pid": os.getppid(), "since": time.time()}))
    assert not store.claim("r2"), "a live owner keeps its claim"
    other.write_text(json.dumps({"host": HOST, "pid": _dead_pid(), "since": time.time()}))
    assert store.claim("r2") and store.claim_owner("r2")["pid"] == os.getpid()
    store.release("r1")
    assert store.claim_owner("r1") is None


TWO_SWEEPS = textwrap.dedent(
    """
    import json, sys
    import fml
    from fml.experiment.sweep import sweep
    spec = {"tasks": ["CartPole-v1"], "agents": {"dfm": json.loads(sys.argv[2])},
            "seeds": [0, 1, 2, 3, 4, 5], "steps": 600, "store": sys.argv[1]}
    r = sweep(spec, n_jobs=1, progress=False)
    print(json.dumps({"ran": r.ran, "reused": r.reused, "elsewhere": r.elsewhere}))
    """
)


def test_two_sweeps_on_one_store_compute_each_run_once(tmp_path):
    store = tmp_path / "store"
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", TWO_SWEEPS, str(store), json.dumps(TINY_DFM)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )  # fmt: skip
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=600) for p in procs]
    assert all(p.returncode == 0 for p in procs), [e[-1500:] for _, e in outs]
    a, b = (json.loads(o.strip().splitlines()[-1]) for o, _ in outs)
    assert not set(a["ran"]) & set(b["ran"]), "a run was computed by both sweeps"
    assert len(set(a["ran"]) | set(b["ran"])) == 6
    st = ResultsStore(store)
    assert len(st.files()) == 6 and not list(store.glob(".tmp-*"))
    assert not list((store / ".claims").glob("*.lock")), "claims are released"
    runs = st.load()
    assert runs.groupby("run_id")["step"].max().eq(600).all()


def test_a_corrupt_file_is_reported_moved_aside_and_recomputed(tmp_path):
    spec = {"tasks": ["CartPole-v1"], "agents": {"random": {}}, "seeds": [0, 1], "steps": 300,
            "store": str(tmp_path / "s")}  # fmt: skip
    first = sweep(spec, n_jobs=1, progress=False)
    st = ResultsStore(tmp_path / "s")
    victim = st.file(first.ran[0])
    want = pd.read_parquet(victim)
    victim.write_bytes(victim.read_bytes()[:200])  # truncated
    with pytest.warns(UserWarning, match="unreadable"):
        assert st.status(first.ran[0]) == "corrupt"
    with pytest.warns(UserWarning, match="unreadable"):
        again = sweep(spec, n_jobs=1, progress=False)  # never crashes on it: computes it again
    assert again.ran == [first.ran[0]]
    pd.testing.assert_frame_equal(pd.read_parquet(victim), want)
    victim.write_bytes(victim.read_bytes()[:200])
    out = subprocess.run([sys.executable, "-m", "fml", "store", str(st.path), "--check"],
                         capture_output=True, text=True)  # fmt: skip
    assert out.returncode == 0 and "CORRUPT" in out.stdout and "1 corrupt" in out.stdout
    assert not victim.exists() and len(list((st.path / ".corrupt").iterdir())) == 1
    assert sweep(spec, n_jobs=1, progress=False).ran == [first.ran[0]]


def test_merge_keeps_identical_runs_once_and_refuses_conflicts(tmp_path):
    base = {"tasks": ["CartPole-v1"], "agents": {"random": {}}, "steps": 200}
    sweep({**base, "seeds": [0, 1], "store": str(tmp_path / "w1")}, n_jobs=1, progress=False)
    sweep({**base, "seeds": [1, 2], "store": str(tmp_path / "w2")}, n_jobs=1, progress=False)
    dest = ResultsStore(tmp_path / "all")
    done = dest.merge([tmp_path / "w1", tmp_path / "w2"])
    assert len(done["copied"]) == 3 and len(done["same"]) == 1 and len(dest.files()) == 3
    # a conflicting run: same id, other episodes
    w3 = ResultsStore(tmp_path / "w3")
    some = dest.files()[0]
    meta = ResultsStore.read_meta(some)
    episodes = pd.read_parquet(some).assign(**{"return": 0.0})
    w3.write(some.stem, episodes, meta)
    with pytest.raises(ValueError, match="conflicting"):
        dest.merge([tmp_path / "w3"])
    out = subprocess.run([sys.executable, "-m", "fml", "store", str(dest.path), "--merge",
                          str(tmp_path / "w3")], capture_output=True, text=True)  # fmt: skip
    assert out.returncode == 2 and "conflicting" in out.stderr


@pytest.mark.slow
def test_dask_worker_killed_mid_run_is_retried_from_its_checkpoint(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = {"tasks": ["CartPole-v1"], "agents": {"dfm": {}}, "seeds": [5], "steps": 2500}
    local = sweep({**spec, "store": str(tmp_path / "local")}, n_jobs=1, progress=False,
                  checkpoint_every=(0, 0.0))  # fmt: skip
    store = tmp_path / "dask"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:  # fmt: skip
        out: dict = {}
        th = threading.Thread(target=lambda: out.update(report=sweep(
            {**spec, "store": str(store)}, scheduler=cluster.scheduler_address, progress=False,
            checkpoint_every=(300, 300.0))))  # fmt: skip
        th.start()
        ck = store / ".checkpoints"
        for _ in range(6000):  # up to 5 minutes for the first checkpoint
            if list(ck.glob("*/checkpoint-*.pkl")) or not th.is_alive():
                break
            time.sleep(0.05)
        steps = [checkpoint.checkpoint_step(p) for p in ck.glob("*/checkpoint-*.pkl")]
        assert steps and max(steps) < 2500, "the run must be killed in the middle"
        (pid,) = client.run(os.getpid).values()
        os.kill(pid, 9)  # the worker dies mid-run; its nanny starts a new one
        th.join(timeout=600)
    report = out["report"]
    assert report.ok and len(report.ran) == 1
    meta = ResultsStore.read_meta(ResultsStore(store).file(report.ran[0]))
    assert meta["timings"].get("resumed_from_seconds", 0) > 0, "retried from its checkpoint"
    pd.testing.assert_frame_equal(report.episodes(), local.episodes())
