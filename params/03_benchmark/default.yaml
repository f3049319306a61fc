# real but small: every agent of the paper on every task, 2 seeds x 5,000 steps
tasks: [CartPole-v1, fml/AcrobotHeight-v1, LunarLander-v3, Pendulum-v1, Swimmer-v5]
agents: {dfm: {}, dqn: {}, sarsa: {}, cem: {}, naf: {}}
seeds: [0, 1]
steps: 5000
store: results/benchmark-default
n_jobs: 2
n_boot: 100
