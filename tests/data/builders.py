"""Hand-made episodes and tiny datasets for the data-plane tests (no env, no expert)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from demoflow.data.episode import Episode

STATE_FEATURES = {
    "observation.state": {"dtype": "float32", "shape": (4,), "names": ["x", "v", "theta", "omega"]},
    "action": {"dtype": "int64", "shape": (1,), "names": ["action"]},
    "next.reward": {"dtype": "float32", "shape": (1,), "names": None},
    "next.done": {"dtype": "bool", "shape": (1,), "names": None},
}
IMAGE_FEATURES = {
    "observation.image": {"dtype": "image", "shape": (84, 84, 3), "names": ["height", "width", "channels"]},
    "action": {"dtype": "int64", "shape": (1,), "names": ["action"]},
    "next.reward": {"dtype": "float32", "shape": (1,), "names": None},
    "next.done": {"dtype": "bool", "shape": (1,), "names": None},
    "lives": {"dtype": "int64", "shape": (1,), "names": None},
}


def state_episode(length: int, seed: int = 0, reward: float = 1.0, index: int = 0) -> Episode:
    """A CartPole-shaped episode: 4 floats, discrete actions in {0, 1}, reward ``reward`` per step."""
    rng = np.random.default_rng(seed)
    done = np.zeros(length, dtype=bool)
    done[-1] = True
    frames = {
        "observation.state": rng.standard_normal((length, 4)).astype(np.float32),
        "action": rng.integers(0, 2, length).astype(np.int64),
        "next.reward": np.full(length, reward, dtype=np.float32),
        "next.done": done,
    }
    terminal = {"observation.state": rng.standard_normal(4).astype(np.float32)}
    return Episode(frames, terminal, {"seed": seed, "terminated": True, "truncated": False}, index=index)


def image_episode(lives: list[int], seed: int = 0, index: int = 0, terminal_lives: int | None = None) -> Episode:
    """An Atari-shaped episode whose frame t is filled with value t (mod 256) and carries ``lives[t]``."""
    length = len(lives)
    rng = np.random.default_rng(seed)
    images = (np.arange(length, dtype=np.uint16)[:, None, None, None] % 250 + 1).astype(np.uint8) * np.ones((1, 84, 84, 3), np.uint8)
    done = np.zeros(length, dtype=bool)
    done[-1] = True
    frames = {
        "observation.image": images,
        "action": rng.integers(0, 4, length).astype(np.int64),
        "next.reward": rng.integers(0, 2, length).astype(np.float32),
        "next.done": done,
        "lives": np.asarray(lives, dtype=np.int64),
    }
    terminal = {"observation.image": np.full((84, 84, 3), 255, np.uint8)}
    meta = {"seed": seed, "terminated": True, "truncated": False,
            "terminal_lives": lives[-1] - 1 if terminal_lives is None else terminal_lives}
    return Episode(frames, terminal, meta, index=index)


def write_state_dataset(root: Path, episodes: list[Episode], meta: dict | None = None) -> Path:
    from demoflow.data.lerobot_io import write_dataset

    write_dataset(root, episodes, repo_id=f"demoflow/{root.name}", fps=50, features=STATE_FEATURES, task_text="CartPole-v1",
                  dataset_meta=meta or {"task": {"name": "CartPole-v1"}})
    return root
