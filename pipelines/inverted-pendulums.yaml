# Seed 000 Table 4 on MuJoCo v5 (the seed used PyBullet): one demonstration of 1,000 steps ->
# vPERL, GIRIL, GAIL, VAIL, VIN and BC -> PPO on each learned reward -> evaluation on the true reward.
#
# Every learned reward runs twice: `termination: env` (the env's early termination, as in the seed)
# and `termination: hidden` (fixed horizon T = 1000 with an absorbing state after the true
# termination, demoflow/rl/envs.py). On these survival tasks a reward that is positive everywhere
# (GAIL's -log D, for one) solves the task with early termination alone, so only the pair of rows
# says whether a learned reward carries the task.
#
# Budgets vs the seed: PPO expert 300k steps (seed: 1M); reward learners 5k epochs (seed: 50k);
# PPO on each learned reward 100k env steps (seed: 5M); evaluation 100 episodes (task protocol).
# Training seeds 0, 1, 2 (seed-paired across learners); one reward model per task and learner,
# trained with seed 0 and shared by the PPO seeds (GIRIL's scripts, VPERL-NOTES §9).
#
# ESTIMATED WALL TIME on 2 cores, from rates measured on this machine (2026-12-13, shared with
# other jobs, so the ranges): PPO 16 envs 2x100 tanh ~1,100-2,500 env steps/s (true or learned
# reward alike: `demoflow bench finetune` gave 2,527 true vs 2,138 vPERL steps/s on
# InvertedPendulum-v5); batched evaluation ~4,000 steps/s; reward fitting per epoch (one batch of
# 32): vPERL 45-69 ms, VIN 14-18 ms, GIRIL 5-6 ms.
#   experts      2 x 300k PPO steps, 1 env (~1,200 steps/s)                 ~  8 min
#   demos        collect + truncate, 2 x 1,000 steps                          ~  1 min
#   rewards      (vPERL + VIN + GIRIL) x 2 tasks x 5k epochs; GAIL/VAIL: 0    ~ 11 min
#   finetune     (5 learned rewards x 2 terminations + BC+PPO) x 3 seeds x 2 tasks
#                = 66 runs x 100k = 6.6M env steps at ~1,800 steps/s         ~ 61 min
#   BC           6 runs x 150 epochs                                          ~  1 min
#   evaluate     72 runs x 100 episodes (<= 100k steps each)                  ~ 10-25 min
#   total        ~1.5-1.8 h with the local executor; ~1 h with `--executor ray` (2 workers,
#                one core each: every stage here runs single-threaded)
# MEASURED (2026-12-13): `demoflow run pipelines/inverted-pendulums.yaml --executor ray` ran all 160
# instances in 2,345 s (39 min) on 2 cores; results in README.md ("Results").
# Smoke run of the whole shape in seconds: tests/rl/test_pipeline_tiny.py (same file, tiny budgets).
name: inverted-pendulums
description: "Seed 000 Table 4 (one demo, continuous control), with and without early termination seen by the learner."
stages:
  expert:
    type: expert
    description: PPO expert on the true reward (Kostrikov MuJoCo settings, observation normalisation).
    params: {algo: ppo, steps: 300000, seed: 0, eval_episodes: 10}
    matrix:
      task: [InvertedPendulum-v5, InvertedDoublePendulum-v5]

  demo_raw:
    type: collect
    description: One deterministic expert episode (the env's time limit is 1,000 steps).
    inputs: {expert: expert}
    params: {episodes: 1, seed: 0, mode: deterministic, max_steps: 1000}

  demo:
    type: truncate
    description: Exactly one demonstration of (at most) 1,000 steps, as in seed 000 §4.2.
    inputs: {dataset: demo_raw}
    params: {mode: horizon, horizon: 1000}

  reward:
    type: train_reward
    description: One reward model per task and learner (seed 0), shared by the PPO seeds.
    inputs: {dataset: demo}
    params: {seed: 0, epochs: 5000}
    matrix:
      learner: [vperl, giril, gail, vail, vin]

  ppo:
    type: finetune
    description: PPO on each learned reward (GAIL/VAIL train their discriminator online), both termination modes.
    inputs: {reward_model: reward}
    params: {algo: ppo, steps: 100000, checkpoints: [25000, 50000]}
    matrix:
      termination: [env, hidden]
      seed: [0, 1, 2]

  evaluate:
    type: evaluate
    inputs: {policy: ppo}

  bc:
    type: finetune
    description: Behavioural cloning alone (same 2x100 tanh network as the PPO policy; seed 002 BC settings).
    inputs: {dataset: demo}
    params: {algo: bc, bc_epochs: 150}
    matrix:
      seed: [0, 1, 2]

  evaluate_bc:
    type: evaluate
    inputs: {policy: bc}

  bc_ppo:
    type: finetune
    description: BC warm start, then PPO on the env's reward (seed 002 BC+PPO), same budget as the learned rewards.
    inputs: {dataset: demo}
    params: {algo: bc+ppo, bc_epochs: 150, steps: 100000, checkpoints: [25000, 50000]}
    matrix:
      seed: [0, 1, 2]

  evaluate_bc_ppo:
    type: evaluate
    inputs: {policy: bc_ppo}
