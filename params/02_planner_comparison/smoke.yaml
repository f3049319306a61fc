tasks: [CartPole-v1, Pendulum-v1]
budgets: [200]
episodes: 1
learned_steps: 250
seeds: [0]
horizon: 10
sweep_task: CartPole-v1
horizons: [5, 10]
sweep_steps: 250
