# the full protocol: 10 seeds x 100,000 steps (resumable through the results store)
tasks: [CartPole-v1, fml/AcrobotHeight-v1, LunarLander-v3, Pendulum-v1, Swimmer-v5]
agents: {dfm: {}, dqn: {}, sarsa: {}, cem: {}, naf: {}, ppo: {}, sac: {}}
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
steps: 100000
store: results/benchmark-paper
n_jobs: 2
n_boot: 1000
