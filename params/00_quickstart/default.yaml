task: CartPole-v1
steps: 3000
seed: 0
