"""The task registry: what an environment is, what its demonstrations hold, how it is scored."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Literal

import gymnasium as gym

from demoflow.registry import Registry

Modality = Literal["state", "image"]


@dataclass(frozen=True)
class EvalProtocol:
    """How a policy is scored on the TRUE reward.

    Attributes:
        episodes: evaluation episodes (seed 002 uses 200, seed 001 100).
        horizon: maximum steps per episode (None: the env's own time limit).
        success_threshold: an episode whose return reaches this counts as a success (None: no rule).
        seed: first evaluation seed; episode k uses ``seed + k``.
    """

    episodes: int = 200
    horizon: int | None = None
    success_threshold: float | None = None
    seed: int = 10_000


@dataclass(frozen=True)
class ReferenceScores:
    """Scores known from the studies, for side-by-side tables (None where a study gives none)."""

    random: float | None = None
    demo: float | None = None
    expert: float | None = None
    source: str = ""


@dataclass(frozen=True)
class Task:
    """One registered task.

    Attributes:
        name: registry name (the gymnasium id, e.g. ``CartPole-v1``).
        env_id: gymnasium id passed to ``gym.make``.
        family: "classic", "mujoco", "atari" or "custom".
        modality: "state" (a vector ``observation.state``) or "image" (Atari frames).
        make_kwargs: extra ``gym.make`` arguments.
        wrap: applied to the raw env for *learning* (e.g. Atari preprocessing + frame stack); collect
            records the raw observations and rebuilds the learner's input at load time.
        eval: the evaluation protocol.
        reference: reference scores from the studies.
        card: Markdown paragraph describing the task for dataset cards.
        has_lives: whether ``info["lives"]`` exists (Atari): enables one-life truncation.
        success_key: info key that marks success, when the task defines one.
    """

    name: str
    env_id: str
    family: str
    modality: Modality = "state"
    make_kwargs: dict[str, Any] = field(default_factory=dict)
    wrap: Callable[[gym.Env], gym.Env] | None = None
    eval: EvalProtocol = EvalProtocol()
    reference: ReferenceScores = ReferenceScores()
    card: str = ""
    has_lives: bool = False
    success_key: str | None = None

    def make(self, render_mode: str | None = None, learning: bool = False, **overrides: Any) -> gym.Env:
        """Create the env; ``learning=True`` applies the learner's wrappers."""
        kwargs = {**self.make_kwargs, **overrides}
        if render_mode is not None:
            kwargs["render_mode"] = render_mode
        env = gym.make(self.env_id, **kwargs)
        return self.wrap(env) if (learning and self.wrap is not None) else env


TASKS: Registry[Task] = Registry("task")


def get_task(name: str) -> Task:
    """Look a task up by name; an unknown name lists the known ones."""
    from demoflow import tasks as _families  # noqa: F401  (importing registers every family)

    return TASKS.get(name, "task registry")
