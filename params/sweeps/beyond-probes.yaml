# Beyond the paper: the planner and model probes of docs/beyond-the-paper.md ("The tuning slice")
# on the Pendulum, tuning seeds 100-102, 10k steps, 5 evaluation episodes at 5k and 10k. The
# numbers in the docs came from one-off runs of exactly these settings (fml.experiment.train's
# prepare/run with evaluate_at=[5000, 10000], evaluate_episodes=5); this file reruns them into
# the store.
name: beyond-probes
tasks: [Pendulum-v1]
agents:
  dfm:
    - {fit_threads: 1, horizon: 20, population: 200}
    - {fit_threads: 1, generations: 4, population: 50, elitism: 1}
    - {fit_threads: 1, memory: 1}
    - {fit_threads: 1, planner: cem}
    - {fit_threads: 1, planner: mppi, iterations: 2, population: 100}
    - {fit_threads: 1, planner: cem, iterations: 4, population: 50}
    - {fit_threads: 1, planner: cem, iterations: 4, population: 50, regressor: extra_trees, regressor_params: {n_estimators: 5}}
seeds: [100, 101, 102]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 5}
