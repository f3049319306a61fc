# the paper's budget for one run
task: CartPole-v1
steps: 100000
seed: 0
