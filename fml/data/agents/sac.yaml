# SAC reference hyperparameters per box task, in the style of rl-baselines3-zoo, for the study's
# single-environment protocol. Keys are stable-baselines3 SAC arguments (net_arch ->
# policy_kwargs). --set / sweep overrides win. Tasks not listed use "default".
default: {}
Pendulum-v1: {learning_rate: 0.001}
Swimmer-v5: {gamma: 0.9999, learning_starts: 10000}
