# Beyond the paper: before the 100k goal runs on fml/AcrobotHeight-v1 (goal >= -100; the paper's
# DQN -131, DFM -273), does dfm_plus's discrete half (a fitted value refit every 250 steps at the
# end of RHEA's 40-step horizon) help there at all? The faithful agent and that setting on the
# TUNING seeds 100-102, 10k steps, 10 evaluation episodes at 5k and 10k (the faithful entry is
# beyond-tuning.yaml's, one stored run for both files).
#   python -m fml sweep params/sweeps/beyond-acrobot-probe.yaml --estimate
name: beyond-acrobot-probe
tasks: [fml/AcrobotHeight-v1]
agents:
  dfm:
    - {fit_threads: 1}
    - {fit_threads: 1, value: fitted, value_interval: 250}
seeds: [100, 101, 102]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
