"""Tasks: the registry and one module per family (classic, mujoco, atari, custom).

Importing this package registers every family; the heavy simulators (MuJoCo, Box2D, ALE) are
loaded only when an env is made.
"""

from demoflow.tasks import atari, classic, mujoco  # noqa: F401  (registration)
from demoflow.tasks.atari import AtariTask, rgb_to_grey
from demoflow.tasks.base import (
    RECORD_OBS_KEY,
    TASKS,
    EvalProtocol,
    ReferenceScores,
    Task,
    episode_starts_from_index,
    get_task,
)

__all__ = [
    "RECORD_OBS_KEY",
    "TASKS",
    "AtariTask",
    "EvalProtocol",
    "ReferenceScores",
    "Task",
    "episode_starts_from_index",
    "get_task",
    "rgb_to_grey",
]
