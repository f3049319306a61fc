"""The package works installed as a wheel, run from another folder: every file it opens at run time
ships inside it (PPO's and SAC's per-task tables, the reference data)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from fml.paths import PROJECT_ROOT


@pytest.mark.slow
def test_wheel_runs_from_another_folder(tmp_path):
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                    "-w", str(wheels), str(PROJECT_ROOT)], check=True, capture_output=True,
                   timeout=600)  # fmt: skip
    (wheel,) = wheels.glob("fml-*.whl")
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target",
                    str(target), str(wheel)], check=True, capture_output=True, timeout=600)  # fmt: skip
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin", "MPLBACKEND": "Agg"}

    def fml(*args):
        return subprocess.run([sys.executable, "-m", "fml", *args], cwd=elsewhere, env=env,
                              capture_output=True, text=True, timeout=600)  # fmt: skip

    where = subprocess.run([sys.executable, "-c", "import fml; print(fml.__file__)"], cwd=elsewhere,
                           env=env, capture_output=True, text=True, check=True)  # fmt: skip
    assert Path(where.stdout.strip()).is_relative_to(target)  # the wheel, not the checkout
    p = fml("agents")
    assert p.returncode == 0 and "ppo" in p.stdout, p.stderr
    for agent, task in [("ppo", "CartPole-v1"), ("sac", "Pendulum-v1")]:  # read package data
        out = elsewhere / agent
        p = fml("train", "--env", task, "--agent", agent, "--steps", "120", "--out", str(out),
                "--quiet")  # fmt: skip
        assert p.returncode == 0, p.stderr
        assert p.stdout.strip().splitlines()[-1].startswith("last10_mean=")
        assert json.loads((out / "run.json").read_text())["steps"] == 120
    p = subprocess.run([sys.executable, "-c", "from fml.reference import table2; print(len(table2()))"],
                       cwd=elsewhere, env=env, capture_output=True, text=True)  # fmt: skip
    assert p.returncode == 0 and int(p.stdout) > 0, p.stderr
