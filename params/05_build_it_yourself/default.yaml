task: CartPole-v1
steps: 2000
seed: 0
