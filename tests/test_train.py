import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from fml.envs import UnknownTaskError
from fml.experiment import EPISODE_COLUMNS, train
from fml.experiment.train import prepare
from fml.registry import UnknownNameError
from fml.settings import ConfigError


def test_random_agent_table_is_tidy_and_budget_exact():
    df = train("random", "CartPole-v1", steps=1000, seed=0)
    assert list(df.columns) == EPISODE_COLUMNS
    assert df["length"].sum() == 1000
    assert df["step"].iloc[-1] == 1000
    assert df["step"].is_monotonic_increasing
    assert (df["step"] == df["length"].cumsum()).all()
    # only the last episode can be cut by the budget, and it is not terminated
    assert not df["cut"].iloc[:-1].any()
    if df["cut"].iloc[-1]:
        assert not df["terminated"].iloc[-1]
    assert (df[["task", "agent", "seed"]].iloc[0] == ["CartPole-v1", "random", 0]).all()


def test_same_seed_same_table_different_seed_differs():
    a = train("random", "Pendulum-v1", steps=600, seed=7)
    b = train("random", "Pendulum-v1", steps=600, seed=7)
    c = train("random", "Pendulum-v1", steps=600, seed=8)
    pd.testing.assert_frame_equal(a, b)
    assert not np.allclose(a["return"].to_numpy(), c["return"].to_numpy())


@pytest.mark.parametrize(
    "kwargs, exc, needle",
    [
        ({"agent": "randm"}, UnknownNameError, "randm"),
        ({"task": "CartPoel-v1"}, UnknownTaskError, "CartPoel-v1"),
        ({"steps": 0}, ConfigError, "steps"),
        ({"steps": -5}, ConfigError, "steps"),
        ({"steps": 10.5}, ConfigError, "steps"),
        ({"seed": "one"}, ConfigError, "seed"),
        ({"seed": 1.5}, ConfigError, "seed"),
        ({"agent": "dfm", "params": {"horizn": 20}}, ConfigError, "horizn"),
        ({"agent": "dfm", "params": {"horizon": "long"}}, ConfigError, "horizon"),
        ({"agent": "dfm", "params": {"horizon": -1}}, ConfigError, "horizon"),
        ({"agent": "dfm", "params": {"value_iterations": 0}}, ConfigError, "value_iterations"),
    ],
)
def test_bad_input_fails_before_running_and_names_the_value(kwargs, exc, needle):
    args = {"agent": "random", "task": "CartPole-v1", "steps": 10, "seed": 0, "params": None}
    args.update(kwargs)
    with pytest.raises(exc) as err:
        prepare(args["agent"], args["task"], args["steps"], args["seed"], args["params"])
    assert needle in str(err.value)


def test_unknown_agent_error_lists_accepted_names():
    with pytest.raises(UnknownNameError) as err:
        prepare("dqm", "CartPole-v1", 10, 0)
    assert "random" in str(err.value) and "dfm" in str(err.value)


def _cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "fml", *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def test_cli_train_writes_episodes_and_run_json(tmp_path):
    out = tmp_path / "run"
    p = _cli("train", "--env", "CartPole-v1", "--agent", "random", "--steps", "300", "--seed", "2",
             "--out", str(out), "--quiet", cwd=tmp_path)  # fmt: skip
    assert p.returncode == 0, p.stderr
    last = p.stdout.strip().splitlines()[-1]
    assert last.startswith("last10_mean=")
    df = pd.read_csv(out / "episodes.csv")
    assert df["length"].sum() == 300
    meta = json.loads((out / "run.json").read_text())
    assert meta["seed"] == 2 and meta["steps"] == 300 and meta["task"] == "CartPole-v1"
    assert "numpy" in meta["package_versions"] and "git_commit" in meta
    assert np.isfinite(meta["wall_seconds"]) and meta["wall_seconds"] >= 0
    expected = df[~df["cut"]].sort_values("step").tail(10)["return"].mean()  # cut one excluded
    assert float(last.split("=")[1]) == pytest.approx(expected, abs=0.01)


def test_cli_rejects_unknown_parameter_by_name(tmp_path):
    p = _cli("train", "--env", "CartPole-v1", "--agent", "dfm", "--steps", "10",
             "--set", "horizn=20", "--out", str(tmp_path / "x"), cwd=tmp_path)  # fmt: skip
    assert p.returncode == 2
    assert "horizn" in p.stderr and "horizon" in p.stderr
    assert not (tmp_path / "x").exists()


def test_cli_lists_envs_and_agents(tmp_path):
    p = _cli("envs", cwd=tmp_path)
    assert p.returncode == 0 and "fml/AcrobotHeight-v1" in p.stdout
    p = _cli("agents", cwd=tmp_path)
    assert p.returncode == 0 and "horizon (int) = 40" in p.stdout


def test_cli_train_shorter_than_one_episode_reports_nan(tmp_path):
    p = _cli("train", "--env", "Pendulum-v1", "--agent", "random", "--steps", "50", "--out",
             str(tmp_path / "r"), "--quiet", cwd=tmp_path)  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip().splitlines()[-1] == "last10_mean=nan"
