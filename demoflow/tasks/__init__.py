"""Tasks: the registry and one module per family (classic, mujoco, atari, custom)."""

from demoflow.tasks.base import TASKS, EvalProtocol, ReferenceScores, Task, get_task

__all__ = ["TASKS", "EvalProtocol", "ReferenceScores", "Task", "get_task"]
