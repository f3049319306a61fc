# the build-it-yourself notebook has no paper-scale study: the default run (left out of
# `reproduce --scale paper` unless named)
task: CartPole-v1
steps: 2000
seed: 0
