"""How much of a LunarLander model's one-step error no model can remove: the engines' dispersion.

LunarLander pushes each firing engine's impulse off its axis by a random dispersion (two
uniform draws from the environment's generator every step), so the same state and action lead
to different next states. A model of the mean next state cannot predict that part. This plays
the first evaluation episode of a dfm run's checkpoint (as ``python -m fml model-error`` does,
learning nothing), replays it exactly from its seed, and at up to ``--starts`` of its steps
branches ``--draws`` times: the same actions up to the step, then the environment's generator
reseeded just before it, then that step's action. Per state dimension and for the reward it
prints, in the same metric as the model-error table (mean absolute error; normalised by the
agent's own training states' spread, the reward by the played rewards'):

- ``model``: the checkpoint's model, one step ahead of the recorded step;
- ``floor``: the mean absolute deviation of the branches' outcomes from their median (the
  error of the best possible predictor of that step in this metric, from this state);
- ``floor / model``: the part of the model's one-step error that is the dispersion's.

    .venv/bin/python tools/lunar_dispersion.py CHECKPOINT --sweep params/sweeps/beyond-goals-100k.yaml \
        [--starts 100] [--draws 8] [--csv results/beyond/shortfall/RUN__dispersion__STEP.csv]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from fml.envs import make_env
from fml.experiment.evaluation import SEED_OFFSET
from fml.experiment.recorder import TrajectoryRecorder
from fml.experiment.saved import evaluate, load_checkpoint
from fml.experiment.shortfall import sweep_params
from fml.models.evaluation import history_at


def replay(task: str, seed: int, actions: np.ndarray, until: int, branch_seed: int | None):
    """Reset with ``seed`` and play ``actions[:until]``; then, with the environment's generator
    reseeded ``branch_seed`` (None: as it was), the step ``actions[until]``. Returns
    ``(obs before it, obs after it, reward)``."""
    env = make_env(task, seed=seed)
    raw = env.unwrapped
    obs, _ = env.reset(seed=seed)
    for a in actions[:until]:
        obs = raw.step(int(a[0]))[0]
    if branch_seed is not None:
        raw.np_random = np.random.default_rng(branch_seed)
    nxt, r, *_ = raw.step(int(actions[until][0]))
    env.close()
    return np.asarray(obs, float), np.asarray(nxt, float), float(r)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--sweep", required=True, help="the sweep file that made the run")
    ap.add_argument("--starts", type=int, default=100)
    ap.add_argument("--draws", type=int, default=8)
    ap.add_argument("--csv", default="", help="also write the table here")
    args = ap.parse_args()
    name = Path(args.checkpoint).parent.name  # <store>/.checkpoints/<run_id>/checkpoint-*
    agent, meta = load_checkpoint(args.checkpoint, sweep_params(args.sweep, name))
    task, seed = meta["task"], meta["seed"] + SEED_OFFSET
    if not task.startswith("LunarLander"):
        raise SystemExit(f"{task}: this measures LunarLander's engine dispersion only")
    env = TrajectoryRecorder(make_env(task, seed=seed))
    played = evaluate(agent, task, 1, seed, env=env)
    tr = env.trajectories[0]
    print(f"{meta['run_id']} at {meta['step']}: evaluation episode 0, return "
          f"{played['return'].iloc[0]:.1f}, {tr.length} steps")  # fmt: skip
    # the replay is exact: the same seed and actions give the recorded episode
    last = tr.length - 1
    before, after, _ = replay(task, seed, tr.actions, last, None)
    assert np.array_equal(before, tr.obs[last]) and np.array_equal(after, tr.obs[last + 1]), (
        "the replay differs from the recorded episode")  # fmt: skip
    model = agent.model
    D, m = model.obs_dim, model.memory
    scale = model.X[:, (m - 1) * D : m * D].std(axis=0)
    r_scale = float(tr.rewards.std()) or 1.0
    rng = np.random.default_rng(0)
    starts = np.sort(rng.choice(tr.length, size=min(args.starts, tr.length), replace=False))
    model_err, floor = [], []
    for t in starts:
        roll = model.rollout(history_at(tr, int(t), m), tr.actions[t : t + 1][None])
        pred = np.append(roll.states[0, 0], roll.rewards[0, 0])
        seen = np.append(tr.obs[t + 1], tr.rewards[t])
        model_err.append(np.abs(pred - seen))
        outs = [seen] + [np.append(*replay(task, seed, tr.actions, int(t), 1000 + k)[1:])
                         for k in range(args.draws)]  # fmt: skip
        outs = np.array(outs)
        floor.append(np.abs(outs - np.median(outs, axis=0)).mean(axis=0))
    model_err, floor = np.mean(model_err, axis=0), np.mean(floor, axis=0)
    norm = np.append(scale, r_scale)
    names = [f"s{j}" for j in range(D)] + ["reward"]
    out = pd.DataFrame({"target": names, "model": model_err, "floor": floor,
                        "model (normalised)": model_err / norm,
                        "floor (normalised)": floor / norm, "floor / model": floor / model_err})  # fmt: skip
    print(f"{len(starts)} steps, {args.draws} branches each")
    print(out.round(4).to_string(index=False))
    if args.csv:
        out.insert(0, "run_id", meta["run_id"])
        out.insert(1, "step", meta["step"])
        out.to_csv(args.csv, index=False)


if __name__ == "__main__":
    main()
