# PPO reference hyperparameters per task, in the style of rl-baselines3-zoo, adapted to the study's
# protocol of ONE environment (the zoo often runs 4-16 in parallel; n_steps here is the rollout
# length of the single env) and constant learning rates (the zoo's linear schedules dropped).
# Keys are stable-baselines3 PPO arguments (net_arch -> policy_kwargs). Anything set with
# --set or in a sweep file wins over this file. Tasks not listed use "default".
default: {}
CartPole-v1: {n_steps: 256, batch_size: 256, gae_lambda: 0.8, gamma: 0.98, n_epochs: 20, ent_coef: 0.0, learning_rate: 0.001, clip_range: 0.2}
Acrobot-v1: {n_steps: 256, gae_lambda: 0.94, gamma: 0.99, n_epochs: 4, ent_coef: 0.0}
fml/AcrobotHeight-v1: {n_steps: 256, gae_lambda: 0.94, gamma: 0.99, n_epochs: 4, ent_coef: 0.0}
LunarLander-v3: {n_steps: 1024, batch_size: 64, gae_lambda: 0.98, gamma: 0.999, n_epochs: 4, ent_coef: 0.01}
Pendulum-v1: {n_steps: 1024, gae_lambda: 0.95, gamma: 0.9, n_epochs: 10, ent_coef: 0.0, learning_rate: 0.001, clip_range: 0.2, use_sde: true, sde_sample_freq: 4}
Swimmer-v5: {n_steps: 1024, gamma: 0.9999, batch_size: 64}
