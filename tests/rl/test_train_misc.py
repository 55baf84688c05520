"""run_finetune on frames (CNN policy, uint8 stacks to the reward model) and the bench."""

from __future__ import annotations

import numpy as np


class _FrameReward:
    adversarial = False

    def __init__(self) -> None:
        self.shapes: set[tuple] = set()

    def reward(self, obs, actions, next_obs):
        self.shapes.add((obs.shape[1:], obs.dtype.str, next_obs.shape[1:], actions.shape))
        return np.asarray(next_obs, dtype=np.float32).mean(axis=(1, 2, 3)) / 255.0


def test_atari_finetune_scores_uint8_frame_stacks_and_saves_a_cnn_policy(tmp_path) -> None:
    from demoflow.rl.evaluation import run_episodes
    from demoflow.rl.policy_io import load_policy
    from demoflow.rl.train import FinetuneConfig, run_finetune
    from demoflow.tasks import get_task

    task = get_task("Breakout-v5")
    reward = _FrameReward()
    cfg = FinetuneConfig(steps=64, n_envs=2, overrides={"n_steps": 16, "batch_size": 16, "n_epochs": 1})
    result = run_finetune(task, cfg, tmp_path, reward)
    assert result.metrics["profile"] == "atari" and result.metrics["env_steps"] == 64
    assert reward.shapes == {((4, 84, 84), "|u1", (4, 84, 84), (2,))}  # one batched call over both envs
    assert not (tmp_path / "obs_rms.json").exists()  # frames are not normalised by VecNormalize
    policy = load_policy(tmp_path, task)  # the shared CNN extractor survives safetensors
    assert [r.length for r in run_episodes(lambda o: policy.act(o), task, [0], horizon=20)] == [20]


def test_bench_finetune_reports_both_runs(capsys) -> None:
    from demoflow.bench_finetune import bench_finetune

    report = bench_finetune("InvertedPendulum-v5", steps=256, learner="giril", n_envs=2, fit_epochs=1)
    assert report["true"]["env_steps"] == report["learned"]["env_steps"] == 256
    assert report["learned"]["reward_calls"] == 128  # one batched call per step of the 2 envs
    assert report["ratio"] == round(report["learned"]["steps_per_s"] / report["true"]["steps_per_s"], 3)
    assert "learned / true" in capsys.readouterr().err


def test_trpo_generator_for_gail_and_plain_trpo(tmp_path) -> None:
    """Seed 001's GAIL generator is TRPO (sb3-contrib): same phases, another SB3 class."""
    import json

    from sb3_contrib import TRPO

    from demoflow.rl.train import FinetuneConfig, run_finetune
    from demoflow.tasks import get_task
    from tests.rl.helpers import ConstantReward

    class _Adversarial(ConstantReward):
        adversarial = True

        def __init__(self) -> None:
            super().__init__(0.5)
            self.batches: list[int] = []

        def update(self, obs, actions, next_obs):
            self.batches.append(len(obs))
            return {"loss": 0.0}

        def save(self, directory) -> None:
            directory.mkdir()

    task = get_task("InvertedPendulum-v5")
    tiny = {"n_envs": 2, "overrides": {"n_steps": 64, "batch_size": 64}}
    learner = _Adversarial()
    result = run_finetune(task, FinetuneConfig(algo="gail", generator="trpo", steps=256, **tiny), tmp_path / "gail", learner)
    assert isinstance(result.model, TRPO) and learner.batches == [128, 128]
    result = run_finetune(task, FinetuneConfig(algo="trpo", steps=128, **tiny), tmp_path / "trpo")
    assert isinstance(result.model, TRPO)
    assert json.loads((tmp_path / "trpo" / "policy.json").read_text())["generator"] == "trpo"
