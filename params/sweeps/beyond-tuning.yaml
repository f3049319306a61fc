# Beyond the paper (docs/beyond-the-paper.md): the pieces one at a time and together, on TUNING
# seeds (100-102), to choose the dfm_plus preset's settings; the preset is then reported on
# seeds 0-4 (another file), never on the seeds it was tuned on.
#   python -m fml sweep params/sweeps/beyond-tuning.yaml --estimate
#   python -m fml sweep params/sweeps/beyond-tuning.yaml --tasks CartPole-v1,Pendulum-v1  (a slice)
# Each entry under dfm is one variant (a run identity of its own); ensembles are 5 extra trees
# (the rollout cost is linear in members: docs/beyond-the-paper.md, "What the ensembles cost").
# --estimate prices every variant as the faithful agent (its cost law knows task, agent and
# steps, not settings). Measured at 2-3k steps (one core, beside a sweep): 10-member ensembles
# 7-9x the faithful run's wall time (4-5x in an earlier measurement on another machine), 5
# members ~4x, the value variant ~2x: expect ~6-9 core-hours for this file, not the 2.9 it prints.
# pessimism and optimism are in units of the reward's spread over the data (since 2026-12-17).
name: beyond-tuning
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
seeds: [100, 101, 102]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}   # the goal metric: deterministic episodes through predict
skip_incompatible: true
