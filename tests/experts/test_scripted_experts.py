"""Scripted experts really control their tasks (they let tests collect without training)."""

from __future__ import annotations

import numpy as np
import pytest

from demoflow.errors import ConfigError, NotFoundError
from demoflow.experts import SCRIPTED_EXPERTS, ExpertPolicy, scripted_for
from demoflow.experts.evaluation import rollout_returns
from demoflow.tasks import get_task


def test_cartpole_lqr_scores_at_least_475():
    task = get_task("CartPole-v1")
    policy = SCRIPTED_EXPERTS.get("cartpole-lqr")(task)
    assert isinstance(policy, ExpertPolicy) and policy.obs_rms is None
    rollouts = rollout_returns(policy, task, episodes=5)
    assert rollouts.returns.min() >= 475
    assert rollouts.seeds == [task.eval.seed + k for k in range(5)]


def test_noisy_cartpole_is_suboptimal():
    task = get_task("CartPole-v1")
    rollouts = rollout_returns(SCRIPTED_EXPERTS.get("cartpole-lqr-noisy")(task), task, episodes=20)
    assert 250 < rollouts.mean < 475  # seed 001's suboptimal expert: 402 ± 134


def test_pendulum_energy_swing_up_beats_the_solved_line():
    task = get_task("Pendulum-v1")
    policy = SCRIPTED_EXPERTS.get("pendulum-energy")(task)
    rollouts = rollout_returns(policy, task, episodes=10)
    assert rollouts.mean > task.eval.success_threshold  # -200 (seed 001 Table 3.2)
    action = policy.act(np.array([-1.0, 0.0, 0.0], dtype=np.float32))  # hanging down at rest
    assert action.shape == (1,) and action.dtype == np.float32 and abs(action[0]) == 2.0


def test_random_policy_respects_the_action_space():
    for name in ("CartPole-v1", "Hopper-v5"):
        task = get_task(name)
        policy = SCRIPTED_EXPERTS.get("random")(task)
        assert all(task.action_space.contains(policy.act(None)) for _ in range(5))


def test_scripted_expert_refuses_other_tasks_and_lists_choices():
    with pytest.raises(ConfigError) as err:
        SCRIPTED_EXPERTS.get("cartpole-lqr")(get_task("Pendulum-v1"))
    assert "pendulum-energy" in str(err.value)
    with pytest.raises(NotFoundError):
        SCRIPTED_EXPERTS.get("nope")
    assert scripted_for("CartPole-v1")[0] == "cartpole-lqr" and "random" in scripted_for("Hopper-v5")


def test_reseed_restarts_the_noise_streams():
    from demoflow.experts.scripted import CartPoleLQR, RandomPolicy
    from demoflow.tasks import get_task

    obs = np.zeros(4, dtype=np.float32)
    noisy = CartPoleLQR(epsilon=0.5)
    noisy.reseed(7)
    first = [noisy.act(obs) for _ in range(50)]
    noisy.reseed(7)
    assert [noisy.act(obs) for _ in range(50)] == first
    rand = RandomPolicy(get_task("Pendulum-v1"))
    rand.reseed(3)
    a = [rand.act(obs[:3]) for _ in range(5)]
    rand.reseed(3)
    assert all(np.array_equal(x, y) for x, y in zip(a, [rand.act(obs[:3]) for _ in range(5)]))
