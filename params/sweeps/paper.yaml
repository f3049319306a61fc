# The paper's protocol at full scale (issue: the paper at full scale): every agent on the tasks
# the paper ran it on, 100,000 steps, faithful defaults; ppo and sac as modern references.
#   python -m fml sweep params/sweeps/paper.yaml --estimate     # what it costs, before it runs
#   bash tools/paper_sweep.sh                                   # from its own worktree and venv
# Resumable: finished runs are kept in the store (tracked in git) and never recomputed.
# Seeds 0-4 of every cell first (sac 0-2); seeds 5-9 follow in params/sweeps/paper-more.yaml.
name: paper
tasks: [CartPole-v1, fml/AcrobotHeight-v1, LunarLander-v3, Pendulum-v1, Swimmer-v5]
agents:
  dfm: {fit_threads: 1}   # one core per run; thread counts are not part of a run's identity
  dqn: {}
  sarsa: {}
  cem: {}
  naf: {}
  ppo: {}
  sac: {}
seeds: {default: [0, 1, 2, 3, 4], sac: [0, 1, 2]}
steps: 100000
store: results/paper
skip_incompatible: true
