"""Checkpoints and resume: a run killed with SIGKILL after its second checkpoint and resumed gives
the uninterrupted run's episodes, every column; torn checkpoints, config changes, deadlines and
SIGTERM in sweeps."""

import json
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest
from interrupt import interrupted

from fml.experiment import checkpoint
from fml.experiment.checkpoint import Checkpointing, RunInterrupted
from fml.experiment.sweep import pick_next, sweep
from fml.experiment.train import prepare, run
from fml.settings import ConfigError

# (agent, task, steps, checkpoint every, kill at): every step-wise agent, and DFM on a Box2D task
# (its world cannot be set: the episode in progress is replayed) and on a MuJoCo one
CASES = [
    ("dqn", "CartPole-v1", 700, 200, 500, {}),
    ("ppo", "Pendulum-v1", 600, 128, 500, {"n_steps": 128, "batch_size": 64}),  # gSDE
    ("ppo", "LunarLander-v3", 600, 128, 500, {"n_steps": 128, "batch_size": 64}),
    ("sac", "Pendulum-v1", 300, 80, 200, {}),
    ("dfm", "CartPole-v1", 1200, 300, 750, {}),
    ("dfm", "LunarLander-v3", 700, 200, 500, {}),
    ("dfm", "Swimmer-v5", 500, 150, 380, {}),
    ("sarsa", "fml/AcrobotHeight-v1", 600, 150, 380, {}),
    ("cem", "LunarLander-v3", 1500, 400, 1000, {}),
    ("naf", "Pendulum-v1", 500, 150, 380, {}),
    ("random", "CartPole-v1", 900, 250, 600, {}),
]

KILLER = textwrap.dedent(
    """
    import json, os, signal, sys
    from pathlib import Path
    import fml
    from fml.experiment.checkpoint import Checkpointing
    from fml.experiment.train import prepare, run
    agent, task, steps, every, kill_at, out, params = sys.argv[1:]
    def die(step):
        if step == int(kill_at):
            os.kill(os.getpid(), signal.SIGKILL)  # no cleanup, no flush: a real kill
    callback = lambda agent_, step: die(step)
    if agent in ("dqn", "ppo", "sac"):  # an SB3 callback for SB3 agents
        from stable_baselines3.common.callbacks import BaseCallback
        class Die(BaseCallback):
            def _on_step(self):
                die(self.model.num_timesteps)
                return True
        callback = Die()
    spec = prepare(agent, task, int(steps), 7, json.loads(params))
    run(spec, checkpointing=Checkpointing(Path(out), every_steps=int(every)), callback=callback)
    """
)


def _python(*args, **kw):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, **kw)


@pytest.mark.slow
@pytest.mark.parametrize(
    "agent,task,steps,every,kill_at,params", CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES]
)
def test_sigkill_after_second_checkpoint_then_resume_gives_identical_episodes(
    tmp_path, agent, task, steps, every, kill_at, params
):
    out = tmp_path / "run"
    killed = _python("-c", KILLER, agent, task, str(steps), str(every), str(kill_at), str(out),
                     json.dumps(params))  # fmt: skip
    assert killed.returncode == -9, killed.stderr[-2000:]
    left = [checkpoint.checkpoint_step(p) for p in checkpoint.checkpoints(out)]
    assert left == [every * (kill_at // every - 1), every * (kill_at // every)]  # newest two
    resumed = _python("-m", "fml", "train", "--env", task, "--agent", agent, "--steps", str(steps),
                      "--seed", "7", "--out", str(out), "--resume", "--quiet",
                      *[f"--set={k}={v}" for k, v in params.items()])  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    got = pd.read_csv(out / "episodes.csv")
    want = run(prepare(agent, task, steps, 7, params)).episodes
    pd.testing.assert_frame_equal(got, want.reset_index(drop=True), check_dtype=False)
    assert not checkpoint.checkpoints(out), "a finished run's checkpoints are deleted"
    timings = json.loads((out / "run.json").read_text())["timings"]
    assert timings["resumed_from_seconds"] > 0


def test_torn_checkpoint_falls_back_to_the_previous_one(tmp_path):
    spec = prepare("dfm", "CartPole-v1", 900, 3)
    want = run(spec).episodes
    interrupted(spec, tmp_path, 200, 650)
    files = checkpoint.checkpoints(tmp_path)
    assert [checkpoint.checkpoint_step(p) for p in files] == [400, 600]
    data = files[-1].read_bytes()
    files[-1].write_bytes(data[: len(data) // 2])  # torn
    with pytest.raises(checkpoint.CheckpointError, match="torn"):
        checkpoint.read(files[-1])
    with pytest.warns(UserWarning, match="bad checkpoint"):
        found = checkpoint.latest(tmp_path)
    assert found is not None and checkpoint.checkpoint_step(found[0]) == 400
    with pytest.warns(UserWarning, match="bad checkpoint"):
        got = run(spec, checkpointing=Checkpointing(tmp_path, every_steps=200)).episodes
    pd.testing.assert_frame_equal(got, want)


def test_resume_with_another_config_is_refused_naming_the_keys(tmp_path):
    spec = prepare("dfm", "CartPole-v1", 600, 3)
    interrupted(spec, tmp_path, 200, 450)
    other = prepare("dfm", "CartPole-v1", 600, 3, {"horizon": 20, "memory": 3})
    with pytest.raises(ConfigError, match=r"horizon.*memory|memory.*horizon"):
        run(other, checkpointing=Checkpointing(tmp_path, every_steps=200))
    with pytest.raises(ConfigError, match="seed"):
        run(prepare("dfm", "CartPole-v1", 600, 4), checkpointing=Checkpointing(tmp_path))
    # an implementation choice may differ: it is not part of the identity
    same = prepare("dfm", "CartPole-v1", 600, 3, {"fit_threads": 1})
    got = run(same, checkpointing=Checkpointing(tmp_path, every_steps=200)).episodes
    pd.testing.assert_frame_equal(got, run(spec).episodes)


def test_stop_at_checkpoints_and_raises(tmp_path):
    spec = prepare("random", "CartPole-v1", 500, 3)
    with pytest.raises(RunInterrupted) as info:
        run(spec, checkpointing=Checkpointing(tmp_path, stop_at=time.time() - 1))
    assert info.value.step == 0 and info.value.path is None  # nothing done, nothing written
    assert not checkpoint.checkpoints(tmp_path)


def test_train_cli_checkpoint_options(tmp_path):
    from fml.cli import train_checkpointing
    from fml.experiment.checkpoint import parse_every

    assert parse_every("5m") == (None, 300.0)
    assert parse_every("2000") == (2000, 300.0)
    assert parse_every("0") == (0, 0.0)
    with pytest.raises(ConfigError, match="checkpoint-every"):
        parse_every("often")
    assert train_checkpointing(tmp_path, "0", resume=False) is None
    with pytest.raises(ConfigError, match="resume"):
        train_checkpointing(tmp_path, "0", resume=True)


def test_pick_next_honours_the_deadline():
    q = [("long", 3600.0), ("short", 60.0)]
    assert pick_next(q, now=0.0, deadline=None, partial=False) == 0
    assert pick_next(q, now=0.0, deadline=600.0, partial=False) == 1  # only the short one fits
    assert pick_next(q, now=0.0, deadline=30.0, partial=False) is None
    assert pick_next(q, now=0.0, deadline=30.0, partial=True) == 0  # it checkpoints at 30 s
    assert pick_next(q, now=31.0, deadline=30.0, partial=True) is None


SIGTERM_SWEEP = textwrap.dedent(
    """
    import importlib, os, signal, sys
    import fml
    sw = importlib.import_module("fml.experiment.sweep")  # the module (the package exports a function of that name)
    from fml.experiment.train import run
    def run_then_term(spec, checkpointing=None):
        def term(agent, step):
            if step == 700:
                os.kill(os.getpid(), signal.SIGTERM)  # as a scheduler or `kill` would
        return run(spec, checkpointing=checkpointing, callback=term)
    sw.run = run_then_term
    spec = {"tasks": ["CartPole-v1"], "agents": {"dfm": {}}, "seeds": [3], "steps": 1000,
            "store": sys.argv[1]}
    report = sw.sweep(spec, n_jobs=1, progress=False, checkpoint_every=(200, 300.0))
    print(report.summary())
    print("INTERRUPTED", report.interrupted)
    """
)


def test_sigterm_checkpoints_the_running_sweep_and_the_next_one_finishes(tmp_path):
    store = tmp_path / "store"
    out = _python("-c", SIGTERM_SWEEP, str(store))
    assert out.returncode == 0, out.stderr[-2000:]
    assert "in progress (checkpointed at step 700" in out.stdout
    ck = list((store / ".checkpoints").glob("*/checkpoint-*.pkl"))
    assert sorted(checkpoint.checkpoint_step(p) for p in ck) == [600, 700]
    assert not list(store.glob("*.parquet")), "an interrupted run is not stored"
    assert not list((store / ".checkpoints").glob("STOP-*")), "the stop file is removed"
    spec = {"tasks": ["CartPole-v1"], "agents": {"dfm": {}}, "seeds": [3], "steps": 1000,
            "store": str(store)}  # fmt: skip
    report = sweep(spec, n_jobs=1, progress=False, checkpoint_every=(200, 300.0))
    assert len(report.ran) == 1 and report.ok and not report.interrupted
    want = run(prepare("dfm", "CartPole-v1", 1000, 3)).episodes
    got = report.episodes().drop(columns=["config_hash", "run_id", "git_commit"])
    pd.testing.assert_frame_equal(got, want, check_dtype=False)
    assert not list(Path(store / ".checkpoints").glob("*/checkpoint-*"))


def test_deadline_passed_starts_nothing(tmp_path):
    spec = {"tasks": ["CartPole-v1"], "agents": {"random": {}}, "seeds": [0], "steps": 100,
            "store": str(tmp_path / "s")}  # fmt: skip
    report = sweep(spec, n_jobs=1, progress=False, deadline=time.time() - 1, partial=True)
    assert report.ran == [] and len(report.left) == 1 and report.ok


def test_checkpoint_every_is_a_sweep_file_key_and_is_validated(tmp_path):
    from fml.experiment.config import load_sweep

    base = {"tasks": ["CartPole-v1"], "agents": {"random": {}}, "seeds": [0], "steps": 10}
    assert load_sweep({**base, "checkpoint_every": "10m"}).checkpoint_every == "10m"
    assert load_sweep({**base, "checkpoint_every": 2000}).checkpoint_every == "2000"
    with pytest.raises(ConfigError, match="checkpoint_every"):
        load_sweep({**base, "checkpoint_every": "often"})
    # it is not part of any run's identity
    a = load_sweep({**base, "checkpoint_every": 0}).runs[0].run_id
    assert a == load_sweep(base).runs[0].run_id


def test_a_sweep_continues_checkpointed_runs_before_starting_others(tmp_path):
    spec = {"tasks": ["CartPole-v1"], "agents": {"random": [{}]}, "seeds": [0, 1, 2],
            "steps": 300, "store": str(tmp_path / "s")}  # fmt: skip
    from fml.experiment.config import load_sweep

    runs = load_sweep(spec).runs
    started = runs[2].run_id  # last in file order: without a checkpoint it would run last
    folder = tmp_path / "s" / ".checkpoints" / started
    folder.mkdir(parents=True)
    (folder / "checkpoint-0000000100.pkl").write_bytes(b"not a checkpoint")  # torn: fresh start
    with pytest.warns(UserWarning, match="bad checkpoint"):
        report = sweep(spec, n_jobs=1, progress=False)
    assert report.ran[0] == started and len(report.ran) == 3
