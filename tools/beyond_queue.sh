#!/usr/bin/env bash
# The sweeps issue #18 still needs before its preset is re-chosen, one after another, from the
# tag the runs are made from (tools/paper_sweep.sh: its own worktree and venv). Start it once per
# core: the processes share the store through run claims, each taking the runs the other has not
# claimed, longest first within each file.
#
#   bash tools/beyond_queue.sh CORE DEADLINE [TAG]     e.g. bash tools/beyond_queue.sh 0 03:10
#   bash tools/beyond_queue.sh estimate                 what is left, by --estimate
#   QUEUE=goals bash tools/beyond_queue.sh CORE DEADLINE   the discrete goal runs instead (below)
#   QUEUE=box bash tools/beyond_queue.sh CORE DEADLINE     the box goal runs instead (below)
#
# Stop it gracefully with `kill -TERM <python pid>` (the running run checkpoints), then
# `python -m fml carry save results/beyond` before committing results/beyond.
set -uo pipefail
# (the whole script is one function, read before it runs: bash reads a script as it goes, so an
# edit of a running queue's file would otherwise run from the wrong place)
main() {
  top=$(git rev-parse --show-toplevel)
  queue=(beyond-tuning-20k:LunarLander-v3 beyond-discrete-probe beyond-termination-probe
         beyond-tuning-20k beyond-box-discount beyond-box-value)
  # QUEUE=goals: the goal runs of the preset's re-chosen discrete half (version 2: CartPole's 10k
  # runs, then the 100k runs of the Acrobot and LunarLander); the Swimmer's 100k runs wait for the
  # box half's re-choice, which the default queue's runs decide. (From 2026-12-21 the discrete
  # 100k runs wait too: the default queue's episode-ends probe, beyond-termination-probe, is a
  # candidate for the discrete half, and if it wins they are made again with it.)
  goals=(beyond-goals-v2 beyond-goals-100k:fml/AcrobotHeight-v1,LunarLander-v3)
  # QUEUE=box: the goal runs of the re-chosen box half (version 3, from tag beyond-v7: the
  # Pendulum's 10k runs, then the Swimmer's 100k runs)
  box=(beyond-goals-v3 beyond-goals-100k:Swimmer-v5)
  [ "${QUEUE:-choice}" = goals ] && queue=("${goals[@]}")
  [ "${QUEUE:-choice}" = box ] && queue=("${box[@]}")
  if [ "${1:-}" = estimate ]; then  # what the queue has left, file by file (no compute)
    for f in beyond-tuning-20k beyond-discrete-probe beyond-termination-probe \
             beyond-box-discount beyond-box-value beyond-goals-v2 beyond-goals-v3 \
             beyond-goals-100k; do
      "$top/.venv/bin/python" -m fml sweep "$top/params/sweeps/$f.yaml" \
        --store "$top/results/beyond" --estimate | grep -E "^sweep|^total|^in progress"
    done
    exit 0
  fi
  core=${1:?core}
  deadline=${2:?deadline (HH:MM)}
  # the deadline as a time (today, else tomorrow: a queue started before midnight with a
  # deadline after it must not stop at its first check, as it once did)
  [[ "$deadline" =~ ^[0-9]{1,2}:[0-9]{2}$ ]] || { echo "deadline: expected HH:MM, got $deadline" >&2; exit 2; }
  end=$(date -d "$deadline" +%s)
  [ "$end" -gt "$(date +%s)" ] || end=$((end + 86400))
  tag=${3:-beyond-v6}
  [ "${QUEUE:-choice}" = box ] && tag=${3:-beyond-v7}
  # (the queue, above: sweep file[:task]. The discrete half's rows first, LunarLander's being the
  # last it waits for, so that its re-choice, and then its 100k goal runs, need not wait for the
  # Swimmer's)
  for entry in "${queue[@]}"; do
    f=${entry%%:*}
    only=()
    [ "$f" != "$entry" ] && only=(--tasks "${entry#*:}")
    STORE=results/beyond bash "$top/tools/paper_sweep.sh" "$tag" "$top/params/sweeps/$f.yaml" \
      "$core" "$deadline" --partial "${only[@]}" || echo "$entry: sweep exited with $?"
    [ "$(date +%s)" -lt "$end" ] || break
  done
}
main "$@"; exit $?  # (one line: bash reads no further line of this file once main returns)
