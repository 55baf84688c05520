"""On-disk names of a demoflow dataset: LeRobot v3.0 plus a small ``meta/demoflow/`` sidecar.

A dataset artefact directory is a LeRobot root (``LeRobotDataset(repo_id, root=...)`` loads it)::

    meta/info.json, meta/stats.json, meta/tasks.parquet, meta/episodes/...   LeRobot's own
    data/chunk-000/file-000.parquet                                          frames (images embedded)
    videos/observation.images.render/chunk-000/file-000.mp4                  optional renders
    meta/demoflow/dataset.json        provenance: task, expert, stage lineage, dropped episodes
    meta/demoflow/episodes.json       one record per episode (seed, return, length, how it ended)
    meta/demoflow/terminal.safetensors  the observation after each episode's last action
    README.md                         the dataset card
    manifest.json, stage.log          demoflow's artefact manifest (written by the runner)

Why a sidecar: a LeRobot frame is (observation_t, action_t, next.*), so the observation that
follows the last action of an episode has no row of its own. A learner's (s_t, a_t, s_{t+1})
needs it at the end of every episode (the terminal frame of a one-life demo is the very frame
where the life was lost), so demoflow stores one terminal observation per episode, per
observation key, in ``terminal.safetensors`` (row k = episode k). Episode-level facts LeRobot
has no column for (seed, terminated vs. truncated, lives after the last step, which source
episode and frame range a truncated episode came from) go to ``episodes.json``.
"""

from __future__ import annotations

import os
import re

os.environ.setdefault("HF_HUB_OFFLINE", "1")  # datasets are local: LeRobot must never reach a hub

SIDECAR_DIR = "meta/demoflow"
DATASET_JSON = f"{SIDECAR_DIR}/dataset.json"
EPISODES_JSON = f"{SIDECAR_DIR}/episodes.json"
TERMINAL_PATH = f"{SIDECAR_DIR}/terminal.safetensors"
CARD_NAME = "README.md"
INFO_JSON = "meta/info.json"
SIDECAR_SCHEMA = 1

# Per-frame feature keys collect adds beside the task's observation and action.
STATE = "observation.state"
IMAGE = "observation.image"
RENDER = "observation.images.render"
ACTION = "action"
REWARD = "next.reward"
DONE = "next.done"
SUCCESS = "next.success"
LIVES = "lives"

# LeRobot's own bookkeeping columns (never part of an Episode's frames).
LEROBOT_COLUMNS = ("timestamp", "frame_index", "episode_index", "index", "task_index")


def repo_id_for(label: str, artefact_id: str) -> str:
    """The LeRobot repo id of a dataset artefact: ``demoflow/<label>-<id>``."""
    name = f"{label}-{artefact_id}" if label else artefact_id
    return f"demoflow/{name}"


def task_label(task_name: str, verb: str) -> str:
    """Dataset directory label, e.g. ``cartpole-v1-collect`` or ``breakout-v5-one-life``."""
    slug = re.sub(r"[^a-z0-9]+", "-", task_name.lower()).strip("-")
    return f"{slug}-{verb}"


def is_observation(key: str) -> bool:
    """Whether a feature key is an observation (``observation.*``) rather than action/reward."""
    return key.startswith("observation.")
