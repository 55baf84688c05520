# Policy-optimisation settings per task family (read by demoflow/rl/hyperparams.py).
#
# A profile holds the SB3 constructor arguments of the RL algorithm (`ppo:` / `trpo:`), the
# number of parallel envs, and the policy network (`policy:`). A finetune stage picks the profile
# of its task's family (`families:`) unless it names one (`profile:`), then applies its own
# `overrides:` on top. Keys under `ppo:`/`trpo:` are SB3 argument names; `n_steps` is PER ENV.
# `normalize_obs` puts SB3's VecNormalize on the policy's observations (running mean/var; the
# reward model always sees raw observations). `lr_schedule: linear` decays the learning rate linearly to 0 over the run's whole RL budget
# (Kostrikov's --use-linear-lr-decay), `constant` keeps it.

profiles:
  # seed 000 App. F.1 (continuous control): lr 3e-4, clip 0.1, entropy 0, value 0.5, GAE 0.95,
  # policy 2x100 tanh, separate actor and critic. The rest follows Kostrikov's MuJoCo command
  # (VPERL-NOTES §9): gamma 0.99, 2048 steps per update (16 envs x 128), 10 epochs, 32 minibatches
  # (batch 64), linear LR decay, grad-norm 0.5, state-independent log-std.
  continuous:
    n_envs: 16
    lr_schedule: linear
    normalize_obs: true           # Kostrikov's VecNormalize on 1-D observations (VPERL-NOTES §7)
    policy: {type: mlp, net_arch: {pi: [100, 100], vf: [100, 100]}, activation: tanh, log_std_init: 0.0, optimizer_eps: 1.0e-5}
    ppo:
      learning_rate: 3.0e-4
      n_steps: 128
      batch_size: 64
      n_epochs: 10
      gamma: 0.99
      gae_lambda: 0.95
      clip_range: 0.1
      ent_coef: 0.0
      vf_coef: 0.5
      max_grad_norm: 0.5
    # seed 001 Table 3.3 (TRPO generator of GAIL, RL-Zoo Pendulum settings). sb3-contrib's TRPO has
    # no entropy bonus, so the table's entropy coefficient 0.01118 cannot be applied; n_steps is
    # per env (16 x 64 = the table's 1024 timesteps per batch).
    trpo:
      learning_rate: 0.00428      # value-function step size
      n_steps: 64
      batch_size: 128
      gamma: 0.99
      gae_lambda: 0.98
      target_kl: 0.000193         # "max KL"
      cg_damping: 2.35e-5
      n_critic_updates: 10        # "value function iterations"

  # seed 000 §4.1 (Atari): lr 2.5e-4, gamma 0.99, clip 0.1, entropy 0.01, value 0.5, GAE 0.95;
  # GIRIL's policy_optimization.sh / Kostrikov's ppo.py for the rest: 8 envs x 128 steps, 4 epochs,
  # 4 minibatches (256), linear LR decay, Adam eps 1e-5, grad-norm 0.5, clipped value loss (0.1).
  atari:
    n_envs: 8
    lr_schedule: linear
    normalize_obs: false          # frames are scaled /255 by the policy itself
    policy: {type: cnn, features_dim: 512, activation: relu, optimizer_eps: 1.0e-5}
    ppo:
      learning_rate: 2.5e-4
      n_steps: 128
      batch_size: 256
      n_epochs: 4
      gamma: 0.99
      gae_lambda: 0.95
      clip_range: 0.1
      clip_range_vf: 0.1
      ent_coef: 0.01
      vf_coef: 0.5
      max_grad_norm: 0.5
    trpo:
      n_steps: 128
      batch_size: 256
      gamma: 0.99
      gae_lambda: 0.95

  # seed 002 §4.3.1 (warehouse navigation, SB3 defaults elsewhere): batch 256, entropy 0.007,
  # lr 2e-4, n_steps 64, target_kl 0.02, 5 epochs. Policy: SB3's default MLP 64x64 (SPEC "BC ... MLP
  # 64x64": BC and PPO share it, so BC warm-starts PPO).
  seed002:
    n_envs: 16
    lr_schedule: constant
    normalize_obs: false
    policy: {type: mlp, net_arch: {pi: [64, 64], vf: [64, 64]}, activation: tanh, log_std_init: 0.0}
    ppo:
      learning_rate: 2.0e-4
      n_steps: 64
      batch_size: 256
      n_epochs: 5
      gamma: 0.99
      gae_lambda: 0.95
      clip_range: 0.2
      ent_coef: 0.007
      vf_coef: 0.5
      max_grad_norm: 0.5
      target_kl: 0.02
    trpo:
      n_steps: 64
      batch_size: 128
      gamma: 0.99

families:
  classic: continuous
  mujoco: continuous
  box2d: continuous
  atari: atari
  custom: continuous

# Behavioural cloning (seed 002 §4.3.1, the imitation library's BC defaults it used): batch 32,
# entropy weight 1e-3, Adam lr 1e-3, no L2.
bc:
  batch_size: 32
  ent_weight: 1.0e-3
  l2_weight: 0.0
  learning_rate: 1.0e-3
