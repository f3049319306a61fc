# The three tasks whose true simulator is cheap to plan on (CartPole, the Acrobot, the Pendulum
# step all plans at once); the Swimmer is left out: its 20k-step learned runs alone are ~9
# core-hours for 36 settings and its simulator steps plan by plan (MuJoCo), ~17 more.
tasks: [CartPole-v1, fml/AcrobotHeight-v1, Pendulum-v1]
budgets: [1000, 4000, 16000]
episodes: 5
learned_steps: 20000
seeds: [0, 1, 2]
horizon: 40
sweep_task: CartPole-v1
horizons: [5, 10, 20, 40, 80]
sweep_steps: 20000
reuse: true  # tables saved from these parameters are read, not recomputed
# the learned runs: a sweep (python -m fml sweep params/sweeps/paper-planners.yaml), read from its
# store; the simulator evaluations are kept beside it (compute: true in an interactive session
# fills them in)
sweep_file: params/sweeps/paper-planners.yaml
compute: false
rhea_sweep_file: params/sweeps/paper-rhea.yaml
longer_sweep_file: params/sweeps/paper-longer.yaml
