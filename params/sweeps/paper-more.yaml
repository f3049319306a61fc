# Seeds 5-9 of the paper sweep (the paper's 10 runs), in the same store; run after paper.yaml.
name: paper-more
tasks: [CartPole-v1, fml/AcrobotHeight-v1, LunarLander-v3, Pendulum-v1, Swimmer-v5]
agents:
  dfm: {fit_threads: 1}
  dqn: {}
  sarsa: {}
  cem: {}
  naf: {}
  ppo: {}
seeds: [5, 6, 7, 8, 9]
steps: 100000
store: results/paper
skip_incompatible: true
