# Beyond the paper: the goal table of the issue at 5k and 10k steps (evaluation return, 10
# deterministic episodes through predict, mean over report seeds 0-4, never used for tuning) for
# version 3 of the dfm_plus preset, beside the faithful agent at the same budget and seeds.
# Version 3's box half was re-chosen on both box tasks on tuning seeds 100-102
# (docs/beyond-the-paper.md, "Re-choosing the preset on all its tasks"): version 1's at discount
# 0.99. Its discrete half is version 2's, so its CartPole runs are beyond-goals-v2.yaml's (the same
# configs: the same runs, reused from the store), and so are the faithful agent's; the
# Pendulum's dfm_plus runs are new.
#   python -m fml sweep params/sweeps/beyond-goals-v3.yaml
name: beyond-goals-v3
tasks: [CartPole-v1, Pendulum-v1]
agents:
  dfm_plus: {preset: 3, fit_threads: 1}
  dfm: {fit_threads: 1}
seeds: [0, 1, 2, 3, 4]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
