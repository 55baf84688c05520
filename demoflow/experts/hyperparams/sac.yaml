# SAC hyper-parameters per task (continuous actions only), keyed by task name.
# Starting points: rl-baselines3-zoo hyperparams/sac.yml (RL Zoo) and seed 001 Table 3.3.

Pendulum-v1:
  # Seed 001 Table 3.3: 6e4 env interactions, learning starts 1000; RL Zoo learning rate 1e-3.
  n_timesteps: 60000
  policy: MlpPolicy
  learning_rate: 0.001
  learning_starts: 1000

LunarLanderContinuous-v3:
  # RL Zoo LunarLanderContinuous-v2.
  n_timesteps: 500000
  policy: MlpPolicy
  batch_size: 256
  learning_rate: lin_7.3e-4
  buffer_size: 1000000
  ent_coef: auto
  gamma: 0.99
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  learning_starts: 10000
  policy_kwargs:
    net_arch: [400, 300]

InvertedPendulum-v5:
  n_timesteps: 100000
  policy: MlpPolicy
  learning_starts: 1000

InvertedDoublePendulum-v5:
  n_timesteps: 300000
  policy: MlpPolicy
  learning_starts: 10000

Hopper-v5:
  # RL Zoo Hopper-v3.
  n_timesteps: 1000000
  policy: MlpPolicy
  learning_starts: 10000
