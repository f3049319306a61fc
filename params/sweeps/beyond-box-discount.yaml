# Beyond the paper: a candidate box half of dfm_plus with a less myopic planner objective. On the
# Pendulum goal runs' agents at 10k (report seeds 0-4) nothing swapped reached the goal: the true
# simulator with 4x the plans gave -169.9 (docs/beyond-the-paper.md, "Why the goals are missed").
# The same planner on the true simulator alone, on the same evaluation episodes, gives -170.7 at
# the preset's discount 0.9, -160.8 at 0.95, -151.2 at 0.99, -150.6 at 1.0: the objective, 40 steps
# discounted at 0.9, is what bounds it. Whether the learned model holds over the longer effective
# horizon is the question; this runs the preset with discount 0.99 on the tuning seeds of both box
# tasks, so that it is a candidate of the box half's re-choice (the rule: docs/beyond-the-paper.md,
# "Re-choosing the preset on all its tasks"). The hypothesis came from report-seed episodes on the
# simulator (no learning); the choice is made on these tuning seeds only.
name: beyond-box-discount
tasks: [Pendulum-v1, Swimmer-v5]
agents:
  dfm_plus: {preset: 1, fit_threads: 1, discount: 0.99}  # version 1: its runs are stored
seeds: [100, 101, 102]
steps: 20000
store: results/beyond
evaluate: {at: [5000, 10000, 20000], episodes: 10}
