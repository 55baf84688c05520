"""Scripted experts: hand-written controllers registered per task.

They let tests and quick pipelines collect demonstrations without training, and give the custom
tasks of later issues (UAV landing, warehouse) their pilots. A factory takes the task and returns
an :class:`~demoflow.experts.base.ExpertPolicy`; register one with :func:`register_scripted`.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Callable

import numpy as np

from demoflow.errors import ConfigError
from demoflow.experts.base import ExpertPolicy
from demoflow.registry import Registry


@dataclass(frozen=True)
class ScriptedFactory:
    """A registered scripted expert.

    Attributes:
        name: registry name.
        build: ``build(task) -> ExpertPolicy``.
        tasks: task names it can drive (empty: every task).
        description: one line for ``--help`` and cards.
    """

    name: str
    build: Callable[..., ExpertPolicy]
    tasks: tuple[str, ...] = ()
    description: str = ""

    def __call__(self, task) -> ExpertPolicy:
        if self.tasks and task.name not in self.tasks:
            raise ConfigError(
                f"scripted expert {self.name!r} does not drive task {task.name!r}",
                "scripted experts",
                f"it drives: {', '.join(self.tasks)}; for {task.name} choose one of: "
                + ", ".join(scripted_for(task.name)),
            )
        return self.build(task)


SCRIPTED_EXPERTS: Registry[ScriptedFactory] = Registry("scripted expert")


def register_scripted(name: str, tasks: tuple[str, ...] = (), description: str = ""):
    """Decorator: ``@register_scripted("cartpole-lqr", tasks=("CartPole-v1",))`` on a factory."""

    def decorate(build: Callable[..., ExpertPolicy]) -> Callable[..., ExpertPolicy]:
        SCRIPTED_EXPERTS.add(name, ScriptedFactory(name, build, tuple(tasks), description))
        return build

    return decorate


def scripted_for(task_name: str) -> list[str]:
    """Names of the scripted experts that can drive ``task_name`` (task-specific ones first)."""
    own = [n for n in SCRIPTED_EXPERTS.names() if task_name in SCRIPTED_EXPERTS.get(n).tasks]
    generic = [n for n in SCRIPTED_EXPERTS.names() if not SCRIPTED_EXPERTS.get(n).tasks]
    return own + generic


def _lqr_gain(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Continuous-time LQR gain K (u = -K x) from the algebraic Riccati equation."""
    from scipy.linalg import solve_continuous_are

    p = solve_continuous_are(a, b, q, r)
    return np.linalg.solve(r, b.T @ p)


class CartPoleLQR:
    """Bang-bang LQR balance controller for CartPole-v1 (500/500 on all 100 evaluation seeds).

    The cart-pole of gymnasium (g 9.8, cart 1.0 kg, pole 0.1 kg, half-length 0.5 m) is linearised
    about upright; LQR with Q = diag(1, 1, 10, 1), R = 1 gives u = -K s, and the env's ±10 N push
    is chosen by the sign of u. ``epsilon`` > 0 takes a uniformly random action that often,
    a knob for the *suboptimal* experts of seed 001 (402 ± 134 in its Table 3.4).

    Args:
        epsilon: probability of a random action per step.
        seed: seed of the exploration noise.
    """

    obs_rms = None

    def __init__(self, epsilon: float = 0.0, seed: int = 0) -> None:
        g, cart, pole, half = 9.8, 1.0, 0.1, 0.5
        total = cart + pole
        den = half * (4.0 / 3.0 - pole / total)
        a = np.zeros((4, 4))
        b = np.zeros((4, 1))
        a[0, 1] = a[2, 3] = 1.0
        a[3, 2], b[3, 0] = g / den, -1.0 / (total * den)
        a[1, 2], b[1, 0] = -pole * half * a[3, 2] / total, 1.0 / total - pole * half * b[3, 0] / total
        self.gain = _lqr_gain(a, b, np.diag([1.0, 1.0, 10.0, 1.0]), np.eye(1))[0]
        self.epsilon = float(epsilon)
        self._rng = np.random.default_rng(seed)

    def reseed(self, seed: int) -> None:
        """Restart the action-noise stream (collect calls this per episode, so a resumed run matches)."""
        self._rng = np.random.default_rng(seed)

    def act(self, obs: np.ndarray, deterministic: bool = True) -> int:
        if self.epsilon > 0 and self._rng.random() < self.epsilon:
            return int(self._rng.integers(2))
        return int(-(self.gain @ np.asarray(obs, dtype=np.float64)) > 0)


class PendulumEnergyLQR:
    """Energy-based swing-up + LQR hold for Pendulum-v1 (≈ −137 mean over 100 evaluation seeds).

    Pendulum-v1 (m = l = 1, g = 10, θ = 0 upright) obeys θ̈ = 15 sin θ + 3u. Its energy
    E = θ̇²/6 + 5 cos θ changes as dE/dt = θ̇ u, so pumping u = ±2 along θ̇ drives E to the upright
    value E* = 5 (Åström & Furuta 2000). Once cos θ > 0.9 an LQR on the linearised dynamics, with
    the reward's own weights Q = diag(1, 0.1), R = 0.001, holds it up; the torque is clipped to ±2.
    """

    obs_rms = None
    upright_energy = 5.0
    capture_cos = 0.9

    def __init__(self) -> None:
        a = np.array([[0.0, 1.0], [15.0, 0.0]])
        b = np.array([[0.0], [3.0]])
        self.gain = _lqr_gain(a, b, np.diag([1.0, 0.1]), np.array([[0.001]]))[0]

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        cos, sin, speed = (float(v) for v in obs)
        angle = np.arctan2(sin, cos)
        if cos > self.capture_cos:
            torque = -(self.gain[0] * angle + self.gain[1] * speed)
        else:
            energy = speed**2 / 6.0 + 5.0 * cos
            direction = np.sign(speed) if abs(speed) > 1e-6 else 1.0
            torque = 2.0 * direction * (1.0 if energy < self.upright_energy else -1.0)
        return np.clip(np.array([torque], dtype=np.float32), -2.0, 2.0)


class RandomPolicy:
    """Uniformly random actions from the task's action space (the "random" reference row)."""

    obs_rms = None

    def __init__(self, task, seed: int = 0) -> None:
        self.space = copy.deepcopy(task.action_space)  # the task's space is shared: seed a copy
        self.space.seed(seed)
        self.discrete = task.discrete

    def reseed(self, seed: int) -> None:
        """Restart the sampling stream (collect calls this per episode, so a resumed run matches)."""
        self.space.seed(seed)

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray | int:
        action = self.space.sample()
        return int(action) if self.discrete else np.asarray(action, dtype=np.float32)


@register_scripted("cartpole-lqr", tasks=("CartPole-v1",), description="LQR balance controller, scores 500")
def _cartpole_lqr(task) -> ExpertPolicy:
    return CartPoleLQR()


@register_scripted(
    "cartpole-lqr-noisy",
    tasks=("CartPole-v1",),
    description="LQR with 37% random actions: ≈ 409 ± 146, 65/100 successes, like seed 001's "
    "suboptimal expert (402 ± 134, 63/100, Table 3.4)",
)
def _cartpole_lqr_noisy(task) -> ExpertPolicy:
    return CartPoleLQR(epsilon=0.37)


@register_scripted("pendulum-energy", tasks=("Pendulum-v1",), description="energy swing-up + LQR hold, ≈ −137")
def _pendulum_energy(task) -> ExpertPolicy:
    return PendulumEnergyLQR()


@register_scripted("random", description="uniformly random actions (any task)")
def _random(task) -> ExpertPolicy:
    return RandomPolicy(task)
