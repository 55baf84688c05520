"""Stage finetune: a tiny PPO run on a learned reward writes policy, curves, checkpoints; caches."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from demoflow.pipeline.runner import run_instance
from demoflow.stages.base import STAGES, load_stages
from tests.rl.helpers import make_pendulum_dataset

TINY = {"n_envs": 2, "overrides": {"n_steps": 64, "batch_size": 64, "n_epochs": 2}}  # 128 env steps per update


@pytest.fixture
def reward_models(store):
    import torch

    torch.set_num_threads(1)
    load_stages()
    dataset = make_pendulum_dataset(store, steps=200)
    spec = STAGES.get("train_reward")
    models = {name: run_instance(store, spec, spec.params(learner=name, epochs=2), {"dataset": [dataset]}).artefact
              for name in ("vperl", "gail")}
    return dataset, models


def _rows(path):
    with open(path) as handle:
        return list(csv.DictReader(handle))


def test_finetune_on_learned_reward_writes_curves_checkpoints_and_caches(store, reward_models) -> None:
    from demoflow.rl.policy_io import load_policy
    from demoflow.tasks import get_task

    _, models = reward_models
    spec = STAGES.get("finetune")
    params = spec.params(steps=512, seed=0, checkpoints=[256], termination="hidden", horizon=100, **TINY)
    outcome = run_instance(store, spec, params, {"reward_model": [models["vperl"]]})
    art = outcome.artefact
    m = art.manifest.metrics
    assert art.kind == "policy" and m["task"] == "InvertedPendulum-v5" and m["learner"] == "vperl"
    assert m["env_steps"] == 512 and m["termination"] == "hidden"
    for name in ("policy.safetensors", "policy.json", "model.zip", "curves.csv", "rollouts.csv", "finetune.json", "obs_rms.json"):
        assert (art.path / name).is_file(), name
    assert (art.path / "checkpoints" / "step-000000256" / "policy.safetensors").is_file()
    rollouts = _rows(art.path / "rollouts.csv")
    assert [int(r["env_steps"]) for r in rollouts] == [128, 256, 384, 512]
    curves = _rows(art.path / "curves.csv")
    assert len(curves) == 4  # 2 envs x 256 steps, fixed horizon 100: two whole episodes each
    assert all(int(r["length"]) == 100 and int(r["true_length"]) < 100 for r in curves)
    descriptor = json.loads((art.path / "policy.json").read_text())
    assert descriptor["checkpoints"][0]["name"] == "step-000000256" and descriptor["checkpoints"][0]["env_steps"] == 256
    task = get_task("InvertedPendulum-v5")
    loaded = load_policy(art.path, task)
    action = loaded.act(np.zeros((3, 4), np.float32))
    assert action.shape == (3, 1)
    load_policy(art.path, task, "step-000000256")
    assert run_instance(store, spec, params, {"reward_model": [models["vperl"]]}).cached


def test_finetune_env_termination_curves_have_true_and_learned_returns(store, reward_models) -> None:
    _, models = reward_models
    spec = STAGES.get("finetune")
    art = run_instance(store, spec, spec.params(steps=256, **TINY), {"reward_model": [models["vperl"]]}).artefact
    from demoflow.rl.policy_io import read_curves

    curves = read_curves(art.path)
    assert len(curves) > 5  # random early policies fall within a few steps
    for row in curves:
        assert row["true_return"] == row["length"] - 1  # InvertedPendulum-v5: +1 but on the last step
        assert np.isfinite(row["learned_return"]) and row["phase"] == "ppo"
    assert [r["env_steps"] for r in curves] == sorted(r["env_steps"] for r in curves)


def test_gail_updates_the_discriminator_every_rollout(store, reward_models) -> None:
    _, models = reward_models
    spec = STAGES.get("finetune")
    art = run_instance(store, spec, spec.params(algo="gail", steps=384, **TINY), {"reward_model": [models["gail"]]}).artefact
    rollouts = _rows(art.path / "rollouts.csv")
    assert [float(r["disc_updates"]) for r in rollouts] == [1.0, 2.0, 3.0]  # updates_per_round = 1, 3 rollouts
    assert all(r["disc_loss"] != "" for r in rollouts)
    assert (art.path / "discriminator" / "config.json").is_file()


def test_bc_sequences(store, reward_models) -> None:
    dataset, models = reward_models
    spec = STAGES.get("finetune")
    bc = run_instance(store, spec, spec.params(algo="bc", bc_epochs=3, **TINY), {"dataset": [dataset]}).artefact
    assert bc.manifest.metrics["env_steps"] == 0 and bc.manifest.metrics["bc_epochs"] == 3
    assert len(json.loads((bc.path / "bc.json").read_text())["loss"]) == 3
    # continuous profile: observations normalised, statistics started from the demonstrations
    from demoflow.data.lerobot_io import load_transitions
    from demoflow.tasks import get_task

    demo = load_transitions(dataset.path, get_task("InvertedPendulum-v5"))
    rms = json.loads((bc.path / "obs_rms.json").read_text())
    np.testing.assert_allclose(rms["mean"], demo.obs.mean(axis=0), rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(rms["var"], demo.obs.var(axis=0), rtol=1e-3, atol=1e-6)
    # BC+GAIL+PPO: the dataset comes from the GAIL model's lineage; budget halves; PPO half on the true reward
    art = run_instance(store, spec, spec.params(algo="bc+gail+ppo", bc_epochs=2, steps=512, **TINY),
                       {"reward_model": [models["gail"]]}).artefact
    m = art.manifest.metrics
    assert m["bc_dataset"] == dataset.id
    assert [(p["kind"], p["steps"], p["learned_reward"]) for p in m["phases"]] == [
        ("bc", 0, False), ("gail", 256, True), ("rl-true", 256, False)]
    phases = [r["phase"] for r in _rows(art.path / "rollouts.csv")]
    assert phases == ["gail", "gail", "ppo-true", "ppo-true"]
    assert (art.path / "checkpoints" / "bc" / "policy.safetensors").is_file()
