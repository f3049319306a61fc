# Beyond the paper: a probe of episode ends for the discrete half of dfm_plus (written 2026-12-21,
# before any of its runs). The faithful model labels the reward of every episode's last step 0
# (the original's trick that lets a CartPole planner see a fall as bad) and predicts no ends. On
# LunarLander that erases the landing bonus (+100) and the crash penalty (-100): the model never
# sees either, and version 2's first 100k run hovers to the time limit in every evaluation
# episode played (docs/beyond-the-paper.md, "LunarLander at 100k"). `termination: learned`
# keeps every step's real reward and predicts the ends with a classifier (rollouts absorb after
# a predicted end). This runs version 2's discrete half (5 extra trees, pessimism 1) with it,
# on the three discrete tasks, tuning seeds 100-102, 20k steps, 10 evaluation episodes at 5k,
# 10k and 20k: the rows of a candidate for the discrete half's re-choice.
# The rule, written before the runs: the same as version 2's re-choice (docs/beyond-the-paper.md,
# "Re-choosing the preset on all its tasks"; fml.analysis.tables.preset_choice): the candidate
# joins the table of the discrete half's candidates, and becomes the half (version 3 of the
# preset) only if its score beats + pessimism's (0.486) by more than 0.02, as it costs more (a
# classifier beside the 5 members); otherwise version 2 stays.
#   STORE=results/beyond bash tools/paper_sweep.sh beyond-v6 \
#     params/sweeps/beyond-termination-probe.yaml 1 HH:MM --partial
name: beyond-termination-probe
tasks: [LunarLander-v3, fml/AcrobotHeight-v1, CartPole-v1]
agents:
  dfm:
    - {fit_threads: 1, regressor: extra_trees, regressor_params: {n_estimators: 5}, pessimism: 1.0, termination: learned}
seeds: [100, 101, 102]
steps: 20000
store: results/beyond
evaluate: {at: [5000, 10000, 20000], episodes: 10}
