"""view_reward_maps: an .rrd of a reward model's maps over one episode that `rerun rrd stats` reads."""

from __future__ import annotations

import numpy as np
import pytest

from demoflow.errors import ConfigError
from demoflow.viz.reward_maps import episode_transitions, view_reward_maps
from tests.viz.test_rerun_episode import _stats


def test_episode_transitions_match_load_transitions(breakout_one_life):
    from demoflow.data.lerobot_io import load_transitions
    from demoflow.tasks import get_task

    demo = breakout_one_life.demo
    task = get_task("Breakout-v5")
    t = load_transitions(demo.path, task)
    obs, actions, next_obs, env_reward = episode_transitions(demo.path, task, 1)
    rows = t.episode_index == 1
    assert rows.any() and not rows.all()
    assert np.array_equal(obs, t.obs[rows]) and np.array_equal(next_obs, t.next_obs[rows])
    assert np.array_equal(actions, t.actions[rows]) and env_reward.shape == (rows.sum(),)


def test_vperl_maps_rrd_has_frames_maps_value_maps_and_rewards(breakout_one_life):
    tmp, demo, models = breakout_one_life.tmp, breakout_one_life.demo, breakout_one_life.models
    saved = view_reward_maps(demo.path, models["vperl"].path, episode=1, save=tmp / "out" / "vperl.rrd")
    assert saved == tmp / "out" / "vperl.rrd" and saved.stat().st_size > 0
    stats = _stats(saved)
    for entity in ("/reward_map/map", "/reward_map/max", "/reward_map/mean", "/value_map/map",
                   "/reward/learned", "/reward/env", "/frame", "/next_frame", "/info"):
        assert entity in stats, entity
    assert f"{demo.path.name}-ep1-{models['vperl'].path.name}" in stats  # recording id: dataset, episode, model


def test_giril_maps_rrd_has_the_error_map_and_no_value_map(breakout_one_life):
    tmp, demo, models = breakout_one_life.tmp, breakout_one_life.demo, breakout_one_life.models
    stats = _stats(view_reward_maps(demo.path, models["giril"].path, save=tmp / "giril.rrd"))
    assert "/reward_map/map" in stats and "/reward/learned" in stats
    assert "/value_map" not in stats


def test_errors_bad_episode_no_map_learner_and_no_display(breakout_one_life, monkeypatch):
    tmp, demo, models = breakout_one_life.tmp, breakout_one_life.demo, breakout_one_life.models
    with pytest.raises(ConfigError, match="choose 0..1"):
        view_reward_maps(demo.path, models["vperl"].path, episode=5, save=tmp / "bad.rrd")
    with pytest.raises(ConfigError, match="no reward map"):
        view_reward_maps(demo.path, models["gail"].path, save=tmp / "gail.rrd")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ConfigError, match="--save"):
        view_reward_maps(demo.path, models["vperl"].path)
