# Ablation beside pipelines/inverted-pendulums.yaml: vPERL on InvertedPendulum-v5 trained for the
# seed's 50,000 epochs (seed 000 F.1) instead of 5,000, everything else identical — the expert and
# the demonstration are the same artefacts (same stage params, so cache hits).
# Measured cost here: ~45-70 ms per epoch (one batch of 32 pairs) -> ~40-60 min of reward fitting,
# then 6 PPO runs of 100k env steps (~1 min each).
name: vperl-epochs
description: "vPERL reward epochs 50k (the seed's) vs 5k on InvertedPendulum-v5, PPO 100k steps, seeds 0-2."
stages:
  expert:
    type: expert
    params: {algo: ppo, steps: 300000, seed: 0, eval_episodes: 10, task: InvertedPendulum-v5}
  demo_raw:
    type: collect
    inputs: {expert: expert}
    params: {episodes: 1, seed: 0, mode: deterministic, max_steps: 1000}
  demo:
    type: truncate
    inputs: {dataset: demo_raw}
    params: {mode: horizon, horizon: 1000}
  reward:
    type: train_reward
    inputs: {dataset: demo}
    params: {seed: 0, epochs: 50000, learner: vperl}
  ppo:
    type: finetune
    inputs: {reward_model: reward}
    params: {algo: ppo, steps: 100000, checkpoints: [25000, 50000]}
    matrix:
      termination: [env, hidden]
      seed: [0, 1, 2]
  evaluate:
    type: evaluate
    inputs: {policy: ppo}
