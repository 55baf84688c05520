"""In-memory demonstration data handed from the data plane to learners."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Transitions:
    """Aligned (s_t, a_t, s_{t+1}) samples from one or more episodes.

    Attributes:
        obs: (N, *obs_shape) observations as the learner sees them: float32 state vectors
            (N, d), or uint8 frame stacks (N, 4, 84, 84) for Atari (oldest frame first).
        actions: (N,) int64 for discrete action spaces, (N, action_dim) float32 otherwise.
        next_obs: (N, *obs_shape) observation after the action (the terminal one at episode end).
        dones: (N,) bool, True where the episode ended after this step.
        episode_index: (N,) int64 episode of each sample.
        n_actions: number of discrete actions, or None for continuous actions.
        action_low / action_high: bounds of a continuous action space (None if discrete).
        obs_mean / obs_std: frozen observation normalisation of the expert, if any (state only).
    """

    obs: np.ndarray
    actions: np.ndarray
    next_obs: np.ndarray
    dones: np.ndarray
    episode_index: np.ndarray
    n_actions: int | None = None
    action_low: np.ndarray | None = None
    action_high: np.ndarray | None = None
    obs_mean: np.ndarray | None = field(default=None, repr=False)
    obs_std: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        n = len(self.obs)
        for name in ("actions", "next_obs", "dones", "episode_index"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"Transitions.{name} has {len(getattr(self, name))} rows, obs has {n}")

    def __len__(self) -> int:
        return len(self.obs)

    @property
    def discrete(self) -> bool:
        return self.n_actions is not None

    @property
    def is_image(self) -> bool:
        return self.obs.ndim == 4
