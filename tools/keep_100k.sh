#!/usr/bin/env bash
# Beside the 100k goal runs of issue #18 (tools/beyond_queue.sh): keep what each run's model
# error needs, and measure it when the run is stored. A finished run keeps no checkpoint, so
# this copies each dfm_plus checkpoint past 90,000 steps to KEEP (default /work/keep/ckpt) while
# the run goes on; once the run's results file is in the store it takes the last kept one and
#   - runs `python -m fml model-error` on it (with the refit reward_from=transition),
#   - on LunarLander also tools/lunar_dispersion.py (the engines' dispersion floor),
#   - keeps it compressed in results/beyond/kept/<run>/ (tracked: commit it with the run).
# Each step is skipped when its output exists, so it may be stopped and started at any time.
#
#   nohup bash tools/keep_100k.sh [KEEP] > /work/logs/keep.log 2>&1 &
#
# The measurements take one core for 4-10 minutes a run, beside the queues.
set -uo pipefail
main() {
  top=$(git rev-parse --show-toplevel)
  keep=${1:-/work/keep/ckpt}
  store=$top/results/beyond
  sweep=$top/params/sweeps/beyond-goals-100k.yaml
  py=$top/.venv/bin/python
  while true; do
    for f in "$store"/.checkpoints/*dfm_plus*/checkpoint-*.pkl; do
      [ -e "$f" ] || continue
      step=$(basename "$f" .pkl | sed 's/checkpoint-0*//')
      run=$(basename "$(dirname "$f")")
      if [ "$step" -ge 90000 ] && [ ! -e "$keep/$run/$(basename "$f")" ]; then
        sleep 5  # let the writer finish
        mkdir -p "$keep/$run" && cp "$f" "$keep/$run/" && echo "$(date +%T) kept $run $step"
      fi
    done
    for d in "$keep"/*dfm_plus*/; do
      [ -d "$d" ] || continue
      run=$(basename "$d")
      [ -e "$store/$run.parquet" ] || continue  # still running
      last=$(ls "$d"checkpoint-*.pkl 2>/dev/null | tail -1)
      [ -n "$last" ] || continue
      step=$(basename "$last" .pkl | sed 's/checkpoint-0*//')
      out=$store/shortfall
      if ! ls "$out/${run}__model_error__${step}__"*.csv > /dev/null 2>&1; then
        echo "$(date +%T) model-error $run $step"
        (cd "$top" && "$py" -m fml model-error "$last" --sweep "$sweep" \
          --refit reward_from=transition) || echo "$(date +%T) model-error $run failed: $?"
      fi
      disp=$out/${run}__dispersion__${step}.csv
      if [[ "$run" == LunarLander* ]] && [ ! -e "$disp" ]; then
        echo "$(date +%T) dispersion $run $step"
        (cd "$top" && "$py" tools/lunar_dispersion.py "$last" --sweep "$sweep" --starts 100 \
          --draws 8 --csv "$disp") || echo "$(date +%T) dispersion $run failed: $?"
      fi
      kept=$store/kept/$run/$(basename "$last").xz
      if [ ! -e "$kept" ]; then
        mkdir -p "$(dirname "$kept")" && xz -6 -k -c "$last" > "$kept.part" && mv "$kept.part" "$kept" &&
          echo "$(date +%T) compressed $run $step"
      fi
    done
    sleep 60
  done
}
main "$@"; exit $?  # (one line: bash reads no further line of this file once main returns)
