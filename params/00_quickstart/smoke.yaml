# seconds: used by the tests
task: CartPole-v1
steps: 400
seed: 0
