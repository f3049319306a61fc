# Beyond the paper: the goal table's 100k rows (evaluation return, 10 deterministic episodes through
# predict, mean over report seeds 0-4, never used for tuning) for the dfm_plus preset on the three
# tasks whose goals are set after 100,000 steps: fml/AcrobotHeight-v1 >= -100, LunarLander-v3 >= 200
# and Swimmer-v5 >= 200. Evaluated at 20k and 50k as well (the curve towards the goal).
# Cost (benchmarks/piece_cost.py, docs/beyond-the-paper.md "At the goals' scale"): the preset's
# planning and fitting ~1.1x the faithful agent's on the discrete tasks and ~2x on the Swimmer,
# i.e. about 1-1.5 h a run on the Acrobot, 2-4.5 h on LunarLander and 5-7 h on the Swimmer (one
# core), ~40-60 core-hours in all; run the Acrobot first, then LunarLander, then the Swimmer:
#   STORE=results/beyond bash tools/paper_sweep.sh beyond-v3 params/sweeps/beyond-goals-100k.yaml \
#     1 HH:MM --partial --tasks fml/AcrobotHeight-v1
# The faithful agent is not run again here: its 100k runs on the same seeds are the paper sweep's
# (results/paper, Table II's training return; they have no evaluation episodes).
name: beyond-goals-100k
tasks: [fml/AcrobotHeight-v1, LunarLander-v3, Swimmer-v5]
agents:
  dfm_plus: {fit_threads: 1}
seeds: [0, 1, 2, 3, 4]
steps: 100000
store: results/beyond
evaluate: {at: [20000, 50000, 100000], episodes: 10}
