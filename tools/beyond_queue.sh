#!/usr/bin/env bash
# The sweeps issue #18 still needs before its preset is re-chosen, one after another, from the
# tag the runs are made from (tools/paper_sweep.sh: its own worktree and venv). Start it once per
# core: the processes share the store through run claims, each taking the runs the other has not
# claimed, longest first within each file.
#
#   bash tools/beyond_queue.sh CORE DEADLINE [TAG]     e.g. bash tools/beyond_queue.sh 0 03:10
#
# Stop it gracefully with `kill -TERM <python pid>` (the running run checkpoints), then
# `python -m fml carry save results/beyond` before committing results/beyond.
set -uo pipefail
core=${1:?core}
deadline=${2:?deadline (HH:MM)}
tag=${3:-beyond-v5}
top=$(git rev-parse --show-toplevel)
files=(beyond-tuning-20k beyond-discrete-probe beyond-box-discount beyond-box-value)
for f in "${files[@]}"; do
  STORE=results/beyond bash "$top/tools/paper_sweep.sh" "$tag" "$top/params/sweeps/$f.yaml" \
    "$core" "$deadline" --partial || echo "$f: sweep exited with $?"
  [ "$(date +%H:%M)" \< "$deadline" ] || break
done
