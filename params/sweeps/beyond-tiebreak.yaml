# Beyond the paper: a tie-break between the two discrete-preset candidates that both reached the
# ceiling (500.0 at 5k and 10k) on tuning seeds 100-102 — the fitted value refit every 250 steps
# at RHEA's horizon 40 (beyond-value-probes.yaml) and at horizon 5 (beyond-horizon.yaml) — on
# five more TUNING seeds, 103-107, 10k steps, 10 evaluation episodes at 5k and 10k. Written after
# the horizon-5 candidate, chosen first by the cost tie-break, evaluated at 368.0 on the report
# seeds 0-4 against 486.4 for horizon 40 (docs/beyond-the-paper.md, "The dfm_plus preset").
# The rule, written before these runs: the candidate with the higher mean evaluation at 5k over
# all eight tuning seeds (100-107) becomes the discrete preset; equal means, the cheaper one.
# Both candidates' results on report seeds 0-4 were known when this file was written, so the
# winner is then also reported on fresh report seeds 5-9 (beyond-goals-fresh.yaml).
#   python -m fml sweep params/sweeps/beyond-tiebreak.yaml --estimate
name: beyond-tiebreak
tasks: [CartPole-v1]
agents:
  dfm:
    - {fit_threads: 1, value: fitted, value_interval: 250}
    - {fit_threads: 1, horizon: 5, value: fitted, value_interval: 250}
seeds: [103, 104, 105, 106, 107]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
