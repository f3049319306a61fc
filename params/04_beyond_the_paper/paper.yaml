# the tuning sweeps, read from their store, nothing computed (runs they lack are listed with their
# estimated cost; run them with python -m fml sweep FILE): params/sweeps/beyond-tuning.yaml
# (CartPole and the Pendulum x 7 variants x seeds 100-102 x 10,000 steps, evaluated at 5k and
# 10k) and params/sweeps/beyond-tuning-20k.yaml (all five tasks at 20,000 steps, evaluated at 5k,
# 10k and 20k); where both have a run of a variant, task and seed, the longer one serves
sweep_file: [params/sweeps/beyond-tuning.yaml, params/sweeps/beyond-tuning-20k.yaml]
compute: false
variants:
  faithful: {fit_threads: 1}
  ensemble: {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}}
  + pessimism: {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, pessimism: 1.0}
  + adaptive horizon: {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, max_disagreement: 2.0}
  + value: {fit_threads: 1, value: fitted, value_interval: 500}
  + exploration: {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, optimism: 1.0}
  + pessimism + exploration: {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, pessimism: 1.0, optimism: 1.0}
  preset v1: {agent: dfm_plus, preset: 1, fit_threads: 1}  # in the 20k sweep only (version 1 of dfm_plus)
n_jobs: 2
# the goal runs of the preset as the code has it, version 3 (params/sweeps/beyond-goals-v3.yaml:
# dfm_plus and the faithful agent on report seeds 0-4, 10,000 steps, evaluated at 5k and 10k;
# version 2's are beyond-goals-v2.yaml's, version 1's beyond-goals.yaml's), read from the same
# store
preset_sweep_file: params/sweeps/beyond-goals-v3.yaml
preset_variants:
  faithful: {fit_threads: 1}
  dfm_plus: {agent: dfm_plus, preset: 3, fit_threads: 1}
# the 100k goal runs (params/sweeps/beyond-goals-100k.yaml: dfm_plus with growing refits on
# report seeds 0-4, evaluated at 20k, 50k and 100k, with swaps at 100k), read only
long_goal_sweep_file: params/sweeps/beyond-goals-100k.yaml
long_goal_variants:
  dfm_plus: {agent: dfm_plus, fit_threads: 1, refit: growing, refit_growth: 0.01}
# their models along their own evaluation episodes, measured from a checkpoint near 100k
# (python -m fml model-error CHECKPOINT --sweep params/sweeps/beyond-goals-100k.yaml), read only
long_goal_model_error_folder: results/beyond/shortfall
# how far ahead the agent must plan, with and without the value (params/sweeps/beyond-horizon.yaml:
# CartPole, tuning seeds 100-102, 10,000 steps, horizons 3-40), read from the same store
horizon_sweep_file: params/sweeps/beyond-horizon.yaml
horizons: [3, 5, 10, 20, 40]
horizon_base: {fit_threads: 1}
horizon_value: {value: fitted, value_interval: 250}
# which planner, on which model (params/sweeps/beyond-planners.yaml: RHEA, iCEM and MPPI at 4,000
# model steps per decision on one tree and on 5 extra trees; CartPole (no MPPI: discrete actions)
# and the Pendulum, tuning seeds 100-102, 10,000 steps), read from the same store
planner_sweep_file: params/sweeps/beyond-planners.yaml
planner_tasks: [CartPole-v1, Pendulum-v1]
planner_base: {fit_threads: 1}
planners:
  RHEA: {}
  iCEM: {planner: cem, iterations: 2, population: 50}
  MPPI: {planner: mppi, iterations: 1, population: 100}
planner_models:
  one tree: {}
  5 extra trees: {regressor: extra_trees, regressor_params: {n_estimators: 5}}
# why the preset falls short of its goals: its goal runs' agents (report seeds 0-4, at the goals'
# steps) evaluated with the true simulator, 4x the plans, no value; kept in results/beyond/shortfall
# (python -m fml shortfall --env TASK --steps N --seeds 0,1,2,3,4 --set fit_threads=1)
shortfall_params: {fit_threads: 1}
shortfall_tasks: {CartPole-v1: 5000, Pendulum-v1: 10000}
shortfall_seeds: [0, 1, 2, 3, 4]
shortfall_episodes: 10
shortfall_folder: results/beyond/shortfall
# re-choosing each half of the preset on all the tasks of its kind (docs/beyond-the-paper.md,
# "Re-choosing the preset on all its tasks"): the ablation's variants above and the candidates of
# three probes, read from the same store (beyond-discrete-probe.yaml: 5 extra trees + the value;
# beyond-box-discount.yaml: the preset at discount 0.99; beyond-box-value.yaml: the preset with
# the value at discount 0.99, priced as the ensemble with the value, the nearest kind measured)
choice_halves:
  discrete: {CartPole-v1: 500, fml/AcrobotHeight-v1: -100, LunarLander-v3: 200}
  box: {Pendulum-v1: -160, Swimmer-v5: 200}
choice_steps: [5000, 10000, 20000]
choice_variants:
  ensemble + value: {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, value: fitted, value_interval: 250}
  preset v1: {agent: dfm_plus, preset: 1, fit_threads: 1}
  preset, discount 0.99: {agent: dfm_plus, preset: 1, fit_threads: 1, discount: 0.99}
  preset + value, discount 0.99: {agent: dfm_plus, preset: 1, fit_threads: 1, discount: 0.99, value: fitted, value_interval: 250}
  + pessimism + learned ends: {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, pessimism: 1.0, termination: learned}
choice_sweep_file: [params/sweeps/beyond-discrete-probe.yaml, params/sweeps/beyond-box-discount.yaml, params/sweeps/beyond-box-value.yaml, params/sweeps/beyond-termination-probe.yaml]
choice_cost_as: {+ pessimism + exploration: + pessimism, "preset, discount 0.99": preset v1, "preset + value, discount 0.99": ensemble + value}
