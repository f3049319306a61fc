# Beyond the paper, piece 6: the planners on the single-tree model and on the 5-member ensemble,
# at the faithful agent's budget of 4,000 model steps per decision (horizon 40): RHEA's one
# generation of 100 plans (the faithful agent's), iCEM's 2 iterations of 50, MPPI's one of 100
# (box actions only: skipped on CartPole). Tuning seeds 100-102, 10,000 steps, 10 evaluation
# episodes at 5k and 10k, as beyond-tuning.yaml: its faithful and ensemble runs are the RHEA rows
# here (the same run ids, stored), so 18 new runs (~0.6 core-hours: python -m fml sweep
# params/sweeps/beyond-planners.yaml --estimate). Notebook 04's paper scale reads it
# (studies.planner_variants builds the same variants from its parameters and checks the budgets).
name: beyond-planners
tasks: [CartPole-v1, Pendulum-v1]
agents:
  dfm:
    - {fit_threads: 1}                                                                       # RHEA on one tree
    - {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}}          # RHEA on 5 extra trees
    - {fit_threads: 1, planner: cem, iterations: 2, population: 50}
    - {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, planner: cem, iterations: 2, population: 50}
    - {fit_threads: 1, planner: mppi, iterations: 1, population: 100}
    - {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, planner: mppi, iterations: 1, population: 100}
seeds: [100, 101, 102]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
skip_incompatible: true
