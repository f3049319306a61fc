# Beyond the paper: the box half of dfm_plus (iCEM, 4 iterations of 50 plans) on the 5-member
# ensemble instead of one tree. beyond-planners.yaml found iCEM on 5 extra trees the best
# Pendulum row at 4,000 model steps (-183.5 at 10k, tuning seeds); this asks whether the preset's
# 8,000 gain as much. Tuning seeds 100-102, 10,000 steps, 10 evaluation episodes at 5k and 10k
# (the preset's own tuning runs are in beyond-value-box.yaml: -214.8 / -209.1).
name: beyond-box-ensemble
tasks: [Pendulum-v1]
agents:
  dfm:
    - {fit_threads: 1, planner: cem, iterations: 4, population: 50, regressor: extra_trees, regressor_params: {n_estimators: 5}}
seeds: [100, 101, 102]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
