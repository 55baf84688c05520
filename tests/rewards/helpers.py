"""Tiny synthetic Transitions and tiny learner configs for the reward tests."""

from __future__ import annotations

from typing import Any

import numpy as np

from demoflow.data.types import Transitions
from demoflow.rewards import REWARD_LEARNERS

FRAME = (4, 84, 84)


def image_transitions(n: int = 8, n_actions: int = 3, seed: int = 0, episodes: int = 1,
                      action_dim: int | None = None) -> Transitions:
    """n random uint8 4×84×84 frame-stack pairs with discrete actions (continuous if action_dim)."""
    rng = np.random.default_rng(seed)
    obs = rng.integers(0, 256, (n, *FRAME), dtype=np.uint8)
    nxt = rng.integers(0, 256, (n, *FRAME), dtype=np.uint8)
    if action_dim is not None:
        return Transitions(obs, rng.uniform(-1, 1, (n, action_dim)).astype(np.float32), nxt, np.zeros(n, bool),
                           np.zeros(n, np.int64))
    return Transitions(obs, rng.integers(0, n_actions, n).astype(np.int64), nxt, np.zeros(n, bool),
                       np.repeat(np.arange(episodes), -(-n // episodes))[:n].astype(np.int64), n_actions=n_actions)


def state_transitions(n: int = 24, d: int = 5, action_dim: int = 2, discrete: bool = False, seed: int = 0) -> Transitions:
    """n float32 state-vector pairs (raw scale, with frozen mean/std) and continuous or discrete actions."""
    rng = np.random.default_rng(seed)
    mean, std = rng.normal(size=d).astype(np.float32), rng.uniform(0.5, 2.0, d).astype(np.float32)
    obs = (mean + std * rng.normal(size=(n, d))).astype(np.float32)
    nxt = (obs + 0.1 * std * rng.normal(size=(n, d))).astype(np.float32)
    if discrete:
        return Transitions(obs, rng.integers(0, action_dim, n).astype(np.int64), nxt, np.zeros(n, bool),
                           np.zeros(n, np.int64), n_actions=action_dim, obs_mean=mean, obs_std=std)
    return Transitions(obs, rng.uniform(-1, 1, (n, action_dim)).astype(np.float32), nxt, np.zeros(n, bool),
                       np.zeros(n, np.int64), action_low=-np.ones(action_dim, np.float32),
                       action_high=np.ones(action_dim, np.float32), obs_mean=mean, obs_std=std)


# The smallest sensible setting of every field a learner might have; each learner takes the subset
# its Config defines, so a newly registered learner is covered without editing the tests.
TINY: dict[str, Any] = {
    "epochs": 1, "batch_size": 4, "stride": 1, "k": 2, "l_h": 4, "l_q": 2, "fa_hidden": 8,
    "mlp_hidden": 8, "hidden": (8,), "latent_dim": 4, "latent_channels": 2, "demo_batch_size": 4,
}


def tiny_config(name: str, **overrides: Any) -> dict[str, Any]:
    fields = REWARD_LEARNERS.get(name).Config.model_fields
    cfg = {k: v for k, v in TINY.items() if k in fields}
    cfg.update(overrides)
    return cfg
