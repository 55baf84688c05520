"""termination='hidden': fixed horizon, absorbing state, no profit from survival alone."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from demoflow.errors import ConfigError
from demoflow.rl.envs import AbsorbingTermination, make_vec_env
from demoflow.rl.reward_wrapper import LearnedRewardVecEnv
from tests.rl.helpers import ConstantReward, NextObsReward, counter_env


def test_absorbing_state_semantics_step_by_step() -> None:
    env = AbsorbingTermination(counter_env(fall_at=3, limit=100), horizon=6)
    obs, _ = env.reset(seed=0)
    seen = []
    for t in range(1, 7):
        obs, reward, terminated, truncated, info = env.step(0)
        seen.append((obs[0], reward, terminated, truncated, bool(info.get("absorbing")), bool(info.get("true_terminated"))))
    assert seen == [
        (1, 1.0, False, False, False, False),
        (2, 1.0, False, False, False, False),
        (3, 1.0, False, False, False, True),  # the true termination: hidden from the learner
        (3, 0.0, False, False, True, False),  # absorbing: frozen terminal obs, true reward 0
        (3, 0.0, False, False, True, False),
        (3, 0.0, False, True, True, False),  # horizon T = 6: truncated
    ]
    obs, _ = env.reset()
    assert obs[0] == 0  # a reset leaves the absorbing state
    assert env.step(1)[0][0] == 1


def test_wrapped_env_time_limit_before_horizon_passes_through() -> None:
    env = AbsorbingTermination(counter_env(fall_at=99, limit=4), horizon=10)
    env.reset()
    flags = [env.step(1)[3] for _ in range(4)]
    assert flags == [False, False, False, True]


def test_constant_reward_gives_every_policy_the_same_return_only_when_hidden() -> None:
    """The survival bias: with early termination a constant positive reward pays for surviving."""

    def learned_return(termination_hidden: bool, action: int) -> float:
        make = (lambda: AbsorbingTermination(counter_env(3, 8), 8)) if termination_hidden else (lambda: counter_env(3, 8))
        env = LearnedRewardVecEnv(DummyVecEnv([make]), ConstantReward(1.0))
        env.reset()
        while True:
            _, _, dones, infos = env.step(np.array([action]))
            if dones[0]:
                return infos[0]["episode_learned_return"], infos[0]["episode_true_return"], infos[0]["episode_true_length"]

    falls, survives = learned_return(False, 0), learned_return(False, 1)
    assert falls[0] == 3 and survives[0] == 8  # env termination: surviving earns more
    falls, survives = learned_return(True, 0), learned_return(True, 1)
    assert falls[0] == survives[0] == 8  # hidden: identical learned return, no survival signal
    assert falls[1:] == (3.0, 3) and survives[1:] == (8.0, 8)  # while the TRUE return stays exact


def test_absorbing_transitions_are_scored_on_the_frozen_terminal_obs() -> None:
    env = LearnedRewardVecEnv(DummyVecEnv([lambda: AbsorbingTermination(counter_env(2, 50), 4)]), NextObsReward())
    env.reset()
    rewards = [env.step(np.array([0]))[1][0] for _ in range(4)]
    assert rewards == [1.0, 2.0, 2.0, 2.0]  # r(s_abs, a, s_abs) with s_abs = s_2


def test_hidden_termination_on_inverted_pendulum_runs_to_the_time_limit() -> None:
    from demoflow.tasks import get_task

    task = get_task("InvertedPendulum-v5")
    venv = LearnedRewardVecEnv(make_vec_env(task, 2, seed=0, termination="hidden"), ConstantReward(1.0))
    venv.reset()
    rng = np.random.default_rng(0)
    for step in range(1, 1001):
        _, _, dones, infos = venv.step(rng.uniform(-3, 3, size=(2, 1)).astype(np.float32))
        if dones.any():
            break
    assert step == 1000 and dones.all()  # random actions fall within a few steps, yet T = 1000
    assert infos[0]["episode_length"] == 1000
    assert infos[0]["episode_true_length"] < 50
    assert infos[0]["episode_true_return"] == infos[0]["episode_true_length"] - 1  # v5: +1 per step but the last
    assert infos[0]["TimeLimit.truncated"]  # SB3 bootstraps the value at the fixed horizon


def test_bad_termination_and_horizon_are_config_errors() -> None:
    from demoflow.rl.envs import env_factory
    from demoflow.tasks import get_task

    with pytest.raises(ConfigError, match="termination"):
        env_factory(get_task("InvertedPendulum-v5"), "never")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="horizon"):
        AbsorbingTermination(counter_env(), 0)
