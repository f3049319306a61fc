tasks: [CartPole-v1, Pendulum-v1]
budgets: [1000, 4000]
episodes: 1
learned_steps: 1500
seeds: [0]
horizon: 40
sweep_task: CartPole-v1
horizons: [5, 10, 20, 40]
sweep_steps: 3000
