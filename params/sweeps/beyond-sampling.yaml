# Beyond the paper: trajectory sampling (ensemble_rollout: sample; each plan through one member
# of 5 extra trees, the rollout at about a single tree's cost) against the members' mean of
# beyond-tuning.yaml and beyond-probes.yaml, on the same tuning seeds 100-102, 10k steps,
# 10 evaluation episodes at 5k and 10k (docs/beyond-the-paper.md, "Trajectory sampling").
#   python -m fml sweep params/sweeps/beyond-sampling.yaml
name: beyond-sampling
tasks: [CartPole-v1, Pendulum-v1]
agents:
  dfm:
    - {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, ensemble_rollout: sample}
    - {fit_threads: 1, planner: cem, iterations: 4, population: 50, regressor: extra_trees, regressor_params: {n_estimators: 5}, ensemble_rollout: sample}
seeds: [100, 101, 102]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
