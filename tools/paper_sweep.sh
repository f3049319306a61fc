#!/usr/bin/env bash
# Run the paper-scale sweep from its own git worktree, at a tagged commit, with its own venv, so
# that work in progress, a relock or `make clean` in the development checkout never touches it.
# Finished runs land in THIS checkout's results/paper/ (tracked in git): commit them from here.
# STORE=results/paper-planners (a path in this checkout) sends them to another tracked store, for
# the sweep files that keep their own (params/sweeps/paper-planners.yaml).
#
#   bash tools/paper_sweep.sh [TAG] [SWEEP_FILE] [CORES] [DEADLINE] [SWEEP OPTIONS...]
#   e.g. bash tools/paper_sweep.sh paper-v7 params/sweeps/paper.yaml 1 18:20 --partial
#        bash tools/paper_sweep.sh paper-v4 params/sweeps/paper.yaml 0 18:20 --partial --agents dfm
#
# TAG: the commit the runs are made from (default: the newest tag paper-v*). CORES: a taskset
# core list, one run per core (default 1: the second core, leaving core 0 for development).
# DEADLINE: no run starts that would not end by then (2h, 90m or HH:MM; default: none), and the
# running ones checkpoint and stop at it (from paper-v2 on; `--partial` starts long runs anyway).
# Further arguments go to `python -m fml sweep` (e.g. --partial, --checkpoint-every 10m, and from
# paper-v4 on --agents dfm: one process per group of agents, both on the one store).
# Before committing finished runs, `python -m fml carry save results/paper` copies each unfinished
# run's newest checkpoint into results/paper/carry/ (tracked), so that the next machine goes on
# from it; this script puts them back before the sweep starts.
set -euo pipefail
top=$(git rev-parse --show-toplevel)
tag=${1:-$(git -C "$top" tag --list 'paper-v*' --sort=-v:refname | head -1)}
sweep=${2:-params/sweeps/paper.yaml}
# a path from here (the sweep runs from the tag's worktree, which may not have a newer file)
[ -e "$sweep" ] && sweep=$(realpath "$sweep")
cores=${3:-1}
deadline=${4:-}
shift $(( $# < 4 ? $# : 4 ))
if [ -z "$tag" ] || ! git -C "$top" rev-parse -q --verify "$tag^{commit}" >/dev/null; then
  # a clone without the tag: recreate it from the commit the stored runs were made from
  tag=${tag:-paper-v7}
  sha=$(awk -v t="$tag" '$1 == t {print $2}' "$top/params/sweeps/paper.commit")
  [ -n "$sha" ] || { echo "no commit for tag $tag in params/sweeps/paper.commit" >&2; exit 2; }
  git -C "$top" tag "$tag" "$sha"
fi
wt="$top/../fml-$tag"
if [ ! -d "$wt" ]; then
  git -C "$top" worktree add --detach "$wt" "$tag"
fi
[ "$(git -C "$wt" rev-parse HEAD)" = "$(git -C "$top" rev-parse "$tag^{commit}")" ] \
  || { echo "$wt is not at $tag" >&2; exit 2; }
make -C "$wt" venv
# checkpoints of unfinished runs carried in git from another machine (python -m fml carry save)
# go back where the sweep looks for them first
make -C "$top" venv >/dev/null
store="$top/${STORE:-results/paper}"
"$top/.venv/bin/python" -m fml carry restore "$store"
n=$(echo "$cores" | tr ',' '\n' | wc -l)
args=(sweep "$sweep" --store "$store" --n-jobs "$n" --quiet)
[ -n "$deadline" ] && args+=(--deadline "$deadline")
args+=("$@")
cd "$wt"
echo "paper sweep: $sweep from $tag ($(git rev-parse --short HEAD)) on cores $cores into $store"
exec taskset -c "$cores" nice -n 5 .venv/bin/python -m fml "${args[@]}"
