# Beyond the paper: the goal table of the issue (evaluation return, 10 deterministic episodes
# through predict, mean over report seeds 0-4, never used for tuning) for version 2 of the
# dfm_plus preset, beside the faithful agent at the same budget and seeds. Version 2's discrete
# half was re-chosen on all three discrete tasks on tuning seeds 100-102 (docs/beyond-the-paper.md,
# "Re-choosing the preset on all its tasks"); its box half is version 1's, so its Pendulum runs
# are beyond-goals.yaml's (the same configs: the same runs, reused from the store), and so are
# the faithful agent's. Version 1's CartPole runs stay beyond-goals.yaml's (pinned there).
#   python -m fml sweep params/sweeps/beyond-goals-v2.yaml
name: beyond-goals-v2
tasks: [CartPole-v1, Pendulum-v1]
agents:
  dfm_plus: {preset: 2, fit_threads: 1}
  dfm: {fit_threads: 1}
seeds: [0, 1, 2, 3, 4]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
