# the tuning sweep (params/sweeps/beyond-tuning.yaml: 5 tasks x 7 variants x seeds 100-102 x
# 10,000 steps, evaluated at 5k and 10k): read from its store, nothing computed; runs it lacks
# are listed with their estimated cost (run them: python -m fml sweep params/sweeps/beyond-tuning.yaml)
sweep_file: params/sweeps/beyond-tuning.yaml
compute: false
variants:
  faithful: {fit_threads: 1}
  ensemble: {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}}
  + pessimism: {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, pessimism: 1.0}
  + adaptive horizon: {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, max_disagreement: 2.0}
  + value: {fit_threads: 1, value: fitted, value_interval: 500}
  + exploration: {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, optimism: 1.0}
  + pessimism + exploration: {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, pessimism: 1.0, optimism: 1.0}
n_jobs: 2
