# The embedded default (README command 1): a few minutes on 2 cores, local store, small budget.
# CartPole PPO expert (RL-Zoo settings, 60k steps) -> 20 demonstrations -> clean -> subset of 5.
name: quickstart
description: "CartPole-v1: PPO expert, 20 demos into a LeRobot dataset with a card, clean, keep 5."
stages:
  expert:
    type: expert
    params: {task: CartPole-v1, algo: ppo, steps: 60000, seed: 0}
  demos:
    type: collect
    inputs: {expert: expert}
    params: {episodes: 20, seed: 0, mode: deterministic}
  clean:
    type: clean
    inputs: {dataset: demos}
    params: {min_return: 400, drop_duplicates: true}
  subset:
    type: truncate
    inputs: {dataset: clean}
    params: {mode: subset, n: 5, sample: true, seed: 0}
