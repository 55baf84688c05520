# Seed 000's Atari data path at a smoke-test budget: Breakout expert -> one episode -> the
# one-life demonstration (cut at the first life lost, seed 000 §4.1) -> vPERL-Small-R_Mean and
# GIRIL reward models. Issue 4: "vPERL-Small and GIRIL train on a one-life Atari dataset at a
# small budget, and their reward maps have the documented shapes" (vPERL-Small (B, 18, 18);
# GIRIL (B, 84, 84), its next-state squared error averaged over the 4 stacked frames). Look at
# the maps with `demoflow view DATASET --reward-model ID --save maps.rrd`.
#
# Budgets vs the seed (this is NOT a reproduction of seed 000's numbers):
#   expert   PPO 30k env steps (RL-Zoo Atari settings, 8 envs). Seed 000: a 10M-step PPO expert
#            whose one-life Breakout demo scores 305 over 1,577 steps; at 30k steps the policy
#            still plays close to random (its one-life demo lasts tens of steps, ~7-15 pairs
#            after the stride-4 subsampling, i.e. one batch per epoch).
#   demo     1 episode, actions sampled (Atari's evaluation protocol samples; the seed's demo
#            was one deterministic episode). max_steps guards against a policy that never
#            presses FIRE (Breakout would then idle to the 27,000-step limit without losing a life).
#   rewards  50 epochs each (seed 000: 50,000 epochs, Adam 3e-5, batch 32, seed 0).
#   PPO on the learned rewards: not here. Seed 000 runs 50M PPO steps per game and seed; at the
#            ~140 env steps/s PPO reaches on these 2 CPUs, even 1M steps is 2 hours per run.
#
# ESTIMATED WALL TIME on 2 busy cores (2026-12-13): expert 30k PPO steps at ~130-140 steps/s
# ~4 min, its 5 evaluation games ~0.5 min; collect + truncate ~10 s; vPERL-Small (K = 10) and
# GIRIL 50 epochs of one batch ~20 s together. Total ~5-6 min.
# Smoke test of the same shape in seconds: tests/stages/test_atari_one_life.py.
name: atari-one-life
description: "Breakout-v5: small PPO expert, one one-life demonstration, vPERL-Small and GIRIL reward models."
stages:
  expert:
    type: expert
    description: PPO on the true reward, 30k steps (seed 000's expert trained 10M steps).
    params: {task: Breakout-v5, algo: ppo, steps: 30000, seed: 0, eval_episodes: 5}

  demo_raw:
    type: collect
    description: One expert episode with sampled actions (all five lives).
    inputs: {expert: expert}
    params: {episodes: 1, seed: 0, mode: stochastic, max_steps: 4500}

  demo:
    type: truncate
    description: The one-life demonstration, ending at the first life lost (seed 000 §4.1, Table 1).
    inputs: {dataset: demo_raw}
    params: {mode: one-life}

  reward_vperl:
    type: train_reward
    description: vPERL-Small-R_Mean, seed 000's headline variant (18x18 reward map, K = 10).
    inputs: {dataset: demo}
    params: {learner: vperl, config: {size: small, reduce: mean}, epochs: 50, seed: 0}

  reward_giril:
    type: train_reward
    description: GIRIL (Yu et al. 2020), seed 000's strongest baseline (84x84 prediction-error map).
    inputs: {dataset: demo}
    params: {learner: giril, epochs: 50, seed: 0}
