# Beyond the paper: the fitted value on a continuous-action task, under dfm_plus's box planner
# (iCEM, 4 iterations of 50 plans), on the TUNING seeds 100-102 of Pendulum-v1, 10k steps, 10
# evaluation episodes at 5k and 10k. Without the value this is the probe that chose the box half
# of the preset (beyond-probes.yaml's iCEM 4x50 row, evaluated there with 5 episodes).
#   python -m fml sweep params/sweeps/beyond-value-box.yaml --estimate
name: beyond-value-box
tasks: [Pendulum-v1]
agents:
  dfm:
    - {fit_threads: 1, planner: cem, iterations: 4, population: 50}
    - {fit_threads: 1, planner: cem, iterations: 4, population: 50, value: fitted, value_interval: 250}
    - {fit_threads: 1, planner: cem, iterations: 4, population: 50, value: fitted, value_interval: 100}
    # and the planner itself: twice the iterations, or a shorter horizon (less model error per plan)
    - {fit_threads: 1, planner: cem, iterations: 8, population: 50}
    - {fit_threads: 1, planner: cem, iterations: 4, population: 50, horizon: 20}
seeds: [100, 101, 102]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
