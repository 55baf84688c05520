"""The expert stage end to end on tiny budgets: files, checkpoints, cache, hash checks, zips."""

from __future__ import annotations

import json

import numpy as np
import pytest

from demoflow.errors import ConfigError, DataError
from demoflow.experts import load_expert
from demoflow.pipeline.runner import run_instance
from demoflow.stages.base import load_stages
from demoflow.store import Store
from demoflow.tasks import get_task


@pytest.fixture(scope="module")
def spec():
    return load_stages().get("expert")


@pytest.fixture()
def store(tmp_path):
    return Store(home=tmp_path / "home", datasets_root=tmp_path / "datasets")


@pytest.fixture(autouse=True)
def one_thread():
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def test_registration(spec):
    assert spec.kind == "expert" and spec.cli_argument == "task" and spec.version == "1"
    fields = spec.params.model_fields
    for name in ("task", "algo", "steps", "seed", "n_envs", "scripted", "zip_path", "eval_episodes", "overrides"):
        assert name in fields


def test_ppo_cartpole_tiny_budget(spec, store):
    params = spec.params(task="CartPole-v1", algo="ppo", steps=2048, seed=0, eval_episodes=2)
    outcome = run_instance(store, spec, params, {})
    assert not outcome.cached
    artefact = outcome.artefact
    files = {f.path for f in artefact.manifest.files}
    assert {"model.zip", "hyperparams.json", "eval.json", "expert.json"} <= files
    assert "obs_rms.json" not in files  # CartPole's PPO does not normalise
    steps = artefact.manifest.metrics["checkpoint_steps"]
    assert len(steps) == 3 and steps[0] >= 0.1 * 2048 and steps[1] >= 0.5 * 2048 and steps[2] >= 2048
    assert {f"checkpoints/step_{n}.zip" for n in steps} <= files
    metrics = artefact.manifest.metrics
    assert metrics["task"] == "CartPole-v1" and metrics["algo"] == "ppo" and metrics["train_steps"] >= 2048
    evaluation = json.loads((artefact.path / "eval.json").read_text())["final"]
    assert evaluation["episodes"] == 2 and metrics["eval_return_mean"] == pytest.approx(np.mean(evaluation["returns"]))
    hyper = json.loads((artefact.path / "hyperparams.json").read_text())
    assert hyper["n_timesteps"] == 2048 and hyper["n_envs"] == 8 and hyper["learning_rate"] == "lin_0.001"

    again = run_instance(store, spec, params, {})
    assert again.cached and again.artefact.id == artefact.id

    policy = load_expert(artefact)
    obs, _ = get_task("CartPole-v1").make(learning=True).reset(seed=0)
    assert policy.act(obs) in (0, 1)
    early = load_expert(artefact, checkpoint="10%")
    assert early.act(obs) in (0, 1)
    with pytest.raises(DataError):
        load_expert(artefact, checkpoint="33%")

    # a tampered zip is refused before it is unpickled
    with open(artefact.path / "model.zip", "ab") as handle:
        handle.write(b"\0")
    with pytest.raises(DataError) as err:
        load_expert(artefact)
    assert "sha256" in str(err.value)


def test_checkpoints_can_be_evaluated(spec, store):
    params = spec.params(task="CartPole-v1", steps=1024, eval_episodes=1, eval_checkpoints=True)
    artefact = run_instance(store, spec, params, {}).artefact
    metrics = artefact.manifest.metrics
    assert {"eval_return_mean_10pct", "eval_return_mean_50pct"} <= set(metrics)
    assert set(json.loads((artefact.path / "eval.json").read_text())) >= {"final", "10%", "50%"}


def test_normalised_expert_saves_and_applies_statistics(spec, store):
    overrides = {"normalize": True, "n_steps": 64, "batch_size": 64, "n_epochs": 1, "use_sde": False}
    params = spec.params(task="Pendulum-v1", algo="ppo", steps=256, n_envs=1, eval_episodes=1, overrides=overrides)
    artefact = run_instance(store, spec, params, {}).artefact
    files = {f.path for f in artefact.manifest.files}
    assert "obs_rms.json" in files
    assert all(f"checkpoints/step_{n}.obs_rms.json" in files for n in artefact.manifest.metrics["checkpoint_steps"])
    policy = load_expert(artefact)
    mean, var = policy.obs_rms
    assert mean.shape == (3,) and var.shape == (3,) and np.all(var > 0)
    stored = json.loads((artefact.path / "obs_rms.json").read_text())
    np.testing.assert_allclose(mean, stored["mean"])
    action = policy.act(np.array([1.0, 0.0, 0.0], dtype=np.float32))
    assert action.shape == (1,) and -2.0 <= action[0] <= 2.0


def test_scripted_expert_artefact(spec, store):
    params = spec.params(task="CartPole-v1", algo="scripted", eval_episodes=2)
    artefact = run_instance(store, spec, params, {}).artefact
    assert artefact.manifest.metrics["scripted"] == "cartpole-lqr"
    assert artefact.manifest.metrics["eval_return_mean"] == 500.0
    policy = load_expert(artefact)
    assert policy.act(np.zeros(4, dtype=np.float32)) in (0, 1)


def test_user_zip_expert(spec, store, tmp_path):
    from stable_baselines3 import PPO

    good = tmp_path / "cartpole.zip"
    PPO("MlpPolicy", get_task("CartPole-v1").make(learning=True), n_steps=64, batch_size=64).save(str(good))
    params = spec.params(task="CartPole-v1", algo="zip", zip_path=str(good), eval_episodes=1)
    artefact = run_instance(store, spec, params, {}).artefact
    assert artefact.manifest.metrics["zip_algo"] == "ppo"
    assert "execute code" in (artefact.path / "stage.log").read_text()
    assert load_expert(artefact).act(np.zeros(4, dtype=np.float32)) in (0, 1)
    assert params.zip_sha256 == artefact.manifest.metrics["zip_sha256"]

    # the same path with different bytes is a different artefact, not a stale cache hit
    PPO("MlpPolicy", get_task("CartPole-v1").make(learning=True), n_steps=64, batch_size=64, seed=1).save(str(good))
    changed = spec.params(task="CartPole-v1", algo="zip", zip_path=str(good), eval_episodes=1)
    assert changed.zip_sha256 != params.zip_sha256
    assert not run_instance(store, spec, changed, {}).cached

    wrong = spec.params(task="Pendulum-v1", algo="zip", zip_path=str(good), eval_episodes=1)
    with pytest.raises(DataError) as err:
        run_instance(store, spec, wrong, {})
    assert "Discrete(2)" in str(err.value)


def test_bad_requests_fail_before_training(spec, store):
    with pytest.raises(ConfigError):
        run_instance(store, spec, spec.params(task="CartPole-v1", algo="sac", steps=100), {})
    with pytest.raises(ConfigError):
        run_instance(store, spec, spec.params(task="CartPole-v1", steps=100, overrides={"n_epoch": 2}), {})
    with pytest.raises(ConfigError):
        run_instance(store, spec, spec.params(task="Hopper-v5", algo="scripted"), {})


@pytest.mark.slow
def test_atari_cnn_expert_tiny_budget(spec, store):
    """CnnPolicy on the (4, 84, 84) uint8 learner env; sampled evaluation (Atari protocol)."""
    overrides = {"n_steps": 64, "batch_size": 64, "n_epochs": 1}
    params = spec.params(task="Breakout-v5", steps=128, n_envs=2, eval_episodes=1, eval_horizon=50, overrides=overrides)
    artefact = run_instance(store, spec, params, {}).artefact
    evaluation = json.loads((artefact.path / "eval.json").read_text())
    assert evaluation["deterministic"] is False and evaluation["final"]["lengths"] == [50]
    policy = load_expert(artefact)
    frames = get_task("Breakout-v5").make(learning=True)
    obs, _ = frames.reset(seed=0)
    assert obs.shape == (4, 84, 84) and 0 <= policy.act(obs, deterministic=False) < 4
