# Beyond the paper: the CartPole goal on FRESH report seeds 5-9. The discrete preset was re-chosen
# (beyond-tiebreak.yaml) after its candidates' results on report seeds 0-4 were known, so those
# seeds no longer report that choice untouched; these five do. Same protocol as
# beyond-goals.yaml: dfm_plus and the faithful agent, 10k steps, 10 evaluation episodes at 5k and
# 10k.
#   python -m fml sweep params/sweeps/beyond-goals-fresh.yaml
name: beyond-goals-fresh
tasks: [CartPole-v1]
agents:
  dfm_plus: {preset: 1, fit_threads: 1}  # version 1: its runs are stored
  dfm: {fit_threads: 1}
seeds: [5, 6, 7, 8, 9]
steps: 10000
store: results/beyond
evaluate: {at: [5000, 10000], episodes: 10}
