tasks: [CartPole-v1, fml/AcrobotHeight-v1, LunarLander-v3, Pendulum-v1, Swimmer-v5]
sources: [random, dfm]
setups: [tree_delta, tree_absolute, forest, extra_trees, knn, ridge, mlp]
steps: 20000
seeds: [0, 1, 2, 3, 4]
horizon: 40
max_starts: 200
source_params: {dfm: {}}
reuse: true  # tables saved from these parameters are read, not recomputed
# each dataset's tables are kept here as computed (tracked), those of the "try this" cells too
# (LunarLander and a 4x longer Pendulum dataset); this scale reads them and lists the missing
# ones. To compute them (hours: the dfm source is a 20k-step run of each task), e.g.
# python -m fml reproduce --scale paper --notebooks 01_model_accuracy --set compute=true
parts_dir: results/paper-accuracy
compute: false
