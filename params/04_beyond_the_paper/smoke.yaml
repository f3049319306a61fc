# seconds: the notebook's path end to end (tests)
tasks: [CartPole-v1]
variants:
  faithful: {population: 10, horizon: 5}
  ensemble: {population: 10, horizon: 5, regressor: extra_trees, regressor_params: {n_estimators: 2}}
  pessimism: {population: 10, horizon: 5, regressor: extra_trees, regressor_params: {n_estimators: 2}, pessimism: 0.5}
seeds: [100]
steps: 300
evaluate_at: [150, 300]
evaluate_episodes: 1
store: results/beyond-smoke
n_jobs: 1
preset_variants:
  faithful: {population: 10, horizon: 5}
  dfm_plus: {agent: dfm_plus, population: 10, horizon: 5, regressor_params: {n_estimators: 2}}
preset_seeds: [0]
horizons: [2, 5]
horizon_base: {population: 10}
horizon_value: {value: fitted, value_interval: 100, value_members: 5}
planner_tasks: [Pendulum-v1]
planners:
  RHEA: {population: 10, horizon: 5}
  iCEM: {planner: cem, iterations: 2, population: 5, horizon: 5}
  MPPI: {planner: mppi, iterations: 1, population: 10, horizon: 5}
planner_models:
  one tree: {}
  2 extra trees: {regressor: extra_trees, regressor_params: {n_estimators: 2}}
shortfall_params: {population: 10, horizon: 5, regressor_params: {n_estimators: 2}}
shortfall_tasks: {CartPole-v1: 300}
shortfall_episodes: 1
shortfall_folder: results/beyond-smoke/shortfall
choice_halves: {discrete: {CartPole-v1: 500}}
