"""SB3 experts: frozen normalisation, user-zip space checks, hyper-parameter tables."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from demoflow.errors import ConfigError, DataError
from demoflow.experts import ObsNormaliser, load_sb3_zip
from demoflow.experts import hyperparams
from demoflow.experts.sb3 import detect_algo, read_zip_data
from demoflow.tasks import TASKS, get_task


@pytest.fixture(scope="module")
def zips(tmp_path_factory):
    """Untrained SB3 models saved on three learner envs (saving needs no training)."""
    import torch
    from stable_baselines3 import PPO, SAC

    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("zips")
    paths = {}
    for key, algo, task in [("ppo_cartpole", PPO, "CartPole-v1"), ("ppo_pendulum", PPO, "Pendulum-v1"),
                            ("sac_pendulum", SAC, "Pendulum-v1")]:  # fmt: skip
        model = algo("MlpPolicy", get_task(task).make(learning=True), n_steps=64, batch_size=64) if algo is PPO else \
            algo("MlpPolicy", get_task(task).make(learning=True), buffer_size=100)
        paths[key] = root / f"{key}.zip"
        model.save(str(paths[key]))
    import gymnasium as gym

    rescaled = gym.wrappers.RescaleAction(get_task("Pendulum-v1").make(learning=True), -1.0, 1.0)
    paths["ppo_pendulum_unit_actions"] = root / "unit.zip"
    PPO("MlpPolicy", rescaled, n_steps=64, batch_size=64).save(str(paths["ppo_pendulum_unit_actions"]))
    return paths


def test_obs_normaliser_matches_vec_normalize(tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv = VecNormalize(DummyVecEnv([lambda: get_task("Pendulum-v1").make()]))
    venv.reset()
    for _ in range(20):
        venv.step(np.array([venv.action_space.sample()]))
    frozen = ObsNormaliser.from_vec_normalize(venv)
    frozen.save(tmp_path / "rms.json")
    again = ObsNormaliser.load(tmp_path / "rms.json")
    raw = np.array([[0.5, -0.2, 3.0]], dtype=np.float32)
    np.testing.assert_allclose(again(raw), venv.normalize_obs(raw), rtol=1e-6)


def test_user_zip_with_wrong_spaces_is_refused_listing_both(zips):
    with pytest.raises(DataError) as err:
        load_sb3_zip(zips["ppo_pendulum"], get_task("CartPole-v1"))
    message = str(err.value)
    assert "Box(3,)" in message and "Box(4,)" in message  # observation: zip vs task
    assert "Discrete(2)" in message  # the task's action space


def test_user_zip_with_the_right_spaces_loads_and_warns(zips, caplog):
    task = get_task("CartPole-v1")
    with caplog.at_level(logging.WARNING, logger="demoflow.experts"):
        policy = load_sb3_zip(zips["ppo_cartpole"], task)
    assert any("execute code" in r.message for r in caplog.records)
    obs, _ = task.make(learning=True).reset(seed=0)
    action = policy.act(obs)
    assert isinstance(action, int) and action in (0, 1) and policy.obs_rms is None


def test_user_zip_action_bounds_are_checked(zips):
    with pytest.raises(DataError) as err:
        load_sb3_zip(zips["ppo_pendulum_unit_actions"], get_task("Pendulum-v1"))
    message = str(err.value)
    assert "observation space" not in message and "[-1]..[1]" in message and "[-2]..[2]" in message


def test_algorithm_is_detected_from_plain_json(zips):
    assert detect_algo(read_zip_data(zips["ppo_cartpole"])) == "ppo"
    assert detect_algo(read_zip_data(zips["sac_pendulum"])) == "sac"
    policy = load_sb3_zip(zips["sac_pendulum"], get_task("Pendulum-v1"))
    action = policy.act(np.zeros(3, dtype=np.float32))
    assert action.shape == (1,) and -2.0 <= action[0] <= 2.0


def test_a_file_that_is_not_a_zip_is_refused(tmp_path):
    bogus = tmp_path / "model.zip"
    bogus.write_text("not a zip")
    with pytest.raises(DataError):
        load_sb3_zip(bogus, get_task("CartPole-v1"))
    with pytest.raises(DataError):
        load_sb3_zip(tmp_path / "missing.zip", get_task("CartPole-v1"))


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_every_yaml_entry_is_a_task_and_builds(algo):
    table = hyperparams.load_table(algo)
    assert table and set(table) <= set(TASKS.names())
    for name, entry in table.items():
        kwargs = hyperparams.algo_kwargs(algo, entry)
        assert isinstance(entry["n_timesteps"], int) and entry["n_timesteps"] > 0
        for key in ("learning_rate", "clip_range", "gamma"):
            if key in kwargs:  # numbers (or schedules), never strings
                assert not isinstance(kwargs[key], str), (name, key)


def test_ppo_covers_every_task_and_sac_every_continuous_one():
    assert set(hyperparams.load_table("ppo")) == set(TASKS.names())
    continuous = {n for n in TASKS.names() if not get_task(n).discrete}
    assert set(hyperparams.load_table("sac")) == continuous


def test_linear_schedule_and_overrides():
    entry = hyperparams.resolve("ppo", "CartPole-v1", {"n_epochs": 3, "policy_kwargs": {"net_arch": [8]}})
    kwargs = hyperparams.algo_kwargs("ppo", entry)
    assert kwargs["n_epochs"] == 3 and kwargs["policy_kwargs"] == {"net_arch": [8]}
    assert kwargs["learning_rate"](1.0) == pytest.approx(1e-3) and kwargs["learning_rate"](0.5) == pytest.approx(5e-4)
    with pytest.raises(ConfigError) as err:
        hyperparams.algo_kwargs("ppo", {**entry, "n_epoch": 3})
    assert "n_epochs" in str(err.value)
    with pytest.raises(ConfigError):
        hyperparams.resolve("sac", "CartPole-v1")
