# Notebook 02_planner_comparison's "Try this: the Pendulum's gap" at paper scale: the learned-
# model RHEA at the largest budget (16,000 model steps a decision) trained twice as long as the
# planner comparison (40,000 steps), seeds 0-2, in the planner comparison's store.
#   python -m fml sweep params/sweeps/paper-longer.yaml --estimate
name: paper-longer
tasks: [Pendulum-v1]
agents:
  dfm:
    - {fit_threads: 1, planner: rhea, budget: 16000, horizon: 40}
seeds: [0, 1, 2]
steps: 40000
store: results/paper-planners
