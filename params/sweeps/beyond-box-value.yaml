# Beyond the paper: a candidate box half of dfm_plus with a value at the horizon's end. The
# preset's planner on the true Swimmer (no model, no training: docs/beyond-the-paper.md, "The
# Swimmer's ceiling") reaches 41.2 at horizon 40 and discount 0.9, 53.9 at 0.99 and 92.2 at
# horizon 100 undiscounted, against the goal of 200: 40 steps of predicted reward cannot see a
# swimmer's speed build up, so the goal needs a value beyond the horizon. At discount 0.9 the
# value would weigh 0.9^40 = 1.5% of a plan's score; at 0.99, 67%. So the candidate is the
# preset with the fitted value (refit every 250 steps, as the discrete half's) at discount 0.99,
# on the tuning seeds of both box tasks, a candidate of the box half's re-choice
# (docs/beyond-the-paper.md, "Re-choosing the preset on all its tasks"). The hypothesis came
# from one report-seed episode on the simulator; the choice is made on these tuning seeds only.
# First rows (2026-12-20), the Pendulum: -191.4 / -405.6 / -245.5 at 5k / 10k / 20k (the preset
# -194.6 / -183.5 / -189.8); its Swimmer rows run last (tools/beyond_queue.sh).
name: beyond-box-value
tasks: [Pendulum-v1, Swimmer-v5]
agents:
  dfm_plus: {preset: 1, fit_threads: 1, discount: 0.99, value: fitted, value_interval: 250}  # version 1: its runs are stored
seeds: [100, 101, 102]
steps: 20000
store: results/beyond
evaluate: {at: [5000, 10000, 20000], episodes: 10}
