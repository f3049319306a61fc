#!/usr/bin/env bash
# Commit the paper sweep's finished runs (hourly, and before a session stops): rewrite the flat
# CSV of every stored episode, carry each unfinished run's newest checkpoint into git
# (results/paper/carry/, so that the next machine goes on from it), and commit results/paper/.
#
#   bash tools/commit_runs.sh ["message"]
#   CARRY=0 bash tools/commit_runs.sh ["message"]   # runs only, no checkpoints (hourly, mid-session)
#
# A carried checkpoint of a 9-tree task is 10-15 MB, and each carry stays in git's history: carry
# before stopping (the default), and pass CARRY=0 for the hourly commits in between (this
# machine's own checkpoints go on where a session stopped; the carry is for the next machine).
set -euo pipefail
top=$(git rev-parse --show-toplevel)
cd "$top"
py=.venv/bin/python
$py -m fml store results/paper --csv results/paper/episodes.csv.gz | sed -n 1p
if [ "${CARRY:-1}" != 0 ]; then
  $py -m fml carry save results/paper
fi
git add -A results/paper
if git diff --cached --quiet -- results/paper; then
  echo "nothing new in results/paper"
  exit 0
fi
n=$(ls results/paper/*.parquet 2>/dev/null | wc -l)
git commit -q -m "${1:-paper runs: $n stored}" -- results/paper
git log --oneline -1
