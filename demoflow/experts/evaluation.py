"""Score an expert on the task's TRUE reward over fixed seeds (used by the expert stage)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from demoflow.experts.base import ExpertPolicy


@dataclass(frozen=True)
class Rollouts:
    """Returns of evaluation episodes.

    Attributes:
        returns: (episodes,) undiscounted true-reward return of each episode.
        lengths: (episodes,) steps of each episode.
        seeds: reset seed of each episode.
    """

    returns: np.ndarray
    lengths: np.ndarray
    seeds: list[int]

    @property
    def mean(self) -> float:
        return float(np.mean(self.returns)) if len(self.returns) else float("nan")

    @property
    def std(self) -> float:
        return float(np.std(self.returns)) if len(self.returns) else float("nan")

    def success_rate(self, threshold: float | None) -> float | None:
        """Fraction of episodes whose return reaches ``threshold`` (None without a rule)."""
        return None if threshold is None else float(np.mean(self.returns >= threshold))

    def to_json(self, threshold: float | None = None) -> dict:
        return {
            "episodes": len(self.returns),
            "mean": self.mean,
            "std": self.std,
            "median": float(np.median(self.returns)) if len(self.returns) else None,
            "length_mean": float(np.mean(self.lengths)) if len(self.lengths) else None,
            "success_rate": self.success_rate(threshold),
            "returns": [float(r) for r in self.returns],
            "lengths": [int(n) for n in self.lengths],
            "seeds": list(self.seeds),
        }


def rollout_returns(
    policy: ExpertPolicy,
    task,
    episodes: int,
    seed: int | None = None,
    deterministic: bool | None = None,
    horizon: int | None = None,
    on_episode: Callable[[float, int], None] | None = None,
) -> Rollouts:
    """Run ``episodes`` episodes of ``policy`` in the task's learner env.

    Args:
        policy: the expert; it sees learner observations.
        task: a :class:`demoflow.tasks.Task`.
        episodes: number of episodes; episode k is reset with ``seed + k``.
        seed: first seed (default: the task's evaluation seed).
        deterministic: act with the mode of the policy (default: the task's eval protocol).
        horizon: stop an episode after this many steps (default: the task's eval horizon).
        on_episode: called with (return, length) after each episode (progress bars).

    Returns:
        The episodes' returns and lengths.
    """
    seed = task.eval.seed if seed is None else seed
    deterministic = task.eval.deterministic if deterministic is None else deterministic
    horizon = task.eval.horizon if horizon is None else horizon
    env = task.make(learning=True, record_info=False)
    returns, lengths, seeds = [], [], []
    try:
        for k in range(episodes):
            obs, _ = env.reset(seed=seed + k)
            total, steps, done = 0.0, 0, False
            while not done:
                obs, reward, terminated, truncated, _ = env.step(policy.act(obs, deterministic=deterministic))
                total += float(reward)
                steps += 1
                done = terminated or truncated or (horizon is not None and steps >= horizon)
            returns.append(total)
            lengths.append(steps)
            seeds.append(seed + k)
            if on_episode is not None:
                on_episode(total, steps)
    finally:
        env.close()
    return Rollouts(np.asarray(returns, dtype=np.float64), np.asarray(lengths, dtype=np.int64), seeds)
