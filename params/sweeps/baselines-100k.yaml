# Every baseline on each of its tasks for the paper's 100,000 steps, seed 0 (issue: baselines).
#   python -m fml sweep params/sweeps/baselines-100k.yaml
# Resumable: finished runs are kept in the store and not recomputed.
name: baselines-100k
tasks: [CartPole-v1, fml/AcrobotHeight-v1, LunarLander-v3, Pendulum-v1, Swimmer-v5]
agents:
  cem: {}
  naf: {}
  ppo: {}
  dqn: {}
  sarsa: {}
  sac: {}
seeds: [0]
steps: 100000
store: results/baselines-100k
