tasks: [CartPole-v1]
sources: [random, dfm]
setups: [tree_delta, tree_absolute, ridge]
steps: 500
seeds: [0]
horizon: 8
max_starts: 10
source_params: {dfm: {population: 10, horizon: 5}}
