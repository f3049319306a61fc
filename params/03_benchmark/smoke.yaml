tasks: [CartPole-v1, Pendulum-v1]
agents: {dfm: {population: 10, horizon: 5}, dqn: {}, naf: {}}
seeds: [0, 1]
steps: 300
store: results/benchmark-smoke
n_jobs: 1
n_boot: 10
