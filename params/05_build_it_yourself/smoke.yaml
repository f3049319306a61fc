# seconds: used by the tests (the comparison with fml included)
task: CartPole-v1
steps: 2000
seed: 0
