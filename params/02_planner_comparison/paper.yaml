tasks: [CartPole-v1, fml/AcrobotHeight-v1, Pendulum-v1, Swimmer-v5]
budgets: [1000, 4000, 16000]
episodes: 5
learned_steps: 20000
seeds: [0, 1, 2]
horizon: 40
sweep_task: CartPole-v1
horizons: [5, 10, 20, 40, 80]
sweep_steps: 20000
reuse: true  # tables saved from these parameters are read, not recomputed
