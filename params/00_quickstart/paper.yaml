# the paper's budget for one run: a teaching notebook, left out of `reproduce --scale paper`
# unless named (python -m fml reproduce --scale paper --notebooks 00_quickstart: a 100k DFM run)
task: CartPole-v1
steps: 100000
seed: 0
