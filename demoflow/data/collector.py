"""Roll an expert out into :class:`Episode` objects and stream them into a LeRobot writer.

The expert acts on the LEARNER env's observation (``task.make(learning=True)``); what is stored
is the record-level observation the env puts in ``info["record_obs"]``, so a dataset holds RGB
84×84 Atari frames (or state vectors) and learners rebuild their inputs at load time.

Every source of randomness is seeded per episode: episode k resets the env with ``seed + k``,
draws its action noise from ``default_rng(seed + k)`` and reseeds torch (a stochastic SB3
expert) with ``seed + k``, so a resumed collect writes the same episodes as an uninterrupted one.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from demoflow.data.episode import Episode
from demoflow.data.layout import ACTION, DONE, LIVES, RENDER, REWARD, SUCCESS
from demoflow.errors import ConfigError

Mode = Literal["deterministic", "stochastic", "noise"]
RECORD_OBS = "record_obs"


@dataclass(frozen=True)
class RolloutSpec:
    """How each episode is rolled out.

    Attributes:
        mode: "deterministic" (the expert's mode action), "stochastic" (a sample from its
            distribution) or "noise" (deterministic plus the noise below: suboptimal demos).
        epsilon: with mode "noise", probability of replacing the action by a uniform random one.
        noise_std: with mode "noise" and a continuous action space, std of Gaussian noise added
            to the action, as a fraction of half the action range; the result is clipped.
        max_steps: cut an episode after this many steps (marked truncated); None: the env's limit.
        render: also store ``env.render()`` frames (``observation.images.render``, for videos).
    """

    mode: Mode = "deterministic"
    epsilon: float = 0.0
    noise_std: float = 0.0
    max_steps: int | None = None
    render: bool = False

    def check(self, discrete: bool) -> None:
        if self.mode != "noise" and (self.epsilon > 0 or self.noise_std > 0):
            raise ConfigError(
                f"epsilon/noise_std only apply to mode 'noise' (mode is {self.mode!r})",
                "collect",
                "set mode: noise, or drop epsilon and noise_std",
            )
        if self.noise_std > 0 and discrete:
            raise ConfigError("noise_std needs a continuous action space", "collect", "use epsilon for discrete actions")


def collect_features(task: Any, render_shape: tuple[int, ...] | None = None) -> dict[str, dict[str, Any]]:
    """The LeRobot features collect writes for ``task``.

    The task's observation and action (``task.features()``), then ``next.reward`` (float32, the
    true reward), ``next.done`` (bool), ``next.success`` (bool, when the task defines success),
    ``lives`` (int64, Atari) and ``observation.images.render`` (video, when rendering).
    """
    features = {k: dict(v) for k, v in task.features().items()}
    features[REWARD] = {"dtype": "float32", "shape": (1,), "names": None}
    features[DONE] = {"dtype": "bool", "shape": (1,), "names": None}
    if task.success_key:
        features[SUCCESS] = {"dtype": "bool", "shape": (1,), "names": None}
    if task.has_lives:
        features[LIVES] = {"dtype": "int64", "shape": (1,), "names": None}
    if render_shape is not None:
        features[RENDER] = {"dtype": "video", "shape": tuple(render_shape), "names": ["height", "width", "channels"]}
    return features


class Actor:
    """The expert plus the collect-level noise, for one episode at a time."""

    def __init__(self, task: Any, expert: Any, spec: RolloutSpec) -> None:
        self.expert, self.spec, self.discrete = expert, spec, task.discrete
        space = task.action_space
        if self.discrete:
            self.n = int(space.n)
        else:
            self.low = np.asarray(space.low, dtype=np.float32)
            self.high = np.asarray(space.high, dtype=np.float32)
            finite = np.isfinite(self.low) & np.isfinite(self.high)
            self.half_range = np.where(finite, (self.high - self.low) / 2, 1.0).astype(np.float32)
            self.shape = space.shape
        self.rng = np.random.default_rng(0)

    def reseed(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        if "torch" in sys.modules:  # a stochastic SB3 policy samples with torch's global generator
            sys.modules["torch"].manual_seed(seed)
        reseed = getattr(self.expert, "reseed", None)
        if callable(reseed):
            reseed(seed)

    def __call__(self, obs: np.ndarray) -> int | np.ndarray:
        spec = self.spec
        raw = self.expert.act(obs, deterministic=spec.mode != "stochastic")
        if self.discrete:
            action: int | np.ndarray = int(np.asarray(raw).reshape(-1)[0])
            if spec.epsilon > 0 and self.rng.random() < spec.epsilon:
                action = int(self.rng.integers(self.n))
            return action
        action = np.asarray(raw, dtype=np.float32).reshape(self.shape)
        if spec.epsilon > 0 and self.rng.random() < spec.epsilon:
            action = self.rng.uniform(self.low, self.high).astype(np.float32)
        if spec.noise_std > 0:
            action = action + self.rng.normal(0.0, spec.noise_std, self.shape).astype(np.float32) * self.half_range
        return np.clip(action, self.low, self.high).astype(np.float32)


def rollout(env: Any, task: Any, actor: Actor, seed: int, spec: RolloutSpec, index: int = 0) -> Episode:
    """Run one episode of ``actor`` in the learner env ``env`` and return what a dataset stores.

    Args:
        env: ``task.make(learning=True)`` (with ``render_mode="rgb_array"`` when rendering).
        task: the task.
        actor: expert + noise.
        seed: env reset seed (also seeds the noise).
        spec: rollout settings.
        index: episode index to give the result.

    Returns:
        The :class:`Episode`; its terminal observation is the record obs after the last step.
    """
    actor.reseed(seed)
    obs, info = env.reset(seed=seed)
    records, lives, renders = [info[RECORD_OBS]], [info.get("lives", 0)], []
    if spec.render:
        renders.append(np.asarray(env.render(), dtype=np.uint8))
    actions, rewards, dones, successes = [], [], [], []
    terminated = truncated = False
    limit = spec.max_steps if spec.max_steps is not None else sys.maxsize
    while True:
        action = actor(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        actions.append(action)
        rewards.append(float(reward))
        successes.append(bool(info.get(task.success_key, False)) if task.success_key else False)
        records.append(info[RECORD_OBS])
        lives.append(info.get("lives", 0))
        if spec.render:
            renders.append(np.asarray(env.render(), dtype=np.uint8))
        if not (terminated or truncated) and len(actions) >= limit:
            truncated = True
        dones.append(bool(terminated or truncated))
        if terminated or truncated:
            break
    key = task.obs_key
    frames: dict[str, np.ndarray] = {key: np.stack(records[:-1])}
    frames[ACTION] = np.asarray(actions, dtype=np.int64) if task.discrete else np.stack(actions).astype(np.float32)
    frames[REWARD] = np.asarray(rewards, dtype=np.float32)
    frames[DONE] = np.asarray(dones, dtype=bool)
    if task.success_key:
        frames[SUCCESS] = np.asarray(successes, dtype=bool)
    meta: dict[str, Any] = {"seed": int(seed), "terminated": bool(terminated), "truncated": bool(truncated and not terminated)}
    if task.has_lives:
        frames[LIVES] = np.asarray(lives[:-1], dtype=np.int64)
        meta["terminal_lives"] = int(lives[-1])
    if spec.render:
        frames[RENDER] = np.stack(renders[:-1])
    return Episode(frames=frames, terminal={key: np.asarray(records[-1])}, meta=meta, index=index)
