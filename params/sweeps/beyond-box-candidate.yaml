# Beyond the paper: a candidate for the box half of dfm_plus, on the report seeds. On the tuning
# seeds 100-102 (Pendulum, 10k, evaluation at 10k) the best row of every probe so far is iCEM
# with 2 iterations of 50 plans on 5 extra trees (beyond-planners.yaml: -183.5), ahead of the
# preset's iCEM 4 x 50 on one tree (beyond-value-box.yaml: -209.1) and of iCEM 4 x 50 on the
# ensemble (beyond-box-ensemble.yaml: -197.7); chosen by the slice's rule (the best mean
# evaluation at the goal's point). Here on report seeds 0-4, beside the preset and the faithful
# agent of beyond-goals.yaml (the same seeds, budget and evaluations).
name: beyond-box-candidate
tasks: [Pendulum-v1]
agents:
  dfm:
    - {fit_threads: 1, planner: cem, iterations: 2, population: 50, regressor: extra_trees, regressor_params: {n_estimators: 5}}
seeds: [0, 1, 2, 3, 4]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
