"""Rerun views of an episode: an .rrd file that `rerun rrd stats` reads back, and its errors."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from demoflow.data.lerobot_io import write_dataset
from demoflow.errors import ConfigError
from demoflow.viz.rerun_episode import log_reward_maps, view_episode
from tests.data.builders import IMAGE_FEATURES, image_episode, state_episode, write_state_dataset


def _rerun() -> str:
    cli = Path(sys.executable).parent / "rerun"
    return str(cli) if cli.exists() else (shutil.which("rerun") or pytest.skip("rerun CLI not installed"))


def _stats(path: Path) -> str:
    out = subprocess.run([_rerun(), "rrd", "stats", str(path)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout + out.stderr


def test_view_image_episode_saves_rrd_with_frames_and_series(tmp_path):
    root = tmp_path / "breakout-v5-collect-0123"
    eps = [image_episode([2, 2, 1], seed=0, index=0), image_episode([3, 3, 3, 2], seed=1, index=1)]
    write_dataset(root, eps, repo_id="demoflow/breakout-v5-collect-0123", fps=15, features=IMAGE_FEATURES, task_text="t",
                  dataset_meta={"task": {"name": "Breakout-v5"}})
    saved = view_episode(root, episode=1, save=tmp_path / "out" / "ep1.rrd")
    assert saved == tmp_path / "out" / "ep1.rrd" and saved.stat().st_size > 0
    stats = _stats(saved)
    for entity in ("/frame", "/action/action", "/reward/reward", "/reward/return", "/done/done", "/lives/lives", "/info"):
        assert entity in stats, entity
    assert "breakout-v5-collect-0123-ep1" in stats  # the recording id names dataset and episode
    assert "num_rows" in stats


def test_view_state_episode_and_bad_episode(tmp_path):
    root = write_state_dataset(tmp_path / "cartpole", [state_episode(6, index=0)])
    stats = _stats(view_episode(root, 0, save=tmp_path / "s.rrd"))
    for name in ("x", "v", "theta", "omega"):
        assert f"/state/{name}" in stats
    assert "/frame" not in stats
    with pytest.raises(ConfigError, match="choose 0..0"):
        view_episode(root, 3, save=tmp_path / "bad.rrd")


def test_view_without_display_needs_save(tmp_path, monkeypatch):
    root = write_state_dataset(tmp_path / "cartpole", [state_episode(3, index=0)])
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ConfigError, match="--save"):
        view_episode(root, 0)


def test_log_reward_maps_into_a_recording(tmp_path):
    import rerun as rr

    rec = rr.RecordingStream("demoflow-test", recording_id="reward-maps")
    path = tmp_path / "maps.rrd"
    rec.save(str(path))
    maps = np.stack([np.outer(np.arange(18), np.ones(18)) * t for t in range(5)]).astype(np.float32)
    log_reward_maps(maps, "vperl", recording=rec)
    rec.flush()
    rec.disconnect()
    stats = _stats(path)
    assert "/vperl/map" in stats and "/vperl/max" in stats and "/vperl/mean" in stats
    with pytest.raises(ConfigError, match=r"\(T, H, W\)"):
        log_reward_maps(np.zeros((3, 3)), recording=rec)
