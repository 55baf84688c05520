"""One demonstration episode in storage form: what collect produces and clean/truncate transform.

An :class:`Episode` holds exactly what a dataset stores for it, as numpy arrays in time order,
so the pure transforms in :mod:`demoflow.data.transforms` never touch LeRobot or the disk.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from demoflow.data.layout import DONE, LIVES, REWARD, SUCCESS, is_observation


@dataclass(frozen=True)
class Episode:
    """One episode: per-frame features, the observation after its last action, and its facts.

    Attributes:
        frames: feature key -> (T, *shape) array in the dataset's dtype. Features of LeRobot
            shape (1,) are squeezed to (T,) (a discrete ``action``, ``next.reward``,
            ``next.done``, ``next.success``, ``lives``); ``observation.image`` is (T, 84, 84, 3)
            uint8 RGB, ``observation.state`` (T, d) float32, a continuous ``action`` (T, d).
            Row t pairs the observation at step t with the action taken there and its results
            (``next.reward`` r_t, ``next.done`` after the action).
        terminal: observation key -> (*shape) observation after the last action (s_T), so that
            (s_t, a_t, s_{t+1}) exists for every t < T.
        meta: JSON facts: ``seed`` (env reset seed), ``terminated`` / ``truncated`` (how it
            ended), ``terminal_lives`` (Atari lives after the last step), ``source`` (lineage:
            ``{"dataset", "episode", "start", "stop"}`` of the frames it was cut from).
        index: position in its dataset (episode_index).
    """

    frames: dict[str, np.ndarray]
    terminal: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    index: int = 0

    def __post_init__(self) -> None:
        lengths = {key: len(value) for key, value in self.frames.items()}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"Episode frames have different lengths: {lengths}")

    # ------------------------------------------------------------------ views
    @property
    def length(self) -> int:
        """Number of frames T (= actions taken)."""
        return len(next(iter(self.frames.values()))) if self.frames else 0

    @property
    def ret(self) -> float:
        """Undiscounted return: the sum of ``next.reward`` (the TRUE task reward)."""
        return float(np.sum(self.frames[REWARD], dtype=np.float64)) if REWARD in self.frames else 0.0

    @property
    def success(self) -> bool | None:
        """Whether any step reported success (None when the dataset has no ``next.success``)."""
        return bool(np.any(self.frames[SUCCESS])) if SUCCESS in self.frames else None

    @property
    def observation_keys(self) -> list[str]:
        return [key for key in self.frames if is_observation(key)]

    def next_observation(self, key: str) -> np.ndarray:
        """(T, *shape) s_{t+1} for every t: the following frame, and the terminal one at the end."""
        frames = self.frames[key]
        if key in self.terminal:
            last = self.terminal[key][None]
        else:  # a foreign dataset without terminal observations: treat s_T as absorbing
            last = frames[-1:]
        return np.concatenate([frames[1:], last], axis=0)

    def next_lives(self) -> np.ndarray | None:
        """(T,) lives after each step (the next frame's, and ``terminal_lives`` at the end)."""
        if LIVES not in self.frames:
            return None
        lives = self.frames[LIVES]
        last = self.meta.get("terminal_lives")
        tail = np.array([lives[-1] if last is None else last], dtype=lives.dtype)
        return np.concatenate([lives[1:], tail])

    def digest(self) -> str:
        """SHA-256 over every frame array (keys, dtypes, shapes, bytes): equal digests = duplicates."""
        h = hashlib.sha256()
        for key in sorted(self.frames):
            value = np.ascontiguousarray(self.frames[key])
            h.update(f"{key}|{value.dtype.str}|{value.shape}|".encode())
            h.update(value.tobytes())
        return h.hexdigest()

    # ------------------------------------------------------------------ new episodes
    def cut(self, stop: int, *, reason: str) -> "Episode":
        """The first ``stop`` frames as a new episode that ends (``next.done``) at its last frame.

        The terminal observation becomes the frame that followed the cut (or the original
        terminal one when nothing is cut); ``meta["source"]`` records the frame range.

        Args:
            stop: number of frames to keep, 1 <= stop <= T.
            reason: why it ends there ("one-life", "horizon"); stored as ``meta["cut"]``.
        """
        if not 1 <= stop <= self.length:
            raise ValueError(f"cannot cut an episode of {self.length} frames at {stop}")
        if stop == self.length:
            return self
        frames = {key: value[:stop].copy() for key, value in self.frames.items()}
        if DONE in frames:
            frames[DONE][-1] = True
        terminal = {key: self.frames[key][stop].copy() for key in self.observation_keys}
        meta = dict(self.meta)
        if LIVES in self.frames:
            meta["terminal_lives"] = int(self.frames[LIVES][stop])
        source = dict(meta.get("source") or {})
        start = int(source.get("start", 0))
        source["stop"] = start + stop
        meta.update(source=source, terminated=reason == "one-life", truncated=reason != "one-life", cut=reason)
        return replace(self, frames=frames, terminal=terminal, meta=meta)

    def light(self) -> "Episode":
        """This episode without its observations and actions (rewards, flags, terminal obs, meta).

        Enough for ``summary()`` and the sidecar files, at a few bytes per frame: what collect
        keeps in memory while the frames themselves go to disk.
        """
        keep = {k: v for k, v in self.frames.items() if not is_observation(k) and v.ndim == 1 and k != "action"}
        return replace(self, frames=keep)

    def with_index(self, index: int) -> "Episode":
        return replace(self, index=index)

    def summary(self) -> dict[str, Any]:
        """The JSON record written to ``episodes.json`` (return and length included)."""
        record = {"episode_index": self.index, "length": self.length, "return": self.ret}
        if self.success is not None:
            record["success"] = self.success
        record.update({k: v for k, v in self.meta.items() if k not in record})
        return record
