"""Contract tests over EVERY registered task: envs, features, and exact learner-input rebuild."""

from __future__ import annotations

import numpy as np
import pytest

from demoflow.errors import NotFoundError
from demoflow.tasks import RECORD_OBS_KEY, TASKS, get_task

ALL_TASKS = TASKS.names()
STEPS = 6  # a few steps each: the 10 Atari games must stay quick


def test_registry_holds_the_spec_tasks():
    expected = {
        "CartPole-v1", "Pendulum-v1", "LunarLanderContinuous-v3", "InvertedPendulum-v5",
        "InvertedDoublePendulum-v5", "Hopper-v5",
        *(f"{g}-v5" for g in ("KungFuMaster", "BattleZone", "Centipede", "Seaquest", "Qbert", "Breakout",
                              "BeamRider", "SpaceInvaders", "Krull", "TimePilot")),
    }  # fmt: skip
    assert expected <= set(ALL_TASKS)


def test_unknown_task_lists_known_names():
    with pytest.raises(NotFoundError) as err:
        get_task("NoSuchTask-v0")
    message = str(err.value)
    assert "NoSuchTask-v0" in message and "CartPole-v1" in message and "Breakout-v5" in message


def test_gymnasium_atari_id_is_accepted():
    assert get_task("ALE/Breakout-v5") is get_task("Breakout-v5")


def _rollout(env, seed: int, steps: int, reset_at: int | None):
    """Step random actions; returns learner obs, record obs (from info), starts, infos."""
    env.action_space.seed(seed)
    obs, info = env.reset(seed=seed)
    learner, record, starts, infos = [obs], [info[RECORD_OBS_KEY]], [True], [info]
    for t in range(1, steps):
        if t == reset_at:
            obs, info = env.reset(seed=seed + 1)
            starts.append(True)
        else:
            obs, _, terminated, truncated, info = env.step(env.action_space.sample())
            starts.append(False)
            if terminated or truncated:  # keep the sequence going across a natural episode end
                obs, info = env.reset(seed=seed + 2 + t)
                starts[-1] = True
        learner.append(obs)
        record.append(info[RECORD_OBS_KEY])
        infos.append(info)
    return np.stack(learner), np.stack(record), np.array(starts), infos


@pytest.mark.parametrize("name", ALL_TASKS)
def test_task_contract(name):
    task = get_task(name)
    features = task.features()
    assert set(features) == {task.obs_key, "action"}
    obs_feature = features[task.obs_key]
    assert tuple(obs_feature["shape"]) == task.record_observation_space.shape
    if task.modality == "image":
        assert obs_feature["dtype"] == "image" and tuple(obs_feature["shape"]) == (84, 84, 3)
        assert obs_feature["names"] == ["height", "width", "channels"]
        assert task.observation_space.shape == (4, 84, 84) and task.observation_space.dtype == np.uint8
    else:
        assert obs_feature["dtype"] == "float32" and len(obs_feature["names"]) == obs_feature["shape"][0]
        assert task.observation_space.dtype == np.float32
    action = features["action"]
    if task.discrete:
        assert action["dtype"] == "int64" and tuple(action["shape"]) == (1,)
        assert task.n_actions == task.action_space.n
    else:
        assert action["dtype"] == "float32" and tuple(action["shape"]) == task.action_space.shape
    assert task.fps > 0 and task.card and task.eval.episodes > 0

    # record env: observations are exactly what a dataset stores, and info carries the same
    record_env = task.make()
    try:
        obs, info = record_env.reset(seed=3)
        assert obs.shape == tuple(obs_feature["shape"]) and np.array_equal(info[RECORD_OBS_KEY], obs)
        assert obs.dtype == (np.uint8 if task.modality == "image" else np.float32)
        assert ("lives" in info) == task.has_lives
        step_obs, *_, step_info = record_env.step(record_env.action_space.sample())
        assert np.array_equal(step_info[RECORD_OBS_KEY], step_obs)
    finally:
        record_env.close()

    # learner env: its record_obs equals the record env's for the same seed
    learner_env = task.make(learning=True)
    try:
        learner, record, starts, infos = _rollout(learner_env, seed=3, steps=STEPS, reset_at=STEPS - 2)
    finally:
        learner_env.close()
    assert np.array_equal(record[0], obs)
    assert record.shape[1:] == tuple(obs_feature["shape"])
    assert learner.shape[1:] == task.observation_space.shape
    if task.has_lives:
        assert all("lives" in i for i in infos)

    # the loader's rebuild equals what the learner env produced, across the episode boundary
    rebuilt = task.learning_obs(record, starts)
    assert rebuilt.shape == learner.shape and rebuilt.dtype == learner.dtype
    np.testing.assert_array_equal(rebuilt, learner)
