# PPO hyper-parameters per task, keyed by task name (see demoflow/experts/hyperparams.py).
# Starting points: rl-baselines3-zoo hyperparams/ppo.yml (RL Zoo) and, for the pendulums and Atari,
# the PPO settings of seed 000 (Kostrikov's pytorch-a2c-ppo-acktr defaults; SPEC "Algorithms").
# `lin_X` = linear schedule from X to 0. Budgets here are demoflow's defaults on a 2-core machine;
# the seeds' budgets are noted beside them.

CartPole-v1:
  # RL Zoo CartPole-v1 settings; budget 60k (RL Zoo 1e5): the quickstart expert, ~500 in ~30 s.
  n_timesteps: 60000
  n_envs: 8
  policy: MlpPolicy
  n_steps: 32
  batch_size: 256
  gae_lambda: 0.8
  gamma: 0.98
  n_epochs: 20
  ent_coef: 0.0
  learning_rate: lin_0.001
  clip_range: lin_0.2

Pendulum-v1:
  # RL Zoo Pendulum-v1 (gSDE exploration).
  n_timesteps: 100000
  n_envs: 4
  policy: MlpPolicy
  n_steps: 1024
  gae_lambda: 0.95
  gamma: 0.9
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: 0.001
  clip_range: 0.2
  use_sde: true
  sde_sample_freq: 4

LunarLanderContinuous-v3:
  # RL Zoo LunarLanderContinuous-v2.
  n_timesteps: 1000000
  n_envs: 16
  policy: MlpPolicy
  n_steps: 1024
  batch_size: 64
  gae_lambda: 0.98
  gamma: 0.999
  n_epochs: 4
  ent_coef: 0.01

.pendulums: &pendulums
  # Seed 000 §4.2 / F.1: PPO experts trained 1M steps with Kostrikov's MuJoCo defaults
  # (lr 3e-4 decayed linearly, clip 0.1, entropy 0, value 0.5, GAE 0.95, 2048 steps, 10 epochs,
  # 32 minibatches, observation normalisation).
  n_timesteps: 1000000
  n_envs: 1
  policy: MlpPolicy
  normalize: true
  n_steps: 2048
  batch_size: 64
  n_epochs: 10
  learning_rate: lin_3.0e-4
  clip_range: 0.1
  ent_coef: 0.0
  vf_coef: 0.5
  gae_lambda: 0.95
  gamma: 0.99

InvertedPendulum-v5: *pendulums
InvertedDoublePendulum-v5: *pendulums

Hopper-v5:
  # RL Zoo Hopper-v4 (tuned).
  n_timesteps: 1000000
  n_envs: 1
  policy: MlpPolicy
  normalize: true
  batch_size: 32
  n_steps: 512
  gamma: 0.999
  learning_rate: 9.80828e-05
  ent_coef: 0.00229519
  clip_range: 0.2
  n_epochs: 5
  gae_lambda: 0.99
  max_grad_norm: 0.7
  vf_coef: 0.835671
  policy_kwargs:
    log_std_init: -2
    ortho_init: false
    activation_fn: relu
    net_arch: {pi: [256, 256], vf: [256, 256]}

.atari: &atari
  # RL Zoo Atari (= seed 000's PPO: lr 2.5e-4, gamma 0.99, clip 0.1, entropy 0.01, value 0.5,
  # GAE 0.95). Seed 000's experts ran 10M steps; rewards are sign-clipped for training only.
  n_timesteps: 10000000
  n_envs: 8
  policy: CnnPolicy
  clip_reward: true
  n_steps: 128
  n_epochs: 4
  batch_size: 256
  learning_rate: lin_2.5e-4
  clip_range: lin_0.1
  vf_coef: 0.5
  ent_coef: 0.01
  gamma: 0.99
  gae_lambda: 0.95

KungFuMaster-v5: *atari
BattleZone-v5: *atari
Centipede-v5: *atari
Seaquest-v5: *atari
Qbert-v5: *atari
Breakout-v5: *atari
BeamRider-v5: *atari
SpaceInvaders-v5: *atari
Krull-v5: *atari
TimePilot-v5: *atari
