"""Sweeps and the results store: resume, kill safety, failures, Dask, validation."""

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from fml.experiment import ResultsStore, load_sweep, sweep
from fml.settings import ConfigError

TINY_DFM = {"population": 8, "horizon": 4, "refit_interval": 200}


def _file(tmp_path, data, name="sweep.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_sweep_stores_runs_and_resumes_without_recomputing(tmp_path):
    spec = {"tasks": ["CartPole-v1"], "agents": {"random": {}, "dfm": TINY_DFM},
            "seeds": [0, 1], "steps": 300, "store": str(tmp_path / "store")}  # fmt: skip
    first = sweep(spec, n_jobs=1, progress=False)
    assert first.ok and len(first.ran) == 4 and not first.reused
    store = ResultsStore(tmp_path / "store")
    digests = {p.name: _digest(p) for p in store.files()}
    again = sweep(spec, n_jobs=1, progress=False)
    assert not again.ran and sorted(again.reused) == sorted(first.ran)
    assert {p.name: _digest(p) for p in store.files()} == digests
    # a config change is a new hash, never a silent reuse
    spec["agents"] = {"dfm": {**TINY_DFM, "horizon": 5}}
    changed = sweep(spec, n_jobs=1, progress=False)
    assert len(changed.ran) == 2 and not changed.reused
    table = store.load()
    assert set(table["agent"]) == {"random", "dfm"} and table["config_hash"].nunique() == 3
    idx = store.index()
    assert (idx["status"] == "ok").all() and len(idx) == 6


def test_failed_run_is_recorded_with_traceback_and_others_finish(tmp_path):
    spec = {"tasks": ["CartPole-v1"], "seeds": [0], "steps": 300, "store": str(tmp_path / "s"),
            "agents": {"random": {}, "dfm": [TINY_DFM, {**TINY_DFM, "regressor_params": {"max_depth": 0}}]}}  # fmt: skip
    report = sweep(spec, n_jobs=1, progress=False)
    assert len(report.failed) == 1 and len(report.ran) == 3
    (failed_id,) = report.failed
    store = ResultsStore(tmp_path / "s")
    meta = store.read_meta(store.file(failed_id))
    assert meta["status"] == "failed" and "Traceback" in meta["traceback"]
    assert "max_depth" in meta["traceback"]
    assert "FAILED" in report.summary() and failed_id in report.summary()
    assert len(store.load()["run_id"].unique()) == 2
    # the CLI exits non-zero when a run failed
    p = subprocess.run([sys.executable, "-m", "fml", "sweep", str(_file(tmp_path, spec)), "--quiet",
                        "--n-jobs", "1"], capture_output=True, text=True, timeout=300)  # fmt: skip
    assert p.returncode == 1 and "FAILED" in p.stdout


@pytest.mark.slow
def test_killed_sweep_resumes_and_keeps_finished_runs(tmp_path):
    store_dir = tmp_path / "store"
    spec = {"tasks": ["CartPole-v1"], "agents": {"dfm": {**TINY_DFM, "refit_interval": 100}},
            "seeds": list(range(8)), "steps": 1500, "store": str(store_dir)}  # fmt: skip
    path = _file(tmp_path, spec)
    proc = subprocess.Popen([sys.executable, "-m", "fml", "sweep", str(path), "--n-jobs", "1",
                             "--quiet"], start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)  # fmt: skip
    store = ResultsStore(store_dir)
    for _ in range(4800):  # poll for up to 4 minutes
        if len(store.files()) >= 2 or proc.poll() is not None:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {p.name: _digest(p) for p in store.files()}
    assert 2 <= len(before) < 8, before
    for p in store.files():  # every file left is whole and readable
        assert ResultsStore.read_meta(p)["status"] == "ok"
    report = sweep(path, n_jobs=1, progress=False)
    assert sorted(f"{r}.parquet" for r in report.reused) == sorted(before)
    assert len(report.ran) == 8 - len(before)
    after = {p.name: _digest(p) for p in store.files()}
    assert len(after) == 8 and all(after[k] == v for k, v in before.items())
    assert not list(store_dir.glob(".tmp-*"))


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_tables_as_local(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = {"tasks": ["CartPole-v1", "Pendulum-v1"], "agents": {"random": {}, "dfm": TINY_DFM},
            "seeds": [0, 1], "steps": 250}  # fmt: skip
    local = sweep({**spec, "store": str(tmp_path / "local")}, n_jobs=1, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:  # fmt: skip
        remote = sweep({**spec, "store": str(tmp_path / "dask")}, scheduler=cluster.scheduler_address,
                       progress=False)  # fmt: skip
    assert local.ok and remote.ok and len(remote.ran) == 8
    key = ["run_id", "episode"]
    a = local.episodes().sort_values(key).reset_index(drop=True)
    b = remote.episodes().sort_values(key).reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b)


@pytest.mark.parametrize(
    "change, needle",
    [
        ({"taks": ["CartPole-v1"]}, "taks"),
        ({"tasks": ["CartPoel-v1"]}, "CartPoel-v1"),
        ({"tasks": "CartPole-v1"}, "tasks"),
        ({"agents": {"dqm": {}}}, "dqm"),
        ({"agents": {"dfm": {"horizn": 3}}}, "horizn"),
        ({"agents": {"dfm": [{"horizon": "x"}]}}, "horizon"),
        ({"seeds": [0, -1]}, "seeds"),
        ({"seeds": 3}, "seeds"),
        ({"steps": -10}, "steps"),
        ({"steps": "many"}, "steps"),
        ({"n_jobs": 0}, "n_jobs"),
    ],
)
def test_params_validation_names_the_file_and_key(tmp_path, change, needle):
    data = {"tasks": ["CartPole-v1"], "agents": {"random": {}}, "seeds": [0], "steps": 10}
    data.update(change)
    path = _file(tmp_path, data)
    with pytest.raises(ConfigError) as err:
        load_sweep(path)
    assert needle in str(err.value) and str(path) in str(err.value)


def test_missing_key_and_bad_yaml_are_reported(tmp_path):
    path = _file(tmp_path, {"tasks": ["CartPole-v1"], "agents": {"random": {}}, "seeds": [0]})
    with pytest.raises(ConfigError, match="steps"):
        load_sweep(path)
    bad = tmp_path / "bad.yaml"
    bad.write_text("tasks: [CartPole-v1\n")
    with pytest.raises(ConfigError, match="YAML"):
        load_sweep(bad)


def test_incompatible_pairs_are_skipped_and_listed(tmp_path):
    from fml.agents import AGENTS

    if "naf" not in AGENTS:
        pytest.skip("no box-only agent registered yet")
    cfg = load_sweep({"tasks": ["CartPole-v1", "Pendulum-v1"], "agents": {"naf": {}},
                      "seeds": [0], "steps": 10})  # fmt: skip
    assert [r.task for r in cfg.runs] == ["Pendulum-v1"] and cfg.skipped


def test_store_command_prints_table2_with_wall_times(tmp_path, capsys):
    from fml.cli import main

    spec = {"tasks": ["CartPole-v1"], "agents": {"random": {}}, "seeds": [0, 1], "steps": 200,
            "store": str(tmp_path / "store")}  # fmt: skip
    assert sweep(spec, n_jobs=1, progress=False).ok
    assert main(["store", str(tmp_path / "store"), "--table2"]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.startswith("| CartPole-v1 | random |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[2] == "2"  # two runs pooled
    wall = float(cells[-1])  # mean wall seconds: present, finite, non-negative (any machine)
    assert np.isfinite(wall) and wall >= 0


def test_store_command_exports_every_episode_to_one_csv(tmp_path):
    from fml.cli import main

    spec = {"tasks": ["CartPole-v1"], "agents": {"random": {}}, "seeds": [0, 1], "steps": 200,
            "store": str(tmp_path / "store")}  # fmt: skip
    assert sweep(spec, n_jobs=1, progress=False).ok
    out = tmp_path / "all.csv.gz"
    assert main(["store", str(tmp_path / "store"), "--csv", str(out)]) == 0
    flat = pd.read_csv(out)
    assert flat["run_id"].nunique() == 2 and flat.groupby("seed")["length"].sum().eq(200).all()


@pytest.mark.parametrize("path", sorted((Path(__file__).parents[1] / "params" / "sweeps").glob("*.yaml")),
                         ids=lambda p: p.name)  # fmt: skip
def test_every_shipped_sweep_file_loads(path):
    """Every sweep file in params/sweeps is valid (agents, keys, seeds) before anything runs."""
    cfg = load_sweep(str(path))
    assert len(cfg.runs) > 0
