"""Incremental refits against full builds (every refit) and sklearn (sampled), on real runs.

Runs the faithful DFM agent with ``incremental_refit=True`` on each task for ``--steps`` steps
(seed 0); at every refit, each tree grown from the previous one is compared with the tree grown
in full (structure, thresholds, counts, values), and every ``--sklearn-every``-th refit with
sklearn's own ``DecisionTreeRegressor``. Prints per task the refits checked, the share of nodes
reused and the refit seconds of both ways, and exits non-zero on the first difference.
A correctness check (with timings for information), not a test: it takes minutes per task.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from sklearn.tree import DecisionTreeRegressor

from fml.experiment.train import prepare, run
from fml.models import DecomposedForwardModel
from fml.models.cart import grow_tree

TASKS = ["CartPole-v1", "Pendulum-v1", "fml/AcrobotHeight-v1", "LunarLander-v3", "Swimmer-v5"]
FIELDS = ("left", "right", "feature", "threshold", "n_node_samples", "value")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="*", default=TASKS)
    p.add_argument("--steps", type=int, default=20_000)
    p.add_argument("--sklearn-every", type=int, default=20)
    args = p.parse_args(argv)
    from fml.experiment.provenance import machine_report

    print(machine_report())
    fit = DecomposedForwardModel.fit
    for task in args.tasks:
        stats = {"refits": 0, "reused": 0, "nodes": 0, "inc_s": 0.0, "full_s": 0.0, "sk": 0}

        def checking_fit(self, stats=stats, task=task):
            t0 = time.perf_counter()
            fit(self)
            stats["inc_s"] += time.perf_counter() - t0
            if not self.uses_exact_builder:
                return
            Y = self.Y
            t0 = time.perf_counter()
            full = [grow_tree(self._sorted, Y[:, j], int(s)) for j, s in enumerate(self._seeds)]
            stats["full_s"] += time.perf_counter() - t0
            for j, (a, b) in enumerate(zip(self._fitted, full, strict=True)):
                for k in FIELDS:
                    if not np.array_equal(getattr(a, k), getattr(b, k)):
                        raise SystemExit(f"{task}: refit at {self.n} rows, target {j}: {k} differs")
                stats["reused"] += a.reused
                stats["nodes"] += a.node_count
            stats["refits"] += 1
            if stats["refits"] % args.sklearn_every == 0:
                X = self.X
                for j, a in enumerate(self._fitted):
                    ref = DecisionTreeRegressor(random_state=int(self._seeds[j])).fit(X, Y[:, j])
                    for k, r in (("feature", ref.tree_.feature), ("threshold", ref.tree_.threshold),
                                 ("value", ref.tree_.value.ravel())):  # fmt: skip
                        if not np.array_equal(getattr(a, k), r):
                            raise SystemExit(f"{task}: {self.n} rows, target {j}: {k} != sklearn")
                stats["sk"] += 1

        DecomposedForwardModel.fit = checking_fit  # type: ignore[method-assign]
        try:
            t0 = time.perf_counter()
            run(prepare("dfm", task, args.steps, 0, {"incremental_refit": True, "fit_threads": 1}))
            wall = time.perf_counter() - t0
        finally:
            DecomposedForwardModel.fit = fit  # type: ignore[method-assign]
        print(f"{task}: {args.steps} steps, {stats['refits']} refits equal to full builds "
              f"({stats['sk']} also to sklearn); nodes reused {stats['reused'] / stats['nodes']:.2f}; "
              f"refits {stats['inc_s']:.0f} s incremental, {stats['full_s']:.0f} s in full "
              f"({wall:.0f} s in all)", flush=True)  # fmt: skip
    print("incremental_check=ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
