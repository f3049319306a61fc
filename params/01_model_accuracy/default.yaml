tasks: [CartPole-v1, fml/AcrobotHeight-v1, Pendulum-v1]
sources: [random, dfm]
setups: [tree_delta, tree_absolute, forest, extra_trees, knn, ridge, mlp]
steps: 1500
seeds: [0, 1]
horizon: 40
max_starts: 40
source_params: {dfm: {}}
