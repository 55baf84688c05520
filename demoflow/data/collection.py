"""Collect N expert episodes into a LeRobot dataset root, resumably.

Layout of a root while collect runs (all inside the stage's ``ctx.out``)::

    .journal/episode-000000.safetensors ...   finished episodes (atomic; the resume point)
    .build/                                   the LeRobot root being written (derived)

When every episode is in, ``.build``'s contents move up into the root (which then *is* the
LeRobot root), the sidecars are written and the journal is deleted. A run killed at any point
resumes like this: the journal's complete prefix of episodes is kept, everything derived is
removed, the kept episodes are replayed into a fresh ``.build`` and collection continues at the
next one. A root with no journal but a complete ``episodes.json`` is a finished collect killed
before the runner's commit: it is kept as is.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Literal

import numpy as np

from demoflow.data.collector import Actor, RolloutSpec, collect_features, rollout
from demoflow.data.episode import Episode
from demoflow.data.journal import EpisodeJournal
from demoflow.data.layout import EPISODES_JSON
from demoflow.data.lerobot_io import open_dataset, write_sidecars
from demoflow.data.sinks import EpisodeSink, InlineSink, ProcessSink

JOURNAL_DIR = ".journal"
BUILD_DIR = ".build"
Writer = Literal["auto", "inline", "process"]


@dataclass
class CollectResult:
    """What a collect produced.

    Attributes:
        episodes: the episodes without their frames (:meth:`Episode.light`), in order.
        features: the LeRobot features written.
        resumed_from: episodes found in the journal at start (0: a fresh run).
        seconds: wall-clock time of this run.
        new_frames: frames rolled out by this run (excludes replayed ones).
        rollout_s: time spent stepping the env and the expert.
        complete_before: the root was already a finished dataset (nothing was run).
    """

    episodes: list[Episode]
    features: dict[str, Any]
    resumed_from: int = 0
    seconds: float = 0.0
    new_frames: int = 0
    rollout_s: float = 0.0
    complete_before: bool = False
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def frames(self) -> int:
        return int(sum(e.length for e in self.episodes))

    @property
    def returns(self) -> np.ndarray:
        return np.array([e.ret for e in self.episodes], dtype=np.float64)


def _finished_dataset(root: Path, episodes: int) -> bool:
    if (root / JOURNAL_DIR).exists() or not (root / EPISODES_JSON).is_file():
        return False
    try:
        return len(open_dataset(root).episodes) == episodes
    except Exception:  # noqa: BLE001 - anything unreadable is a partial root to rebuild
        return False


def _clear_derived(root: Path) -> None:
    """Remove everything in ``root`` except the journal (all of it is rebuilt from the journal)."""
    for child in root.iterdir():
        if child.name == JOURNAL_DIR:
            continue
        shutil.rmtree(child) if child.is_dir() else child.unlink()


def _render_shape(env: Any) -> tuple[int, int, int]:
    frame = np.asarray(env.render())
    return tuple(int(d) for d in frame.shape)  # type: ignore[return-value]


def collect_dataset(
    root: Path,
    task: Any,
    expert: Any,
    *,
    episodes: int,
    seed: int,
    spec: RolloutSpec,
    repo_id: str,
    task_text: str,
    dataset_meta: dict[str, Any],
    on_episode: Callable[[Episode, "CollectResult"], None] | None = None,
    writer: Writer = "auto",
    image_writer_threads: int = 0,
    make_env_kwargs: dict[str, Any] | None = None,
) -> CollectResult:
    """Roll ``expert`` out for ``episodes`` episodes (env seeds ``seed .. seed+episodes-1``) into ``root``.

    Args:
        root: the dataset root (``ctx.out``); may hold a killed run's partial output.
        task: the task.
        expert: an ExpertPolicy acting on learner observations.
        episodes: how many episodes the dataset holds.
        seed: env seed of episode 0.
        spec: rollout settings (mode, noise, max_steps, render).
        repo_id: LeRobot repo id.
        task_text: LeRobot's per-frame "task" string.
        dataset_meta: provenance for ``dataset.json``.
        on_episode: called after each newly collected episode (progress bars).
        writer: "inline", "process" (forked writer), or "auto" (process for image datasets).
        image_writer_threads: LeRobot's async PNG writer threads.
        make_env_kwargs: extra ``task.make`` arguments (render size).

    Returns:
        :class:`CollectResult`.
    """
    # LeRobot (torchvision -> torch._dynamo -> triton) must be imported before any MuJoCo EGL
    # context exists: importing triton after one segfaults (gymnasium 1.4, MUJOCO_GL=egl).
    import lerobot.datasets.lerobot_dataset  # noqa: F401

    started = time.perf_counter()
    root = Path(root)
    spec.check(task.discrete)
    if _finished_dataset(root, episodes):
        handle = open_dataset(root)
        light = _light_from_records(handle.episodes)
        return CollectResult(light, handle.features, resumed_from=episodes, complete_before=True)
    if root.exists() and not (root / JOURNAL_DIR).is_dir():
        shutil.rmtree(root)  # output of an older layout or a crash before the first episode
    journal = EpisodeJournal(root / JOURNAL_DIR)
    done = min(journal.finished(), episodes)
    journal.discard_after(done)
    _clear_derived(root)

    env_kwargs = {**(make_env_kwargs or {}), **({"render_mode": "rgb_array"} if spec.render else {})}
    render_shape = None
    if spec.render:  # probed and closed again: the writer is forked before any env exists
        probe = task.make(learning=True, **env_kwargs)
        probe.reset(seed=seed)
        render_shape = _render_shape(probe)
        probe.close()
    features = collect_features(task, render_shape)
    mode = writer if writer != "auto" else ("process" if task.modality == "image" or spec.render else "inline")
    build = root / BUILD_DIR
    sink: EpisodeSink
    if mode == "process":  # forked before the env exists when possible: nothing to inherit
        sink = ProcessSink(build, repo_id, task.fps, features, task_text, journal, image_writer_threads)
    else:
        sink = InlineSink(build, repo_id, task.fps, features, task_text, image_writer_threads)
    result = CollectResult([], features, resumed_from=done)
    env = None
    try:
        for k in range(done):  # replay the journal into the fresh root (the child reads it itself)
            ep = journal.load(k, light=mode == "process")
            sink.put(ep)
            result.episodes.append(ep.light())
        env = task.make(learning=True, **env_kwargs)
        actor = Actor(task, expert, spec)
        for k in range(done, episodes):
            t0 = time.perf_counter()
            ep = rollout(env, task, actor, seed + k, spec, index=k)
            result.rollout_s += time.perf_counter() - t0
            t1 = time.perf_counter()
            journal.save(ep)
            sink.put(ep)
            result.extra["journal_s"] = result.extra.get("journal_s", 0.0) + time.perf_counter() - t1
            result.episodes.append(ep.light())
            result.new_frames += ep.length
            if on_episode is not None:
                on_episode(ep, result)
        t2 = time.perf_counter()
        sink.close()
        result.extra["close_wait_s"] = time.perf_counter() - t2
    except BaseException:
        sink.abort()
        raise
    finally:
        if env is not None:
            env.close()
    write_sidecars(build, result.episodes, {**dataset_meta, "repo_id": repo_id}, features)
    for child in list(build.iterdir()):
        shutil.move(str(child), str(root / child.name))
    build.rmdir()
    shutil.rmtree(root / JOURNAL_DIR)
    result.seconds = time.perf_counter() - started
    result.extra["writer"] = mode
    return result


def _light_from_records(records: list[dict[str, Any]]) -> list[Episode]:
    """Stand-in episodes (length, return, success, meta) from ``episodes.json`` records."""
    out = []
    for r in records:
        length = int(r["length"])
        rewards = np.zeros(length, dtype=np.float64)
        if length:
            rewards[0] = float(r.get("return", 0.0))
        frames = {"next.reward": rewards}
        if r.get("success") is not None:
            frames["next.success"] = np.array([bool(r["success"])] * length)
        meta = {k: v for k, v in r.items() if k not in ("episode_index", "length", "return", "success")}
        out.append(Episode(frames=frames, meta=meta, index=int(r["episode_index"])))
    return out


__all__ = ["CollectResult", "RolloutSpec", "collect_dataset"]
