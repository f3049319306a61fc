# RHEA's settings at paper scale (notebook 02_planner_comparison, "RHEA's horizon" and "Try
# this: half the mutation"): the faithful DFM agent on CartPole-v1 at horizons 5-80 (population
# 100) and at mutation rate 0.2 (the faithful 0.7 is the horizon-40 run), 20,000 steps, seeds
# 0-2, kept in the planner comparison's store. The notebook's paper parameters read it.
#   python -m fml sweep params/sweeps/paper-rhea.yaml --estimate
name: paper-rhea
tasks: [CartPole-v1]
agents:
  dfm:
    - {fit_threads: 1, horizon: 5}
    - {fit_threads: 1, horizon: 10}
    - {fit_threads: 1, horizon: 20}
    - {fit_threads: 1, horizon: 40}
    - {fit_threads: 1, horizon: 80}
    - {fit_threads: 1, mutation_rate: 0.2}
seeds: [0, 1, 2]
steps: 20000
store: results/paper-planners
