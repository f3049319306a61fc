"""Saved agents: what `train --save` keeps loads back to an agent that acts identically, and
`python -m fml evaluate` runs deterministic episodes of it."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from fml.experiment.saved import evaluate, load_run, save_agent
from fml.experiment.train import prepare, run

CASES = [
    ("dfm", "CartPole-v1", 700, {"population": 16, "horizon": 8}),
    ("dfm", "Pendulum-v1", 450, {"population": 16, "horizon": 8}),
    ("sarsa", "CartPole-v1", 400, {}),
    ("cem", "CartPole-v1", 1500, {}),
    ("naf", "Pendulum-v1", 400, {}),
    ("dqn", "CartPole-v1", 400, {}),
    ("ppo", "CartPole-v1", 600, {"n_steps": 128, "batch_size": 64}),
    ("sac", "Pendulum-v1", 250, {}),
    ("random", "CartPole-v1", 100, {}),
]


def _write_run(tmp_path, agent, task, steps, params):
    """What `train --save --out DIR` writes, made in-process (the trained agent kept)."""
    import json

    spec = prepare(agent, task, steps, 4, params)
    result = run(spec)
    out = tmp_path / "run"
    out.mkdir()
    (out / "run.json").write_text(json.dumps({**spec.as_dict(), "params": params}, default=str))
    save_agent(result.agent, out / "agent")
    return result.agent, out


@pytest.mark.parametrize("agent,task,steps,params", CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_a_saved_agent_evaluates_identically_after_load(tmp_path, agent, task, steps, params):
    trained, out = _write_run(tmp_path, agent, task, steps, params)
    loaded, meta = load_run(out)
    assert meta["agent"] == agent and type(loaded) is type(trained)
    want = evaluate(trained, task, episodes=2, seed=11)
    got = evaluate(loaded, task, episodes=2, seed=11)
    pd.testing.assert_frame_equal(got, want)
    assert len(got) == 2 and (got["length"] > 0).all()
    if agent == "dfm":  # the trees were rebuilt from the data: identical to the trained ones
        m, n = trained.model, loaded.model
        assert n.n == m.n and n.fitted_on == m.fitted_on and n.n_fits >= 1
        X = m.X[:: max(1, m.n // 200)]
        np.testing.assert_array_equal(n.predict_targets(X), m.predict_targets(X))


def test_evaluate_cli_prints_the_table_and_eval_mean(tmp_path):
    out = tmp_path / "cli"
    train = subprocess.run([sys.executable, "-m", "fml", "train", "--env", "CartPole-v1", "--agent",
                            "cem", "--steps", "1200", "--seed", "1", "--out", str(out), "--save",
                            "--quiet"], capture_output=True, text=True)  # fmt: skip
    assert train.returncode == 0, train.stderr[-1500:]
    ev = subprocess.run([sys.executable, "-m", "fml", "evaluate", str(out), "--episodes", "3",
                         "--seed", "5"], capture_output=True, text=True)  # fmt: skip
    assert ev.returncode == 0, ev.stderr[-1500:]
    last = ev.stdout.strip().splitlines()[-1]
    assert last.startswith("eval_mean=") and "eval_std=" in last
    agent, meta = load_run(out)
    table = evaluate(agent, meta["task"], 3, 5)
    assert (
        last == f"eval_mean={table['return'].mean():.2f} eval_std={table['return'].std(ddof=0):.2f}"
    )
    missing = subprocess.run([sys.executable, "-m", "fml", "evaluate", str(tmp_path)],
                             capture_output=True, text=True)  # fmt: skip
    assert missing.returncode != 0 and "--save" in missing.stderr
