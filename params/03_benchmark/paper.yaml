# the full protocol, from the committed paper-scale runs (results/paper/): nothing is computed;
# runs the store lacks are listed with their estimated cost (run them: bash tools/paper_sweep.sh)
sweep_files: [params/sweeps/paper.yaml, params/sweeps/paper-more.yaml]
compute: false
n_jobs: 2
n_boot: 1000
