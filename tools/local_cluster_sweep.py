"""Start a Dask LocalCluster and run a sweep file on it through the CLI (``--scheduler``).

python tools/local_cluster_sweep.py FILE STORE
"""

import subprocess
import sys

if __name__ == "__main__":
    from distributed import LocalCluster

    file, store = sys.argv[1], sys.argv[2]
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        print("scheduler:", cluster.scheduler_address, flush=True)
        cmd = [sys.executable, "-m", "fml", "sweep", file, "--store", store,
               "--scheduler", cluster.scheduler_address, "--quiet"]  # fmt: skip
        sys.exit(subprocess.run(cmd).returncode)
