# Beyond the paper: the goal table's 100k rows (evaluation return, 10 deterministic episodes through
# predict, mean over report seeds 0-4, never used for tuning) for the dfm_plus preset on the three
# tasks whose goals are set after 100,000 steps: fml/AcrobotHeight-v1 >= -100, LunarLander-v3 >= 200
# and Swimmer-v5 >= 200. Evaluated at 20k and 50k as well (the curve towards the goal).
# Growing refits (refit=growing, refit_growth=0.01: the preset's fixed schedule exactly until
# 10,000 rows, then a refit once the new rows reach 1% of all rows; docs/beyond-the-paper.md
# "Growing refits for the 100k runs"): by benchmarks/piece_cost.py the preset's planning and
# fitting is then ~0.4-0.5x the faithful agent's on the discrete tasks and ~0.84x on the Swimmer
# (with the preset's fixed schedule 1.1x and 2.0x; those figures are version 1's). Each task's
# runs start once its half is re-chosen on all its tasks (docs/beyond-the-paper.md "Re-choosing
# the preset on all its tasks"), so that they are the preset as it is then: the Acrobot's and
# LunarLander's from 2026-12-20 (version 2's discrete half, tag beyond-v6), the Swimmer's after
# the box half's re-choice. The preset is pinned per task kind by what the runs were made with:
# a later version that changes a half these runs used pins it here.
#   STORE=results/beyond bash tools/paper_sweep.sh beyond-v6 params/sweeps/beyond-goals-100k.yaml \
#     1 HH:MM --partial --tasks fml/AcrobotHeight-v1
# (the Swimmer's from tag beyond-v7, version 3's box half: QUEUE=box bash tools/beyond_queue.sh)
# The faithful agent is not run again here: its 100k runs on the same seeds are the paper sweep's
# (results/paper, Table II's training return; they have no evaluation episodes).
name: beyond-goals-100k
tasks: [fml/AcrobotHeight-v1, LunarLander-v3, Swimmer-v5]
agents:
  dfm_plus: {fit_threads: 1, refit: growing, refit_growth: 0.01}
seeds: [0, 1, 2, 3, 4]
steps: 100000
store: results/beyond
# at 100k the first 3 of the evaluation episodes are also played by the agent with the true
# simulator in place of its model (not LunarLander: it cannot be set to a state), with 4x the
# plans, and without the value: why the goal is or is not reached (fml.experiment.shortfall;
# compared with the same 3 episodes as trained). 3, not 10: on the Swimmer's 1,000-step
# episodes the swaps at 10 episodes would be 50,000 decisions' worth (4x the plans is 4x a
# decision), more than the run's own evaluations (30,000)
evaluate:
  at: [20000, 50000, 100000]
  episodes: 10
  swaps: [true simulator, planner x4, without the value]
  swaps_at: [100000]
  swaps_episodes: 3
