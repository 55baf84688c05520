"""A crash-safe journal of finished episodes: what makes collect resumable.

LeRobot 0.4.4 keeps its parquet writers open across episodes and writes their footers only in
``finalize()``, so a dataset root whose writer process was SIGKILLed cannot be read back (and
``LeRobotDataset.create`` refuses an existing root). Collect therefore writes each *finished*
episode to this journal first, as one safetensors file renamed into place atomically: a killed
run leaves only whole episodes behind, never half of one. A resumed run replays the journal into a
fresh LeRobot root and carries on at the next episode; the journal is deleted once the dataset is
complete.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
from safetensors import safe_open
from safetensors.numpy import save_file

from demoflow.data.episode import Episode
from demoflow.data.layout import ACTION, is_observation

_NAME = re.compile(r"^episode-(\d{6})\.safetensors$")
_FRAMES, _TERMINAL = "frames/", "terminal/"


def _heavy(key: str) -> bool:
    return is_observation(key) or key == ACTION


class EpisodeJournal:
    """Episodes ``0, 1, 2, ...`` as ``episode-000000.safetensors`` files in one directory.

    Args:
        directory: where the files live (created if missing).
    """

    def __init__(self, directory: Path) -> None:
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)

    def path(self, index: int) -> Path:
        return self.directory / f"episode-{index:06d}.safetensors"

    def save(self, episode: Episode) -> Path:
        """Write ``episode`` (at ``episode.index``) atomically: a reader sees all of it or nothing."""
        tensors = {_FRAMES + k: np.ascontiguousarray(v) for k, v in episode.frames.items()}
        tensors.update({_TERMINAL + k: np.ascontiguousarray(v) for k, v in episode.terminal.items()})
        final = self.path(episode.index)
        tmp = final.with_name(final.name + ".part")
        save_file(tensors, str(tmp), metadata={"meta": json.dumps(episode.meta), "index": str(episode.index)})
        with open(tmp, "rb") as handle:  # the bytes reach the disk before the name does
            os.fsync(handle.fileno())
        os.replace(tmp, final)
        return final

    def load(self, index: int, light: bool = False) -> Episode:
        """Episode ``index``; ``light=True`` skips observations and actions (see ``Episode.light``)."""
        path = self.path(index)
        with safe_open(str(path), framework="numpy") as handle:
            header = handle.metadata() or {}
            names = list(handle.keys())
            if light:
                names = [n for n in names if n.startswith(_TERMINAL) or not _heavy(n[len(_FRAMES) :])]
            tensors = {n: handle.get_tensor(n) for n in names}
        frames = {k[len(_FRAMES) :]: v for k, v in tensors.items() if k.startswith(_FRAMES)}
        terminal = {k[len(_TERMINAL) :]: v for k, v in tensors.items() if k.startswith(_TERMINAL)}
        return Episode(frames=frames, terminal=terminal, meta=json.loads(header.get("meta", "{}")), index=index)

    def finished(self) -> int:
        """How many episodes ``0 .. n-1`` are complete (a gap ends the count; ``.part`` files never count)."""
        present = {int(m.group(1)) for p in self.directory.iterdir() if (m := _NAME.match(p.name))}
        n = 0
        while n in present:
            n += 1
        return n

    def discard_after(self, n: int) -> None:
        """Remove partial writes and any episode file at or beyond ``n`` (after a gap)."""
        for p in self.directory.iterdir():
            m = _NAME.match(p.name)
            if p.name.endswith(".part") or (m and int(m.group(1)) >= n):
                p.unlink()
