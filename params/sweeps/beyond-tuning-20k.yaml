# Beyond the paper: the ablation at 20,000 steps on all five tasks (the same seven variants and
# tuning seeds 100-102 as beyond-tuning.yaml, and the dfm_plus preset), evaluated at 5k, 10k and
# 20k steps. A DFM run does not depend on its budget (the same episodes and evaluations up to any
# step), so these runs also give the 10k point of the Acrobot, LunarLander and the Swimmer
# (studies.ablation_runs takes the longest stored run of each variant, task and seed, and checks
# that the evaluations it shares with a shorter one are identical). Costly: the 9-tree tasks'
# ensemble variants take ~1 h each on one core; it runs in the time the paper sweep leaves.
#   python -m fml sweep params/sweeps/beyond-tuning-20k.yaml --estimate
name: beyond-tuning-20k
tasks: [CartPole-v1, fml/AcrobotHeight-v1, LunarLander-v3, Pendulum-v1, Swimmer-v5]
agents:
  dfm:
    - {fit_threads: 1}                                                       # faithful
    - {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}}
    - {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, pessimism: 1.0}
    - {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, max_disagreement: 2.0}
    - {fit_threads: 1, value: fitted, value_interval: 500}
    - {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, optimism: 1.0}
    # a candidate preset: the ensemble, pessimism when acting on the evaluation, optimism in training
    - {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, pessimism: 1.0, optimism: 1.0}
  # the preset the 10k slice chose (its goal table is on report seeds: beyond-goals.yaml); here
  # beside the pieces it is made of, on all five tasks
  dfm_plus: {preset: 1, fit_threads: 1}  # version 1: its runs are stored
seeds: [100, 101, 102]
steps: 20000
store: results/beyond
evaluate: {at: [5000, 10000, 20000], episodes: 10}
skip_incompatible: true
