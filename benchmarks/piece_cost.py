"""What each piece of docs/beyond-the-paper.md costs, side by side on the same data: milliseconds
per decision, seconds per model refit and per value fit, and a 100k-step run's projected cost
over the faithful agent's.

Stored runs' wall times say little about cost: the same settings took 0.26 h and 1.4 h for a
20k-step Acrobot run in different hours of one machine (the load of its neighbours), so the
notebook's cost table mixes machines' moods. Here every kind runs in one process, interleaved.

For each task, the same random play fills one DFM agent of each kind, through the agent's own
``observe`` data path with its refits held back; at each of ``--rows`` the refit a run makes
there (its last 100 rows; the exact builder's refits are incremental) and one value iteration
are timed, then ``--decisions`` decisions from situations of the play so far (each from a fresh
episode start, the kinds interleaved over ``--rounds``; median of rounds). Random play is not the agent's data
(its states are more spread), but a fully grown tree's size follows its rows, and so do the
walks.

The projection: a run of N steps refits every 100 steps and decides at every step, so its
planning and fitting cost is the sum over its history of ms per decision and seconds per refit
at the rows it had then (piecewise linear between the measured sizes, flat below the smallest);
``ratio_100k`` is that sum over the faithful agent's, evaluation episodes aside. ``--growth G``
also projects each kind under the growing refit schedule (``refit=growing, refit_growth=G``:
refit once the new rows reach G of all rows, at least every 100; a refit costs the same
whatever the rows since the last, measured: it regrows the trees on all rows), over the
faithful agent's fixed schedule; ``--from-csv`` re-projects a table written by ``--csv``.

    python benchmarks/piece_cost.py [--tasks ...] [--rows 2000 20000 100000] [--decisions 10]
    python benchmarks/piece_cost.py --from-csv table.csv --growth 0.01
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd

from fml.agents import make_agent
from fml.envs import make_env
from fml.experiment.cost import PIECE_KINDS, projected_seconds, refit_rows, value_interval

KINDS = PIECE_KINDS
TASKS = ["CartPole-v1", "Pendulum-v1", "fml/AcrobotHeight-v1", "LunarLander-v3", "Swimmer-v5"]
REFIT_EVERY = 100


class Player:
    """Random play into one agent's model (and value) through its own ``observe``, with its
    refits held back (the benchmark fits itself). Every kind's player plays the same episodes:
    the same task seed and the same generator of actions."""

    def __init__(self, agent, seed: int):
        self.agent = agent
        self.rng = np.random.default_rng(seed)
        agent._refit_due = lambda ended: False
        self.value_fit = None
        if agent.value is not None:
            self.value_fit, agent.value.fit = agent.value.fit, lambda: None
        obs, _ = agent.env.reset(seed=seed)
        self.obs = np.asarray(obs, dtype=np.float64).ravel()
        agent.begin_episode(self.obs)
        self.situations: list[np.ndarray] = []  # the observation at every 100th step
        self.steps = 0

    def play(self, until: int) -> None:
        agent, env = self.agent, self.agent.env
        while self.steps < until:
            if self.steps % 100 == 0:
                self.situations.append(self.obs)
            a = agent.spec.sample(self.rng, ())
            nxt, r, term, trunc, _ = env.step(agent.spec.to_env(a))
            nxt = np.asarray(nxt, dtype=np.float64).ravel()
            agent.observe(self.obs, a, float(r), nxt, bool(term), bool(trunc))
            self.steps += 1
            self.obs = nxt
            if term or trunc:
                obs, _ = env.reset()
                self.obs = np.asarray(obs, dtype=np.float64).ravel()
                agent.begin_episode(self.obs)

    def timed_fits(self, n: int) -> tuple[float, float]:
        """Play to ``n - 100`` rows and fit (catching up, untimed), then the last 100 rows and
        the refit a run makes there (timed: the exact builder's refits are incremental), and
        one value iteration on all ``n`` rows (timed)."""
        agent = self.agent
        self.play(n - REFIT_EVERY)
        agent.model.fit()
        self.play(n)
        t0 = time.perf_counter()
        agent.model.fit()
        fit = time.perf_counter() - t0
        vfit = 0.0
        if self.value_fit is not None:
            t0 = time.perf_counter()
            self.value_fit()
            vfit = time.perf_counter() - t0
        return fit, vfit


def timed_decisions(agent, situations: list[np.ndarray]) -> float:
    t0 = time.perf_counter()
    for obs in situations:
        agent.begin_episode(obs)
        agent.act(obs)
    return (time.perf_counter() - t0) / len(situations)


def main() -> None:
    from fml.experiment.provenance import machine_report

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", nargs="*", default=TASKS)
    ap.add_argument("--rows", nargs="*", type=int, default=[2_000, 20_000, 100_000])
    ap.add_argument("--decisions", type=int, default=10, help="decisions per round and kind")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--kinds", default=";".join(KINDS), help="semicolon-separated kind labels")
    ap.add_argument("--csv", default="", help="also write the table here")
    ap.add_argument("--from-csv", default="", help="project a table written by --csv, no runs")
    ap.add_argument("--growth", type=float, default=0.0,
                    help="also project under the growing refit schedule at this growth")  # fmt: skip
    args = ap.parse_args()
    kinds = [k.strip() for k in args.kinds.split(";") if k.strip()]
    unknown = [k for k in kinds if k not in KINDS]
    if unknown:
        raise SystemExit(f"unknown kinds {unknown}; known: {list(KINDS)}")
    if args.from_csv:
        table = pd.read_csv(args.from_csv)
        kinds = [k for k in kinds if k in set(table["kind"])]
        report(table, kinds, int(table["rows"].max()), args.growth)
        return
    print(machine_report())
    rows_list = sorted(args.rows)
    all_rows = []
    for task in args.tasks:
        agents = {}
        for k in kinds:
            name, params = KINDS[k]
            env = make_env(task, seed=0)
            try:
                agents[k] = make_agent(name, env, 0, params)
            except Exception as exc:  # noqa: BLE001 (a kind that does not apply to this task)
                print(f"{task}: {k} skipped ({exc})")
        players = {k: Player(a, seed=0) for k, a in agents.items()}
        rng = np.random.default_rng(1)
        for n in rows_list:
            res = {}
            for k, pl in players.items():
                fit, vfit = pl.timed_fits(n)
                res[k] = {"fit_s": fit, "value_fit_s": vfit, "ms": []}
            sits = next(iter(players.values())).situations
            chosen = [sits[i] for i in rng.integers(0, len(sits), args.decisions)]
            for a in agents.values():
                timed_decisions(a, chosen[:1])  # compile, warm caches
            for _ in range(args.rounds):
                for k, a in agents.items():
                    res[k]["ms"].append(1e3 * timed_decisions(a, chosen))
            base = float(np.median(res["faithful"]["ms"])) if "faithful" in res else np.nan
            for k, r in res.items():
                ms = float(np.median(r["ms"]))
                all_rows.append({"task": task, "rows": n, "kind": k, "ms_per_decision": ms,
                                 "vs_faithful": ms / base, "fit_s": r["fit_s"],
                                 "value_fit_s": r["value_fit_s"]})  # fmt: skip
                print(f"{task:<22}{n:>8} {k:<22}{ms:>9.2f} ms ({ms / base:>5.2f}x)"
                      f"  fit {r['fit_s']:>7.3f} s  value fit {r['value_fit_s']:>6.3f} s",
                      flush=True)  # fmt: skip
    table = pd.DataFrame(all_rows)
    if args.csv:
        table.to_csv(args.csv, index=False)
    report(table, kinds, rows_list[-1], args.growth)
    print(machine_report())


def report(table: pd.DataFrame, kinds: list[str], steps: int, growth: float) -> None:
    """Print each task's projected run over the faithful agent's (and under ``growth``)."""
    intervals = {k: value_interval(*KINDS[k]) for k in kinds}
    print(f"\nprojected planning + fitting of a {steps}-step run, over the faithful agent's")
    for task, g in table.groupby("task", sort=False):
        p = projected_seconds(g, steps, intervals)
        base = p.get("faithful", np.nan)
        ratio = (p / base).round(2)
        print(
            f"{task}: faithful {base / 3600:.2f} h; "
            + ", ".join(f"{k} {v}x" for k, v in ratio.items() if k != "faithful")
        )
        if growth > 0:
            n = len(refit_rows(steps, growth, REFIT_EVERY))
            pg = (projected_seconds(g, steps, intervals, growth) / base).round(2)
            print(
                f"  growing refits ({growth:g} of the rows, {n} refits against "
                f"{steps // REFIT_EVERY}): " + ", ".join(f"{k} {v}x" for k, v in pg.items())
            )


if __name__ == "__main__":
    main()
