#!/usr/bin/env bash
# Demonstrates the sweep contract: run locally, kill part-way, resume, and the same sweep on a
# Dask LocalCluster into a second store; then lists both stores. Usage: bash tools/sweep_demo.sh
set -u
PY=${PY:-.venv/bin/python}
DEMO=$(mktemp -d)
FILE=params/sweeps/example.yaml
echo "== 1. local sweep, killed after 12 s"
timeout -s KILL 12 $PY -m fml sweep $FILE --store "$DEMO/local" --n-jobs 2 --quiet
echo "(exit $?: killed)"; $PY -m fml store "$DEMO/local"
ls -a "$DEMO/local" | grep -c '^\.tmp-' | sed 's/^/temporary files left: /'
echo "== 2. the same sweep again: finished runs are reused, the rest run"
$PY -m fml sweep $FILE --store "$DEMO/local" --n-jobs 2 --quiet
echo "== 3. the same sweep on a Dask LocalCluster"
$PY tools/local_cluster_sweep.py $FILE "$DEMO/dask"
$PY -m fml store "$DEMO/dask"
echo "== 4. identical episode tables?"
$PY - "$DEMO" <<'PY'
import sys
import pandas as pd
from fml.experiment import ResultsStore
a = ResultsStore(sys.argv[1] + "/local").load().sort_values(["run_id", "episode"]).reset_index(drop=True)
b = ResultsStore(sys.argv[1] + "/dask").load().sort_values(["run_id", "episode"]).reset_index(drop=True)
pd.testing.assert_frame_equal(a, b)
print(f"local and Dask stores hold identical episode tables ({len(a)} episodes, {a.run_id.nunique()} runs)")
PY
rm -rf "$DEMO"
