"""Why learned episode ends lost on CartPole (docs/beyond-the-paper.md, "The episode-ends probe").

From the episode-ends probe's CartPole seed 100 checkpoint at 10,476 steps (kept in git, in
results/beyond/kept/: the run has finished, so `fml carry` no longer holds it):
how well a single-tree classifier of the end (what ``termination: learned`` fits) and the
faithful label (reward 0 at an end, fitted by 5 extra trees as the probe's reward is) find the
ends of the last 20% of the agent's own rows when fitted on the first 80%, and 1-5 steps before
them; then the checkpoint's agent in 3 evaluation episodes with and without its pessimism.

    .venv/bin/python tools/termination_check.py [CHECKPOINT]
"""

from __future__ import annotations

import copy
import sys

import numpy as np
from sklearn.ensemble import ExtraTreesRegressor
from sklearn.tree import DecisionTreeClassifier

from fml.experiment.evaluation import SEED_OFFSET
from fml.experiment.saved import evaluate, load_checkpoint

CHECKPOINT = ("results/beyond/kept/CartPole-v1__dfm__e3119c97b2bf4b44__s100/"
              "checkpoint-0000010476.pkl.xz")  # fmt: skip
PARAMS = {"fit_threads": 1, "regressor": "extra_trees", "regressor_params": {"n_estimators": 5},
          "pessimism": 1.0, "termination": "learned"}  # fmt: skip


def main() -> None:
    agent, meta = load_checkpoint(sys.argv[1] if len(sys.argv) > 1 else CHECKPOINT, PARAMS)
    m = agent.model
    X, Y, D = m.X, m.Y, m.obs_dim
    end = Y[:, D + 1] > 0.5
    cut = int(0.8 * len(X))
    print(f"{meta['run_id']} at {meta['step']}: {len(X)} rows, {end.sum()} ends, "
          f"{end[cut:].sum()} in the last 20%")  # fmt: skip
    said = DecisionTreeClassifier(random_state=0).fit(X[:cut], end[:cut]).predict(X[cut:])
    faithful = np.where(end, 0.0, Y[:, D])
    reward = ExtraTreesRegressor(n_estimators=5, random_state=0).fit(X[:cut], faithful[:cut])
    q = reward.predict(X[cut:])
    t = end[cut:]
    at = np.flatnonzero(t)
    print(f"at an end: classifier finds {said[at].sum()} of {len(at)} "
          f"({said[~t].sum()} false alarms in {(~t).sum()} rows); faithful label predicts "
          f"{q[at].mean():.2f} (elsewhere {q[~t].mean():.2f})")  # fmt: skip
    for k in (1, 2, 3, 5):
        pre = at - k
        pre = pre[pre >= 0]
        print(f"{k} step(s) before an end: classifier says end {said[pre].mean():.2f}, "
              f"faithful label {q[pre].mean():.2f}")  # fmt: skip
    seed = meta["seed"] + SEED_OFFSET
    plain = copy.copy(agent)
    plain.eval_world = agent.model  # the same model, plans scored without the penalty
    for name, a in (("as trained (pessimism 1)", agent), ("without pessimism", plain)):
        r = evaluate(a, meta["task"], 3, seed)["return"].tolist()
        print(f"{name}: evaluation returns {r}")


if __name__ == "__main__":
    main()
