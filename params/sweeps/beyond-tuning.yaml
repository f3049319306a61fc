# Beyond the paper (docs/beyond-the-paper.md): the pieces one at a time and together, on TUNING
# seeds (100-102), to choose the dfm_plus preset's settings; the preset is then reported on
# seeds 0-4 (another file), never on the seeds it was tuned on.
#   python -m fml sweep params/sweeps/beyond-tuning.yaml --estimate
# This file is the 10,000-step slice of CartPole and the Pendulum, complete since 2026-12-17;
# the ablation's other three tasks, and the 20k point of all five, are beyond-tuning-20k.yaml
# (the same variants and seeds at 20,000 steps, evaluated at 5k, 10k and 20k: a DFM run does not
# depend on its budget, so one 20k run gives both points, and the 9-tree tasks are not run twice).
# Each entry under dfm is one variant (a run identity of its own); ensembles are 5 extra trees
# (the rollout cost is linear in members: docs/beyond-the-paper.md, "What the ensembles cost").
# Measured at 2-3k steps (one core, beside a sweep): 10-member ensembles 7-9x the faithful run's
# wall time, 5 members ~4x, the value variant ~2x.
# pessimism and optimism are in units of the reward's spread over the data (since 2026-12-17).
name: beyond-tuning
tasks: [CartPole-v1, Pendulum-v1]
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
seeds: [100, 101, 102]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}   # the goal metric: deterministic episodes through predict
skip_incompatible: true
