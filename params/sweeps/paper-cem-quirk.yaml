# Why our CEM beats the paper's on CartPole and the Acrobot (docs/results.md): the original's
# network ended in a softmax and keras-rl's CEMAgent sampled from another softmax of its output,
# so no action was ever likelier than e/(e + n - 1) (CartPole: 0.73). This sweep runs our CEM
# with that quirk (double_softmax: true), otherwise as in params/sweeps/paper.yaml, on the three
# tasks the paper ran CEM on, seeds 0-4, 100,000 steps (~20 s of compute a run).
#   python -m fml sweep params/sweeps/paper-cem-quirk.yaml
name: paper-cem-quirk
tasks: [CartPole-v1, fml/AcrobotHeight-v1, LunarLander-v3]
agents:
  cem: {double_softmax: true}
seeds: [0, 1, 2, 3, 4]
steps: 100000
store: results/paper-probes
