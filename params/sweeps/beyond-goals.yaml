# Beyond the paper: the goal table of the issue (evaluation return, 10 deterministic episodes through
# predict, mean over seeds 0-4) for the dfm_plus preset, beside the faithful agent at the same budget
# and seeds. The preset was chosen on tuning seeds 100-102 (beyond-tuning.yaml and the probes in
# docs/beyond-the-paper.md); these seeds were not used for it. The goals: CartPole-v1 500 after 5k
# steps, Pendulum-v1 >= -160 after 10k (both read from these 10k-step runs).
#   python -m fml sweep params/sweeps/beyond-goals.yaml --tasks Pendulum-v1
name: beyond-goals
tasks: [CartPole-v1, Pendulum-v1]
agents:
  dfm_plus: {preset: 1, fit_threads: 1}  # version 1: its runs are stored
  dfm: {fit_threads: 1}
seeds: [0, 1, 2, 3, 4]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
