"""Command line: ``python -m fml envs | agents | train | reproduce``."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import pandas as pd

from fml.envs import UnknownTaskError, task_listing
from fml.experiment.checkpoint import parse_every
from fml.registry import UnknownNameError
from fml.settings import ConfigError, parse_assignments

USER_ERRORS = (ConfigError, UnknownTaskError, UnknownNameError, FileNotFoundError)


def load_agent_params(path: str) -> dict:
    """A YAML mapping of agent parameters (read with the safe loader)."""
    import yaml

    try:
        data = yaml.safe_load(Path(path).read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"{path}: cannot read agent parameters: {exc}") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: agent parameters must be a mapping, got {type(data).__name__}")
    return dict(data)


def _cmd_envs(args: argparse.Namespace) -> int:
    print("The study's tasks (any gymnasium id with a Box observation space works too):")
    print(task_listing())
    return 0


def _print_fields(rows, indent: str = "    ") -> None:
    for name, tp, default, doc in rows:
        print(f"{indent}{name} ({tp}) = {default!r}")
        if doc:
            print(f"{indent}    {doc}")


def _cmd_agents(args: argparse.Namespace) -> int:
    from fml.agents import AGENTS
    from fml.agents.dfm import DFMConfig
    from fml.models import ModelConfig
    from fml.planners import PLANNERS
    from fml.settings import describe

    for entry in AGENTS:
        spaces = ", ".join(entry.meta.get("spaces", ()))
        print(f"{entry.name}: {entry.description} [{spaces}]")
        if "preset" in entry.meta:
            print(f"  {entry.config_cls.__name__}'s parameters, preset: {entry.meta['preset']}")
            if "preset_versions" in entry.meta:
                now, every = entry.meta["preset_versions"]
                print(f"  (version {now} of {every}; another by --set preset=N)")
        elif entry.config_cls is DFMConfig:
            rows = [r for r in describe(DFMConfig) if r[0] not in ("model", "planner_config")]
            _print_fields(rows)
            print("  model parameters:")
            _print_fields(describe(ModelConfig))
            for planner in PLANNERS:
                print(f"  planner {planner.name!r} parameters ({planner.description}):")
                _print_fields(describe(planner.config_cls))
        else:
            _print_fields(describe(entry.config_cls))
    return 0


def train_checkpointing(out: Path, every: str | None, resume: bool):
    """The checkpoint policy of ``train --out OUT``: files ``OUT/checkpoint-*.pkl``; without
    ``resume``, checkpoints left there by an earlier run are removed first."""
    from fml.experiment import checkpoint

    steps, secs = parse_every(every)
    if steps == 0:
        if resume:
            raise ConfigError("--resume needs checkpoints; drop --checkpoint-every 0")
        return None
    if not resume and checkpoint.checkpoints(out):
        print(f"removing the checkpoints of an earlier run in {out} (pass --resume to continue it)")
        checkpoint.clear(out)
    if resume and not checkpoint.checkpoints(out):
        print(f"--resume: no checkpoint in {out}; starting from the beginning")
    return checkpoint.Checkpointing(folder=out, every_steps=steps, every_seconds=secs)


def _cmd_train(args: argparse.Namespace) -> int:
    from fml.analysis.metrics import last_n_mean
    from fml.experiment.checkpoint import RunInterrupted
    from fml.experiment.provenance import git_commit, package_versions
    from fml.experiment.train import prepare, run

    params = load_agent_params(args.params) if args.params else {}
    params.update(parse_assignments(args.set))
    at = None
    if args.evaluate_at:
        try:
            at = [int(x) for x in args.evaluate_at.split(",") if x.strip()]
        except ValueError:
            raise ConfigError(f"--evaluate-at: expected steps like 5000,10000, got "
                              f"{args.evaluate_at!r}") from None  # fmt: skip
    swaps = [x.strip() for x in (args.evaluate_swaps or "").split(",") if x.strip()]
    if swaps and at is None:
        raise ConfigError("--evaluate-swaps needs --evaluate-at (the points it is evaluated at)")
    spec = prepare(args.agent, args.env, args.steps, args.seed, params, evaluate_at=at,
                   evaluate_episodes=args.evaluate_episodes, evaluate_swaps=swaps)  # fmt: skip
    out = Path(args.out)
    policy = train_checkpointing(out, args.checkpoint_every, args.resume)
    try:
        result = run(spec, progress=not args.quiet, checkpointing=policy)
    except RunInterrupted as exc:
        print(f"stopped at step {exc.step} of {spec.steps}; checkpoint {exc.path}; continue "
              "with the same command and --resume")  # fmt: skip
        return 3
    out.mkdir(parents=True, exist_ok=True)
    result.episodes.to_csv(out / "episodes.csv", index=False)
    if result.evaluations is not None:
        result.evaluations.to_csv(out / "evaluations.csv", index=False)
    if result.swaps is not None:
        result.swaps.to_csv(out / "swaps.csv", index=False)
    meta = {
        **spec.as_dict(),
        "params": params,
        "wall_seconds": result.wall_seconds,
        "timings": result.timings,
        "episodes": len(result.episodes),
        "package_versions": package_versions(),
        "git_commit": git_commit(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    (out / "run.json").write_text(json.dumps(meta, indent=2, default=str) + "\n")
    if args.save:
        from fml.experiment.saved import save_agent

        save_agent(result.agent, out / "agent")
    pooled = last_n_mean(result.episodes) if len(result.episodes) else None
    # nan when no episode finished (the budget cut the first one)
    last10 = float(pooled.iloc[0]) if pooled is not None and len(pooled) else float("nan")
    split = ", ".join(
        f"{k} {v:.1f}s" for k, v in result.timings.items() if k in ("plan", "fit", "env")
    )
    print(f"{len(result.episodes)} episodes in {result.wall_seconds:.1f}s ({split}); wrote {out}")
    print(f"last10_mean={last10:.2f}")
    if result.evaluations is not None:
        for step, g in result.evaluations.groupby("step"):
            print(f"evaluation at {step} steps: mean {g['return'].mean():.2f} over {len(g)} "
                  f"deterministic episodes")  # fmt: skip
    if result.swaps is not None:
        for (step, cond), g in result.swaps.groupby(["step", "condition"], sort=False):
            print(f"  at {step} steps, {cond}: mean {g['return'].mean():.2f}")
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from fml.experiment.saved import evaluate, load_run

    agent, meta = load_run(args.run_dir)
    table = evaluate(agent, meta["task"], args.episodes, args.seed)
    print(f"{meta['agent']} on {meta['task']} (trained {meta['steps']} steps, seed "
          f"{meta['seed']}): {args.episodes} deterministic episodes from seed {args.seed}")  # fmt: skip
    print(table.to_string(index=False))
    ret = table["return"]
    print(f"eval_mean={ret.mean():.2f} eval_std={ret.std(ddof=0):.2f}")
    return 0


def _cmd_model_error(args: argparse.Namespace) -> int:
    from fml.experiment.checkpoint import read
    from fml.experiment.shortfall import model_error_study, model_error_summary, sweep_params

    params = parse_assignments(args.set)
    if args.sweep:
        head, _ = read(Path(args.checkpoint))
        params = {**sweep_params(args.sweep, head["run_id"]), **params}
    fields = parse_assignments(args.refit)
    refits = {", ".join(args.refit): fields} if fields else None
    errors, line = model_error_study(args.checkpoint, params, args.episodes, args.horizon,
                                     args.max_starts, args.folder, refits=refits)  # fmt: skip
    print(line)
    depths = sorted({1, 10, int(errors["depth"].max())})
    print(model_error_summary(errors, depths).round(3).to_string(index=False))
    return 0


def _cmd_shortfall(args: argparse.Namespace) -> int:
    from fml.experiment.shortfall import CONDITIONS, shortfall_study, shortfall_table

    params = parse_assignments(args.set)
    try:
        seeds = [int(x) for x in args.seeds.split(",") if x.strip()]
    except ValueError:
        raise ConfigError(f"--seeds: expected seeds like 0,1,2, got {args.seeds!r}") from None
    conditions = ([c.strip() for c in args.conditions.split(",") if c.strip()]
                  if args.conditions else list(CONDITIONS))  # fmt: skip
    runs, summary = shortfall_study(args.agent, params, {args.env: args.steps}, seeds,
                                    args.episodes, conditions, args.folder,
                                    progress=not args.quiet)  # fmt: skip
    print(summary)
    print(shortfall_table(runs).round(1).to_string(index=False))
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from fml.experiment.notebooks import EXECUTED_DIR, reproduce
    from fml.paths import SCALE_FIGURES

    t0 = time.perf_counter()
    done = reproduce(args.scale, args.notebooks or None, parse_assignments(args.set))
    print(f"\nran {len(done)} notebooks at scale {args.scale!r} in {time.perf_counter() - t0:.0f}s "
          f"({', '.join(f'{n} {s:.0f}s' for n, s in done)}); executed copies in {EXECUTED_DIR}")  # fmt: skip
    folder = SCALE_FIGURES[args.scale] if args.scale in SCALE_FIGURES else SCALE_FIGURES["default"]
    figs = sorted(p.name for p in folder.glob("*") if p.is_file())
    print(f"{folder} ({len(figs)} files): {', '.join(figs)}")
    table = folder / "table2.md"
    if table.exists():
        print(f"\nTable II ({table}):")
        print(table.read_text())
    return 0


def _cmd_study(args: argparse.Namespace) -> int:
    from fml.experiment.study import small_study

    table, summary = small_study(
        steps=args.steps, seeds=list(range(args.seeds)), progress=not args.quiet
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "episodes.csv", index=False)
    summary.to_csv(out / "summary.csv", index=False)
    with pd.option_context("display.width", 120, "display.max_columns", 20):
        print(summary.to_string(index=False))
    print(f"wrote {out / 'episodes.csv'} and {out / 'summary.csv'}")
    return 0


def parse_deadline(text: str, now: float | None = None) -> float:
    """``2h``, ``90m``, ``45s`` from now, or a clock time ``HH:MM`` (today, else tomorrow), as
    seconds since the epoch."""
    import re

    now = time.time() if now is None else now
    m = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([hms])\s*", text)
    if m:
        return now + float(m.group(1)) * {"h": 3600, "m": 60, "s": 1}[m.group(2)]
    m = re.fullmatch(r"\s*(\d{1,2}):(\d{2})\s*", text)
    if m and int(m.group(1)) < 24 and int(m.group(2)) < 60:
        t = time.localtime(now)
        target = time.mktime((t.tm_year, t.tm_mon, t.tm_mday, int(m.group(1)), int(m.group(2)),
                              0, 0, 0, -1))  # fmt: skip
        return target if target > now else target + 86400
    raise ConfigError(f"--deadline: expected e.g. 2h, 90m, 45s or a clock time HH:MM, got {text!r}")


def _cmd_sweep(args: argparse.Namespace) -> int:
    from fml.experiment.sweep import estimate_sweep, sweep

    store = Path(args.store).resolve() if args.store else None
    if args.estimate:
        print(
            estimate_sweep(
                args.file, store=store, n_jobs=args.n_jobs, agents=args.agents, tasks=args.tasks
            )
        )
        return 0
    deadline = parse_deadline(args.deadline) if args.deadline else None
    report = sweep(args.file, store=store, n_jobs=args.n_jobs, scheduler=args.scheduler,
                   progress=not args.quiet, deadline=deadline,
                   checkpoint_every=parse_every(args.checkpoint_every)
                   if args.checkpoint_every else None, partial=args.partial,
                   agents=args.agents, tasks=args.tasks)  # fmt: skip
    print(report.summary())
    return 0 if report.ok else 1


def _cmd_store(args: argparse.Namespace) -> int:
    from fml.experiment.store import ResultsStore
    from fml.paths import RESULTS_DIR

    store = ResultsStore(Path(args.dir) if args.dir else RESULTS_DIR)
    if args.check:
        bad = store.check(move=True)
        for path, err in bad:
            print(f"CORRUPT {path.name}: {err} -> moved to {store.path / '.corrupt'}")
        print(f"checked {len(store.files()) + len(bad)} run files in {store.path}: "
              f"{len(bad)} corrupt" + (" (the next sweep computes them again)" if bad else ""))  # fmt: skip
        return 0
    if args.merge:
        try:
            done = store.merge(args.merge)
        except ValueError as exc:
            print(f"merge refused: {exc}", file=sys.stderr)
            return 2
        print(f"merged into {store.path}: {len(done['copied'])} runs copied, "
              f"{len(done['same'])} already there (identical)")  # fmt: skip
        return 0
    index = store.index()
    if args.csv:
        table = store.load()
        table.to_csv(args.csv, index=False)  # compressed when the name ends in .gz
        print(f"wrote {len(table)} episodes of {table['run_id'].nunique()} runs to {args.csv}")
    with pd.option_context("display.width", 160, "display.max_columns", 20,
                           "display.max_colwidth", 60):  # fmt: skip
        print(
            index.drop(columns=["created", "config"]).to_string(index=False)
            if len(index)
            else "empty"
        )
        if args.table2 and len(index):
            from fml.analysis.tables import table2, to_markdown

            table = table2(store.load())
            ok = index[index["status"] == "ok"]
            wall = ok.groupby(["task", "agent"])["wall_s"].mean().rename("wall_s").reset_index()
            table = table.merge(wall, on=["task", "agent"], how="left")
            print()
            print(to_markdown(table))
    return 0


def _cmd_carry(args: argparse.Namespace) -> int:
    from fml.experiment import carry

    fn = carry.save if args.action == "save" else carry.restore
    for line in fn(Path(args.dir)) or [f"{args.action}: nothing to do"]:
        print(line)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m fml", description="Forward model learning for motion control: a study."
    )
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("envs", help="list the study's tasks").set_defaults(func=_cmd_envs)
    sub.add_parser("agents", help="list agents and their parameters").set_defaults(func=_cmd_agents)
    t = sub.add_parser("train", help="train one agent on one task; write episodes.csv, run.json")
    t.add_argument("--env", required=True, help="task name (python -m fml envs)")
    t.add_argument("--agent", required=True, help="agent name (python -m fml agents)")
    t.add_argument("--steps", type=int, required=True, help="environment-step budget")
    t.add_argument("--seed", type=int, default=0, help="run seed (non-negative integer)")
    t.add_argument("--out", default="runs/latest", help="output folder")
    t.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="agent parameter (repeatable)"
    )
    t.add_argument("--params", help="YAML file of agent parameters (--set wins over it)")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.add_argument("--checkpoint-every", metavar="N|TIME",
                   help="checkpoint every N steps or every TIME (5m, 300s); 0: never "
                        "(default 5m; step-wise agents)")  # fmt: skip
    t.add_argument(
        "--resume",
        action="store_true",
        help="continue from the newest checkpoint in --out (same config and seed)",
    )
    t.add_argument("--evaluate-at", metavar="N,N,...",
                   help="also play deterministic evaluation episodes after these training steps "
                        "(written to --out/evaluations.csv)")  # fmt: skip
    t.add_argument("--evaluate-swaps", metavar="CONDITION,...",
                   help="DFM agents: at every --evaluate-at point also evaluate the agent with "
                        "'true simulator', 'planner x4', 'true simulator + planner x4', 'without the "
                        "value' (swaps.csv)")  # fmt: skip
    t.add_argument("--evaluate-episodes", type=int, default=10,
                   help="episodes per evaluation (default 10)")  # fmt: skip
    t.add_argument(
        "--save",
        action="store_true",
        help="keep the trained agent in --out/agent (python -m fml evaluate OUT)",
    )
    t.set_defaults(func=_cmd_train)
    e = sub.add_parser("evaluate", help="deterministic episodes of an agent saved by train --save")
    e.add_argument("run_dir", help="the train --out folder of a run trained with --save")
    e.add_argument("--episodes", type=int, default=10, help="number of episodes (default 10)")
    e.add_argument("--seed", type=int, default=0, help="seed of the first reset (default 0)")
    e.set_defaults(func=_cmd_evaluate)
    f = sub.add_parser("shortfall", help="why a trained DFM agent falls short: evaluate it with "
                       "the true simulator, 4x the plans, no value (docs/beyond-the-paper.md)")  # fmt: skip
    f.add_argument("--env", required=True, help="task name (python -m fml envs)")
    f.add_argument("--agent", default="dfm_plus", help="a DFM agent (default dfm_plus)")
    f.add_argument("--steps", type=int, required=True, help="training steps before evaluating")
    f.add_argument("--seeds", default="0", help="run seeds, comma-separated (default 0)")
    f.add_argument("--episodes", type=int, default=10, help="evaluation episodes (default 10)")
    f.add_argument("--conditions", help="comma-separated (default: all of fml.experiment."
                   "shortfall.CONDITIONS)")  # fmt: skip
    f.add_argument("--set", action="append", metavar="KEY=VALUE", help="agent parameter")
    f.add_argument("--folder", default="results/beyond/shortfall",
                   help="where the tables are kept (default results/beyond/shortfall)")  # fmt: skip
    f.add_argument("--quiet", action="store_true", help="no progress bar")
    f.set_defaults(func=_cmd_shortfall)
    g = sub.add_parser("model-error", help="a DFM run's model at a checkpoint: its open-loop "
                       "error along the run's own evaluation episodes (docs/beyond-the-paper.md)")  # fmt: skip
    g.add_argument("checkpoint", help="a checkpoint file: <store>/.checkpoints/<run_id>/"
                   "checkpoint-*.pkl, or a carried <store>/carry/<run_id>/*.pkl.xz")  # fmt: skip
    g.add_argument("--sweep", help="the sweep file that made the run (its parameters)")
    g.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="agent parameter (the run's; --sweep gives them)")  # fmt: skip
    g.add_argument("--refit", action="append", metavar="KEY=VALUE",
                   help="also a model of other settings (ModelConfig fields, e.g. "
                   "reward_from=transition) fitted on the same rows, along the same path")  # fmt: skip
    g.add_argument("--episodes", type=int, default=3, help="episodes played (default 3)")
    g.add_argument("--horizon", type=int, help="rollout depth (default: the planner's horizon)")
    g.add_argument("--max-starts", type=int, default=200,
                   help="start steps rolled from (default 200)")  # fmt: skip
    g.add_argument("--folder", default="results/beyond/shortfall",
                   help="where the table is kept (default results/beyond/shortfall)")  # fmt: skip
    g.set_defaults(func=_cmd_model_error)
    w = sub.add_parser("sweep", help="run or resume a sweep from a params file")
    w.add_argument("file", help="sweep params file (YAML)")
    w.add_argument("--store", help="results folder (default: the file's 'store' or results/)")
    w.add_argument("--n-jobs", type=int, help="local worker processes (default: all cores)")
    w.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    w.add_argument("--estimate", action="store_true",
                   help="print the estimated cost per cell and in total; run nothing")  # fmt: skip
    w.add_argument("--deadline", help="start no run that cannot end by then, and checkpoint "
                   "and stop the running ones at it: 2h, 90m or HH:MM")  # fmt: skip
    w.add_argument(
        "--agents",
        type=lambda t: [a for a in t.split(",") if a],
        help="only these agents' runs, comma-separated (e.g. dfm or dqn,sarsa)",
    )
    w.add_argument(
        "--tasks",
        type=lambda t: [a for a in t.split(",") if a],
        help="only these tasks' runs, comma-separated (e.g. CartPole-v1,Pendulum-v1)",
    )
    w.add_argument("--partial", action="store_true",
                   help="with --deadline: start runs even if they cannot end by then (they "
                        "checkpoint at the deadline and continue next time)")  # fmt: skip
    w.add_argument(
        "--checkpoint-every",
        metavar="N|TIME",
        help="checkpoint runs every N steps or TIME (5m); 0: never (default 5m)",
    )
    w.set_defaults(func=_cmd_sweep)
    st = sub.add_parser("store", help="list the runs in a results store")
    st.add_argument("dir", nargs="?", help="results folder (default: results/)")
    st.add_argument(
        "--table2",
        action="store_true",
        help="also print Table II (last-10 mean per task and agent, paper's value, mean wall s)",
    )
    st.add_argument(
        "--check",
        action="store_true",
        help="read every run file; move unreadable ones to .corrupt/ (recomputed)",
    )
    st.add_argument(
        "--merge",
        nargs="+",
        metavar="SRC",
        help="copy the runs of these stores into DIR (refuses conflicting runs)",
    )
    st.add_argument("--csv", metavar="FILE",
                    help="also write every episode of every ok run to one flat CSV (.gz: gzipped)")  # fmt: skip
    st.set_defaults(func=_cmd_store)
    c = sub.add_parser(
        "carry", help="carry unfinished runs' checkpoints in git (save) or back (restore)"
    )
    c.add_argument("action", choices=["save", "restore"])
    c.add_argument(
        "dir", nargs="?", default="results/paper", help="results store (default: results/paper)"
    )
    c.set_defaults(func=_cmd_carry)
    r = sub.add_parser("reproduce", help="run every notebook with papermill; regenerate figures/")
    r.add_argument("--scale", default="default", help="smoke | default | paper")
    r.add_argument("--notebooks", nargs="*", help="only these notebooks (default: all)")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="notebook parameter over the scale's file (repeatable; every notebook run "
                        "must have it), e.g. --set compute=true")  # fmt: skip
    r.set_defaults(func=_cmd_reproduce)
    q = sub.add_parser("study", help="a small study through the CLI: random and DFM agents")
    q.add_argument("--steps", type=int, default=3000, help="steps per run")
    q.add_argument("--seeds", type=int, default=2, help="number of seeds (0..N-1)")
    q.add_argument("--out", default="results/study", help="output folder")
    q.add_argument("--quiet", action="store_true")
    q.set_defaults(func=_cmd_study)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except USER_ERRORS as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
