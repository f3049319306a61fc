# Why our Sarsa lands less often on LunarLander than the original's (docs/results.md): with ten
# seeds, three of our runs never leave the first weeks' ~70-step crashes, while all ten of the
# original's do. Two details of the original differ from ours and are options of our Sarsa (off
# in params/sweeps/paper.yaml): Keras's weight initialisation (weight_init: glorot) and keras-rl's
# end-of-episode updates (keras_terminal: true; fml/agents/sarsa.py says what they are). This
# sweep runs both together, then each alone, otherwise as the paper sweep: LunarLander-v3, seeds
# 0-9, 100,000 steps (~4 min of compute a run on one core).
#   python -m fml sweep params/sweeps/paper-sarsa-quirks.yaml --estimate
name: paper-sarsa-quirks
tasks: [LunarLander-v3]
agents:
  sarsa:
    - {weight_init: glorot, keras_terminal: true}   # the original's details, both
    - {weight_init: glorot}
    - {keras_terminal: true}
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
steps: 100000
store: results/paper-probes
