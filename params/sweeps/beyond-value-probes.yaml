# Beyond the paper: probes of the fitted value on CartPole-v1 (docs/beyond-the-paper.md, "The
# value's schedule"), on the TUNING seeds 100-102 only, 10k steps, 10 evaluation episodes at 5k and
# 10k: how often the value is refit (one fitted-value iteration per refit, so the interval also sets
# how far its bootstrapped targets reach by the 5k goal), and several iterations per refit
# (value_iterations). dfm_plus's discrete half is
# {value: fitted, value_interval: 500}; beyond-tuning.yaml has that variant's runs.
#   python -m fml sweep params/sweeps/beyond-value-probes.yaml --estimate
name: beyond-value-probes
tasks: [CartPole-v1]
agents:
  dfm:
    - {fit_threads: 1, value: fitted, value_interval: 100}
    - {fit_threads: 1, value: fitted, value_interval: 250}
    - {fit_threads: 1, value: fitted, value_interval: 500, value_iterations: 5}
    - {fit_threads: 1, value: fitted, value_interval: 250, value_iterations: 3}
seeds: [100, 101, 102]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
