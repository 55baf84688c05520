"""BC: the loss falls, the demo actions are reproduced, and the network IS PPO's policy."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from demoflow.data.types import Transitions
from demoflow.rl.bc import train_bc
from demoflow.rl.hyperparams import policy_kwargs, resolve_rl_config


def _ppo(env_id: str, seed: int = 0):
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    rl = resolve_rl_config("classic", "ppo", overrides={"n_steps": 32})
    name, kwargs = policy_kwargs(rl.policy)
    return PPO(name, make_vec_env(env_id, n_envs=2, seed=seed), n_steps=32, batch_size=32, policy_kwargs=kwargs, seed=seed, device="cpu")


def _cartpole_demo(n: int = 256, seed: int = 0) -> Transitions:
    """Demo of the rule 'push towards the side the pole leans to' (obs[2] = pole angle)."""
    rng = np.random.default_rng(seed)
    obs = rng.normal(0, 0.05, size=(n, 4)).astype(np.float32)
    actions = (obs[:, 2] + 0.5 * obs[:, 3] > 0).astype(np.int64)
    return Transitions(obs, actions, obs.copy(), np.zeros(n, bool), np.zeros(n, np.int64), n_actions=2)


def test_bc_reduces_loss_and_learns_discrete_demo_actions() -> None:
    torch.set_num_threads(1)
    model = _ppo("CartPole-v1")
    demo = _cartpole_demo()
    result = train_bc(model.policy, demo, epochs=30, seed=0)
    assert result.loss[-1] < 0.5 * result.loss[0]
    assert result.steps == 30 * (256 // 32)
    assert result.metrics["bc_accuracy"] > 0.9
    assert not model.policy.training  # left in eval mode


def test_bc_on_continuous_actions_fits_the_mean_action() -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    torch.set_num_threads(1)
    rl = resolve_rl_config("mujoco")
    name, kwargs = policy_kwargs(rl.policy)
    model = PPO(name, make_vec_env("InvertedPendulum-v5", n_envs=1, seed=0), n_steps=64, batch_size=32, policy_kwargs=kwargs, seed=0, device="cpu")
    rng = np.random.default_rng(1)
    obs = rng.normal(0, 0.1, size=(320, 4)).astype(np.float32)
    actions = np.clip(obs @ np.array([0.5, 10.0, 0.5, 1.0], dtype=np.float32), -3, 3).reshape(-1, 1)
    demo = Transitions(obs, actions, obs.copy(), np.zeros(320, bool), np.zeros(320, np.int64))
    before = train_bc(model.policy, demo, epochs=1, seed=0).metrics["bc_action_mse"]
    after = train_bc(model.policy, demo, epochs=60, seed=0)
    assert after.metrics["bc_action_mse"] < 0.2 * before
    assert after.neglogp[-1] < after.neglogp[0]


def test_bc_network_warm_starts_ppo() -> None:
    """The cloned weights load into a fresh PPO policy and act identically, and PPO trains on."""
    torch.set_num_threads(1)
    cloned = _ppo("CartPole-v1", seed=0)
    demo = _cartpole_demo()
    train_bc(cloned.policy, demo, epochs=20, seed=0)
    fresh = _ppo("CartPole-v1", seed=1)
    fresh.policy.load_state_dict(cloned.policy.state_dict())
    a1, _ = cloned.policy.predict(demo.obs, deterministic=True)
    a2, _ = fresh.policy.predict(demo.obs, deterministic=True)
    np.testing.assert_array_equal(a1, a2)
    assert (a2 == demo.actions).mean() > 0.9
    fresh.learn(64)  # PPO continues from the cloned policy
    assert fresh.num_timesteps >= 64


def test_bc_refuses_mismatched_observations() -> None:
    from demoflow.errors import DataError

    model = _ppo("CartPole-v1")
    bad = Transitions(np.zeros((4, 3), np.float32), np.zeros(4, np.int64), np.zeros((4, 3), np.float32),
                      np.zeros(4, bool), np.zeros(4, np.int64), n_actions=2)
    with pytest.raises(DataError, match="do not fit"):
        train_bc(model.policy, bad, epochs=1)
