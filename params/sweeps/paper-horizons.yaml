# RHEA's horizon (notebook 02_planner_comparison, "RHEA's horizon") at paper scale: the faithful
# DFM agent on CartPole-v1 at horizons 5-80 (population 100), 20,000 steps, seeds 0-2, kept in
# the planner comparison's store. The notebook's paper parameters read it (computing nothing).
#   python -m fml sweep params/sweeps/paper-horizons.yaml --estimate
name: paper-horizons
tasks: [CartPole-v1]
agents:
  dfm:
    - {fit_threads: 1, horizon: 5}
    - {fit_threads: 1, horizon: 10}
    - {fit_threads: 1, horizon: 20}
    - {fit_threads: 1, horizon: 40}
    - {fit_threads: 1, horizon: 80}
seeds: [0, 1, 2]
steps: 20000
store: results/paper-planners
