"""run_episodes / summarise: exact numbers against an independent roll-out."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from demoflow.rl.evaluation import EpisodeResult, run_episodes, summarise
from demoflow.tasks import get_task


def _independent_cartpole_returns(seeds: list[int], action: int) -> list[tuple[float, int]]:
    out = []
    for seed in seeds:
        env = gym.make("CartPole-v1")
        env.reset(seed=seed)
        ret, n = 0.0, 0
        while True:
            _, r, term, trunc, _ = env.step(action)
            ret, n = ret + r, n + 1
            if term or trunc:
                break
        out.append((ret, n))
    return out


def test_constant_policy_matches_an_independent_rollout_and_does_not_depend_on_batching() -> None:
    task = get_task("CartPole-v1")
    seeds = [100 + k for k in range(7)]
    act = lambda obs: np.zeros(len(obs), dtype=np.int64)  # noqa: E731  always push left
    want = _independent_cartpole_returns(seeds, 0)
    for n_envs in (1, 3, 16):
        got = run_episodes(act, task, seeds, horizon=None, n_envs=n_envs)
        assert [(r.ret, r.length) for r in got] == want
        assert [r.seed for r in got] == seeds and [r.episode for r in got] == list(range(7))
    assert all(r.success is False for r in got)  # CartPole success = return >= 475


def test_horizon_cuts_episodes() -> None:
    task = get_task("InvertedPendulum-v5")
    obs_gain = np.array([0.5, 10.0, 0.5, 1.0], dtype=np.float32)
    act = lambda obs: np.clip(obs @ obs_gain, -3, 3).reshape(-1, 1)  # noqa: E731  a PD controller balances
    got = run_episodes(act, task, [0, 1], horizon=50)
    assert [r.length for r in got] == [50, 50] and [r.ret for r in got] == [50.0, 50.0]


def test_summary_statistics_and_percentages() -> None:
    results = [EpisodeResult(k, k, r, n, s) for k, (r, n, s) in enumerate([(10.0, 5, False), (20.0, 6, True), (60.0, 9, True)])]
    s = summarise(results, demo_return=40.0, expert_return=80.0)
    assert s["return_mean"] == pytest.approx(30.0)
    assert s["return_std"] == pytest.approx(np.std([10, 20, 60]))  # population std
    assert s["return_median"] == 20.0 and s["return_min"] == 10.0 and s["return_max"] == 60.0
    assert s["length_mean"] == pytest.approx(20 / 3) and s["length_median"] == 6.0
    assert s["success_rate"] == pytest.approx(2 / 3)
    assert s["pct_demo"] == pytest.approx(75.0) and s["pct_expert"] == pytest.approx(37.5)
    assert summarise(results)["pct_demo"] is None
    none = summarise([EpisodeResult(0, 0, 1.0, 1, None)])
    assert none["success_rate"] is None
