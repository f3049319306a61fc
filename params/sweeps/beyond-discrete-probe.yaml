# Beyond the paper: a probe of the discrete half of dfm_plus. It was chosen on CartPole alone (the
# fitted value refit every 250 steps, on one tree per dimension); on the Acrobot the value did
# not help at 10k (beyond-acrobot-probe.yaml) and 5 extra trees per dimension did, at every point
# to 20k (beyond-tuning-20k.yaml: -160.9 against the faithful -383.1), while on CartPole at 5k
# the ensemble alone was worse than one tree. This asks whether the two together keep the
# value's CartPole and add the ensemble's Acrobot. Tuning seeds 100-102, 20k steps, 10
# evaluation episodes at 5k, 10k and 20k; the dfm_plus rows are the 20k sweep's own runs.
# The rule, written before the runs: the combination becomes the discrete half if its mean
# evaluation is within 10 of the preset's on CartPole at 5k (the goal's point) and higher on
# the Acrobot at 20k; otherwise the preset stays. Either way it is then reported on seeds 0-4.
name: beyond-discrete-probe
# LunarLander-v3 added 2026-12-19, after the rule above was applied (the preset stayed): its runs
# are for re-choosing the discrete half on all three discrete tasks once LunarLander's 20k
# ablation is in, by the rule written before any LunarLander run finished (docs/beyond-the-paper.md,
# "Re-choosing the preset on all its tasks"; fml.analysis.tables.preset_choice).
tasks: [CartPole-v1, fml/AcrobotHeight-v1, LunarLander-v3]
agents:
  dfm_plus: {preset: 1, fit_threads: 1}  # version 1: its runs are stored
  dfm:
    - {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, value: fitted, value_interval: 250}
seeds: [100, 101, 102]
steps: 20000
store: results/beyond
evaluate: {at: [5000, 10000, 20000], episodes: 10}
