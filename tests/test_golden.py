"""Golden-episode tests (see ``tests/golden_cases.py``), the paper cells' pinned run ids, and the
portable CPU pin that lets the torch baselines give the same episodes on any machine."""

import os
import subprocess
import sys

import pandas as pd
import pytest
from golden_cases import CASES, golden_path, run_case


@pytest.mark.slow
@pytest.mark.parametrize("agent, task, steps", CASES, ids=[f"{a}-{t}" for a, t, _ in CASES])
def test_golden_episodes(agent, task, steps):
    expected = pd.read_csv(golden_path(agent, task, steps))
    got = run_case(agent, task, steps)
    assert len(got) >= 1
    pd.testing.assert_frame_equal(
        got.reset_index(drop=True), expected, check_dtype=False, check_exact=True
    )


_PIN_PROBE = """
import hashlib, json
import fml
from fml.experiment.train import prepare, run
r = run(prepare("dqn", "CartPole-v1", 150, 0), keep_agent=True)
w = b"".join(p.detach().numpy().tobytes() for p in r.agent.model.q_net.parameters())
print(json.dumps({"returns": r.episodes["return"].tolist(), "weights": hashlib.sha256(w).hexdigest()}))
"""


def _probe(env_overrides: dict[str, str]) -> dict:
    import json

    env = {k: v for k, v in os.environ.items() if k not in ("MKL_CBWR", "ATEN_CPU_CAPABILITY",
           "DNNL_MAX_CPU_ISA", "ONEDNN_MAX_CPU_ISA", "FML_CPU_PIN")}  # fmt: skip
    env.update(env_overrides)
    out = subprocess.run([sys.executable, "-c", _PIN_PROBE], env=env, capture_output=True,
                         text=True, check=True, timeout=300)  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_cpu_pin_overrides_the_callers_dispatch_settings():
    """With the pin in force, CPU-dispatch variables set from outside change nothing (episodes
    and the network's weights bit for bit); without it, they change the weights here (so the
    comparison can fail)."""
    import torch

    if torch.backends.cpu.get_cpu_capability() != "AVX2":
        pytest.skip("the portable level needs an AVX2 CPU")
    other = {"MKL_CBWR": "AUTO", "ATEN_CPU_CAPABILITY": "default",
             "DNNL_MAX_CPU_ISA": "SSE41", "ONEDNN_MAX_CPU_ISA": "SSE41"}  # fmt: skip
    pinned = _probe({})
    assert _probe(other) == pinned
    assert _probe({**other, "FML_CPU_PIN": "off"})["weights"] != pinned["weights"]


# The paper sweep's run ids: a change that moves any of them would orphan the committed runs.
# (Moved once on purpose, 2026-12-17: the torch agents' ids gained the CPU pin's numeric level
# when MKL's AVX2 branch, Intel-only, gave way to COMPATIBLE; docs/reproducibility.md.)
PAPER_CELLS = {
    "CartPole-v1__dfm__e39d57abb4c890dc": [0, 1, 2, 3, 4],
    "fml-AcrobotHeight-v1__dfm__2f9fdc2869b8dd50": [0, 1, 2, 3, 4],
    "LunarLander-v3__dfm__3656ba68ae0ae3f4": [0, 1, 2, 3, 4],
    "Pendulum-v1__dfm__50ebfd5c94adb27f": [0, 1, 2, 3, 4],
    "Swimmer-v5__dfm__d0800a728a711479": [0, 1, 2, 3, 4],
    "CartPole-v1__dqn__2977a57cccf53061": [0, 1, 2, 3, 4],
    "fml-AcrobotHeight-v1__dqn__a2c435a0df09a90c": [0, 1, 2, 3, 4],
    "LunarLander-v3__dqn__c942b66e059bffea": [0, 1, 2, 3, 4],
    "CartPole-v1__sarsa__7f4c014fb9d4213d": [0, 1, 2, 3, 4],
    "fml-AcrobotHeight-v1__sarsa__e5d71a37637a6c62": [0, 1, 2, 3, 4],
    "LunarLander-v3__sarsa__680a5704be5fec07": [0, 1, 2, 3, 4],
    "CartPole-v1__cem__661f2c31dc10a25a": [0, 1, 2, 3, 4],
    "fml-AcrobotHeight-v1__cem__6fee8818dcb7d3ab": [0, 1, 2, 3, 4],
    "LunarLander-v3__cem__362af8338a8b0b5c": [0, 1, 2, 3, 4],
    "Pendulum-v1__naf__1e1c12ecd8959982": [0, 1, 2, 3, 4],
    "Swimmer-v5__naf__d086a2f9d0ff87e3": [0, 1, 2, 3, 4],
    "CartPole-v1__ppo__884751c6f9048914": [0, 1, 2, 3, 4],
    "fml-AcrobotHeight-v1__ppo__2f616e5d4003e3ef": [0, 1, 2, 3, 4],
    "LunarLander-v3__ppo__e40abbc0e66757e5": [0, 1, 2, 3, 4],
    "Pendulum-v1__ppo__49472b91ee71cd92": [0, 1, 2, 3, 4],
    "Swimmer-v5__ppo__87a3078f3d3ac75a": [0, 1, 2, 3, 4],
    "Pendulum-v1__sac__f6515faad4550374": [0, 1, 2],
    "Swimmer-v5__sac__d1f917e221deabdf": [0, 1, 2],
}


def test_paper_cells_keep_their_run_ids():
    from fml.experiment.config import load_sweep
    from fml.paths import PARAMS_DIR

    cfg = load_sweep(PARAMS_DIR / "sweeps" / "paper.yaml")
    got: dict[str, list[int]] = {}
    for r in cfg.runs:
        got.setdefault(r.run_id.rsplit("__s", 1)[0], []).append(r.seed)
        assert r.run_id.endswith(f"__s{r.seed}")
    assert got == PAPER_CELLS


def test_implementation_choices_and_later_defaults_leave_the_identity_alone():
    from fml.experiment.identity import run_hash
    from fml.experiment.train import prepare

    base = prepare("dfm", "CartPole-v1", 100_000, 0)
    for params in ({"fit_threads": 1}, {"tree_builder": "sklearn"}, {"compiled": False},
                   {"rollout_threads": 2}):  # fmt: skip
        assert prepare("dfm", "CartPole-v1", 100_000, 0, params).run_id == base.run_id
    assert prepare("dfm", "CartPole-v1", 100_000, 0, {"horizon": 20}).run_id != base.run_id
    assert prepare("dqn", "CartPole-v1", 100_000, 0, {"torch_threads": 2}).run_id == prepare(
        "dqn", "CartPole-v1", 100_000, 0).run_id  # fmt: skip
    assert run_hash(base.identity) == base.run_id.split("__")[2]


def test_ppo_identity_follows_its_per_task_table(monkeypatch):
    from fml.agents import sb3
    from fml.experiment.train import prepare

    before = prepare("ppo", "CartPole-v1", 1000, 0).run_id
    table = dict(sb3.zoo("ppo"))
    table["CartPole-v1"] = {**table["CartPole-v1"], "n_epochs": 3}
    monkeypatch.setattr(sb3, "zoo", lambda algo: table)
    assert prepare("ppo", "CartPole-v1", 1000, 0).run_id != before


def test_identity_rules_for_fields():
    from dataclasses import dataclass

    from fml.settings import added, identity, implementation

    @dataclass(frozen=True)
    class Cfg:
        a: int = 1
        threads: int = implementation(1)
        later: float = added(0.0)

    assert identity(Cfg()) == {"a": 1}
    assert identity(Cfg(threads=8)) == {"a": 1}
    assert identity(Cfg(later=0.5)) == {"a": 1, "later": 0.5}
