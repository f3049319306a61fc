# Beyond the paper: what planning horizon the agent needs with and without a learned value at the
# horizon's end (issue: "TD-MPC2 plans only 3 steps ahead with a learned Q at the end; show what
# horizon our agent needs with and without it"). CartPole-v1, TUNING seeds 100-102, 10k steps,
# 10 evaluation episodes at 5k and 10k; RHEA as the faithful agent's (100 plans, 1 generation),
# horizon 3-40; the value as dfm_plus's discrete half (fitted, refit every 250 steps). Horizon 40
# is the default: those two variants are beyond-tuning.yaml's faithful run and beyond-value-probes.yaml's
# value_interval 250 run (reused).
#   python -m fml sweep params/sweeps/beyond-horizon.yaml --estimate
name: beyond-horizon
tasks: [CartPole-v1]
agents:
  dfm:
    - {fit_threads: 1, horizon: 3}
    - {fit_threads: 1, horizon: 5}
    - {fit_threads: 1, horizon: 10}
    - {fit_threads: 1, horizon: 20}
    - {fit_threads: 1, horizon: 40}
    - {fit_threads: 1, horizon: 3, value: fitted, value_interval: 250}
    - {fit_threads: 1, horizon: 5, value: fitted, value_interval: 250}
    - {fit_threads: 1, horizon: 10, value: fitted, value_interval: 250}
    - {fit_threads: 1, horizon: 20, value: fitted, value_interval: 250}
    - {fit_threads: 1, horizon: 40, value: fitted, value_interval: 250}
seeds: [100, 101, 102]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
