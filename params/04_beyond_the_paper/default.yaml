# real but small: every piece on CartPole and the Pendulum, one tuning seed, 2,000 steps
tasks: [CartPole-v1, Pendulum-v1]
variants:
  faithful: {}
  ensemble: {regressor: extra_trees, regressor_params: {n_estimators: 5}}
  + pessimism: {regressor: extra_trees, regressor_params: {n_estimators: 5}, pessimism: 0.5}
  + adaptive horizon: {regressor: extra_trees, regressor_params: {n_estimators: 5}, max_disagreement: 2.0}
  + value: {value: fitted, value_interval: 500}
  + exploration: {regressor: extra_trees, regressor_params: {n_estimators: 5}, optimism: 1.0}
seeds: [100]
steps: 2000
evaluate_at: [1000, 2000]
evaluate_episodes: 5
store: results/beyond-default
n_jobs: 2
# the preset against the faithful agent on a report seed (not a tuning seed)
preset_seeds: [0]
# how far ahead the agent must plan, with and without the fitted value (CartPole, the seed above)
horizon_task: CartPole-v1
horizons: [3, 10, 40]
horizon_value: {value: fitted, value_interval: 250}
# which planner, on which model: RHEA, iCEM and MPPI at 4,000 model steps per decision on one
# tree and on 5 extra trees (the Pendulum, the seed above; RHEA's two rows are the faithful and
# ensemble runs above)
planner_tasks: [Pendulum-v1]
planners:
  RHEA: {}
  iCEM: {planner: cem, iterations: 2, population: 50}
  MPPI: {planner: mppi, iterations: 1, population: 100}
planner_models:
  one tree: {}
  5 extra trees: {regressor: extra_trees, regressor_params: {n_estimators: 5}}
# why the preset falls short: the same trained agent with the true simulator, 4x the plans, no
# value (report seed 0, 2,000 steps)
shortfall_tasks: {CartPole-v1: 2000, Pendulum-v1: 2000}
shortfall_seeds: [0]
shortfall_episodes: 5
shortfall_folder: results/beyond-default/shortfall
