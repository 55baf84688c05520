"""LearnedRewardVecEnv: learned reward in, true reward to info, terminal obs at done, one batch."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from demoflow.rl.reward_wrapper import LearnedRewardVecEnv, find_wrapper, standardize_reward
from tests.rl.helpers import ConstantReward, NextObsReward, counter_env


def _venv(n: int = 3, fall_at: int = 3) -> DummyVecEnv:
    return DummyVecEnv([lambda: counter_env(fall_at=fall_at, limit=10) for _ in range(n)])


def test_rewards_replaced_true_reward_in_info_and_one_batched_call_per_step() -> None:
    model = NextObsReward()
    env = LearnedRewardVecEnv(_venv(3), model)
    env.reset()
    obs, rewards, dones, infos = env.step(np.array([1, 1, 1]))
    # learned reward = s'[0] = t = 1 for every env; the env's own reward (1.0) is in the info
    np.testing.assert_array_equal(rewards, [1.0, 1.0, 1.0])
    assert [info["true_reward"] for info in infos] == [1.0, 1.0, 1.0]
    obs, rewards, _, _ = env.step(np.array([1, 1, 1]))
    np.testing.assert_array_equal(rewards, [2.0, 2.0, 2.0])
    assert model.calls == [3, 3]  # one call per step, the whole batch of envs at once
    assert rewards.dtype == np.float32


def test_terminal_observation_is_scored_at_done_not_the_reset_obs() -> None:
    model = NextObsReward()
    env = LearnedRewardVecEnv(_venv(2, fall_at=3), model)
    env.reset()
    for _ in range(2):
        env.step(np.array([0, 0]))
    obs, rewards, dones, infos = env.step(np.array([0, 0]))  # t = 3: both fall
    assert dones.all()
    np.testing.assert_array_equal(obs[:, 0], [0.0, 0.0])  # the VecEnv already reset them
    np.testing.assert_array_equal(rewards, [3.0, 3.0])  # scored on the terminal obs s_3 (t = 3)
    # episode bookkeeping: learned return 1 + 2 + 3, true return 3 x 1.0, length 3
    assert infos[0]["episode_learned_return"] == pytest.approx(6.0)
    assert infos[0]["episode_true_return"] == pytest.approx(3.0)
    assert infos[0]["episode_length"] == 3
    # the next step pairs the reset obs (t = 0) with t = 1: returns start again from zero
    _, rewards, _, infos = env.step(np.array([0, 0]))
    np.testing.assert_array_equal(rewards, [1.0, 1.0])
    assert "episode_true_return" not in infos[0]


def test_obs_actions_next_obs_are_aligned_in_recorded_transitions() -> None:
    env = LearnedRewardVecEnv(_venv(2, fall_at=2), NextObsReward(), record_transitions=True)
    env.reset()
    env.step(np.array([0, 1]))
    env.step(np.array([0, 1]))  # env 0 falls at t = 2, env 1 balances
    batch = env.pop_transitions()
    assert batch["obs"].shape == (4, 2) and batch["actions"].shape == (4,)
    np.testing.assert_array_equal(batch["obs"][:, 0], [0, 0, 1, 1])
    np.testing.assert_array_equal(batch["next_obs"][:, 0], [1, 1, 2, 2])  # env 0's s_2 is its terminal obs
    np.testing.assert_array_equal(batch["actions"], [0, 1, 0, 1])
    np.testing.assert_array_equal(batch["dones"], [False, False, True, False])
    assert env.pop_transitions() == {}


def test_pass_through_without_model_keeps_the_true_reward() -> None:
    env = LearnedRewardVecEnv(_venv(2))
    env.reset()
    _, rewards, _, infos = env.step(np.array([1, 1]))
    np.testing.assert_array_equal(rewards, [1.0, 1.0])
    assert infos[1]["true_reward"] == 1.0


def test_standardisation_divides_by_running_return_std_and_logs_raw_returns() -> None:
    inner = LearnedRewardVecEnv(_venv(1, fall_at=100), ConstantReward(5.0))
    env = standardize_reward(inner, gamma=0.99)
    env.reset()
    _, r1, _, _ = env.step(np.array([1]))
    # first step: return 5, RMS after one update: mean 5/(1+1e-4)..., var ~ 0 + ... -> compute as SB3 does
    rms = env.ret_rms
    assert r1[0] == pytest.approx(5.0 / np.sqrt(rms.var + env.epsilon), rel=1e-5)
    assert env.get_original_reward()[0] == pytest.approx(5.0)
    assert find_wrapper(env, LearnedRewardVecEnv) is inner
    for _ in range(9):
        _, _, dones, infos = env.step(np.array([1]))
    assert dones[0] and infos[0]["episode_learned_return"] == pytest.approx(50.0)  # raw, unstandardised
