"""Shared fixtures: every test gets its own store and dataset root."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture
def store_dirs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[Path, Path]:
    """(home, datasets_root) under tmp_path, also exported for the CLI."""
    home, datasets = tmp_path / "home", tmp_path / "datasets"
    monkeypatch.setenv("DEMOFLOW_HOME", str(home))
    monkeypatch.setenv("DEMOFLOW_DATASETS", str(datasets))
    return home, datasets


@pytest.fixture
def store(store_dirs: tuple[Path, Path]):
    from demoflow.store import Store

    home, datasets = store_dirs
    return Store(home, datasets)


pytest_plugins = ["tests.atari_fixtures"]
