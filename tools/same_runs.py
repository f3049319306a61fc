"""Does this checkout's code make the runs a store already holds? Replays their beginnings.

Before a sweep moves to a new tag mid-way (params/sweeps/paper.commit), the runs it has stored
and the ones the new code will make must be the same runs. The golden episodes
(tests/test_golden.py) pin the faithful agents; this checks the stored runs themselves, options
included: for each chosen run it trains the same agent, task, seed and parameters for the first
``--steps`` steps with this checkout's code and compares the episodes that end within them
(step, return, length) with the stored ones. A DFM run does not depend on its budget, so the
beginning of a 20k run is a 1.5k run's. Evaluation episodes are not replayed (they come later).

    python tools/same_runs.py results/beyond --tasks CartPole-v1 Pendulum-v1 --seed 100 --limit 6

Prints one line per run (its stored commit, the episodes compared, identical or not) and exits
1 if any differs.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import pyarrow.parquet as pq

from fml.experiment.train import prepare, run

COLUMNS = ["episode", "step", "return", "length", "terminated"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("store", type=Path)
    ap.add_argument("--tasks", nargs="+", default=["CartPole-v1", "Pendulum-v1"])
    ap.add_argument("--seed", type=int, default=None, help="only runs of this seed")
    ap.add_argument("--steps", type=int, default=1500, help="steps replayed per run")
    ap.add_argument("--limit", type=int, default=6, help="runs compared at most")
    args = ap.parse_args(argv)
    if args.steps < 1 or args.limit < 1:
        ap.error("--steps and --limit must be positive")
    if not args.store.is_dir():
        ap.error(f"no store at {args.store}")
    bad = done = 0
    for path in sorted(args.store.glob("*.parquet")):
        table = pq.read_table(path)
        meta = json.loads(table.schema.metadata[b"fml"])
        if meta.get("status") != "ok" or meta["task"] not in args.tasks:
            continue
        if args.seed is not None and meta["seed"] != args.seed:
            continue
        stored = table.to_pandas()
        stored = stored[stored["step"] <= args.steps].reset_index(drop=True)
        n = len(stored) - 1  # the last episode may end past the budget in the replay
        if n < 1:
            continue
        spec = prepare(meta["agent"], meta["task"], args.steps, meta["seed"], meta["params"])
        got = run(spec).episodes.iloc[:n][COLUMNS].reset_index(drop=True)
        same = got.equals(stored.iloc[:n][COLUMNS])
        bad += not same
        print(f"{meta['run_id']} (stored by {meta.get('git_commit', '?')[:7]}, "
              f"{meta['params']}): {n} episodes {'identical' if same else 'DIFFERENT'}",
              flush=True)  # fmt: skip
        done += 1
        if done >= args.limit:
            break
    print(f"{done} runs compared, {bad} different")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
