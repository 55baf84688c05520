"""Log one dataset episode (and, later, learned reward maps) to Rerun.

    demoflow view DATASET [--episode K] [--save FILE.rrd]

The recording has one timeline, ``step`` (the frame index t), and a blueprint that puts the
frames (``frame``: the stored observation image; ``render``: a rendered video, when the dataset
has one) beside time series of ``state/*``, ``action/*``, ``reward`` (with the running
``return``), ``done`` and, for Atari, ``lives``. Without a display, ``--save`` writes an .rrd
file that ``rerun FILE.rrd`` opens and ``rerun rrd stats FILE.rrd`` summarises.

rerun-sdk 0.41 API: an explicit ``rr.RecordingStream`` (no global state), ``set_time`` with
``sequence=``, ``rr.Image``, ``rr.Scalars`` sent column-wise with ``rr.send_columns``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from demoflow.errors import ConfigError

TIMELINE = "step"


def _series(rec: Any, entity: str, steps: np.ndarray, values: np.ndarray) -> None:
    import rerun as rr

    rr.send_columns(
        entity,
        indexes=[rr.TimeColumn(TIMELINE, sequence=steps)],
        columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=np.float64)),
        recording=rec,
    )


def _names(feature: dict[str, Any], width: int, prefix: str) -> list[str]:
    names = feature.get("names")
    if isinstance(names, dict):  # LeRobot also allows {"axes": [...]}
        names = next(iter(names.values()), None)
    if isinstance(names, list) and len(names) == width:
        return [str(n) for n in names]
    return [f"{prefix}{i}" for i in range(width)]


def episode_blueprint(has_frame: bool, has_render: bool, has_state: bool, has_lives: bool) -> Any:
    """Frames on the left, time series (state, action, reward, done, lives) stacked on the right."""
    import rerun.blueprint as rrb

    series = []
    if has_state:
        series.append(rrb.TimeSeriesView(origin="state", name="state"))
    series += [
        rrb.TimeSeriesView(origin="action", name="action"),
        rrb.TimeSeriesView(origin="reward", name="reward and return"),
        rrb.TimeSeriesView(origin="done", name="done"),
    ]
    if has_lives:
        series.append(rrb.TimeSeriesView(origin="lives", name="lives"))
    images = []
    if has_frame:
        images.append(rrb.Spatial2DView(origin="frame", name="frame"))
    if has_render:
        images.append(rrb.Spatial2DView(origin="render", name="render"))
    right = rrb.Vertical(*series)
    if not images:
        return rrb.Blueprint(rrb.Horizontal(right, rrb.TextDocumentView(origin="info", name="episode")), collapse_panels=True)
    left = rrb.Vertical(*images, rrb.TextDocumentView(origin="info", name="episode"), row_shares=[3] * len(images) + [1])
    return rrb.Blueprint(rrb.Horizontal(left, right, column_shares=[1, 1]), collapse_panels=True)


def _has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def open_recording(recording_id: str, blueprint: Any, save: Path | str | None) -> Any:
    """A Rerun ``RecordingStream`` that writes ``save`` (an .rrd file) or, without it, spawns a viewer."""
    import rerun as rr

    rec = rr.RecordingStream("demoflow", recording_id=recording_id)
    if save is not None:
        save = Path(save)
        save.parent.mkdir(parents=True, exist_ok=True)
        rec.save(str(save), default_blueprint=blueprint)
    else:
        rec.spawn(default_blueprint=blueprint)
    return rec


def view_episode(dataset_path: Path | str, episode: int = 0, save: Path | str | None = None) -> Path | None:
    """Log episode ``episode`` of a dataset to Rerun: a viewer window, or an .rrd file.

    Args:
        dataset_path: a dataset root (artefact directory).
        episode: episode index.
        save: write the recording to this .rrd file instead of spawning a viewer.

    Returns:
        The .rrd path when saving, else None (a viewer was spawned).

    Raises:
        ConfigError: no display and no ``save`` path.
    """
    import rerun as rr

    from demoflow.data.layout import ACTION, DONE, IMAGE, LIVES, RENDER, REWARD, STATE, SUCCESS
    from demoflow.data.lerobot_io import load_episodes, open_dataset

    if save is None and not _has_display():
        raise ConfigError("no display to open the Rerun viewer", "demoflow view", "pass --save FILE.rrd and open it with `rerun FILE.rrd`")
    handle = open_dataset(dataset_path)
    if not 0 <= episode < handle.total_episodes:
        raise ConfigError(
            f"episode {episode} is not in {handle.root.name}", "demoflow view --episode", f"choose 0..{handle.total_episodes - 1}"
        )
    features = handle.features
    ep = load_episodes(handle.root, [episode], decode_video=RENDER in features)[0]
    blueprint = episode_blueprint(IMAGE in ep.frames, RENDER in ep.frames, STATE in ep.frames, LIVES in ep.frames)
    rec = open_recording(f"{handle.root.name}-ep{episode}", blueprint, save)

    steps = np.arange(ep.length, dtype=np.int64)
    info = {"dataset": handle.repo_id, "task": handle.task_name, "episode": episode, "length": ep.length, "return": ep.ret, **ep.meta}
    rec.log("info", rr.TextDocument("```json\n" + json.dumps(info, indent=2, default=str) + "\n```", media_type="text/markdown"), static=True)
    if STATE in ep.frames:
        state = ep.frames[STATE].reshape(ep.length, -1)
        for i, name in enumerate(_names(features[STATE], state.shape[1], "s")):
            _series(rec, f"state/{name}", steps, state[:, i])
    action = ep.frames[ACTION].reshape(ep.length, -1)
    for i, name in enumerate(_names(features[ACTION], action.shape[1], "a")):
        _series(rec, f"action/{name}", steps, action[:, i])
    if REWARD in ep.frames:
        reward = ep.frames[REWARD].astype(np.float64)
        _series(rec, "reward/reward", steps, reward)
        _series(rec, "reward/return", steps, np.cumsum(reward))
    if DONE in ep.frames:
        _series(rec, "done/done", steps, ep.frames[DONE].astype(np.float64))
    if SUCCESS in ep.frames:
        _series(rec, "done/success", steps, ep.frames[SUCCESS].astype(np.float64))
    if LIVES in ep.frames:
        _series(rec, "lives/lives", steps, ep.frames[LIVES].astype(np.float64))
    for key, entity in ((IMAGE, "frame"), (RENDER, "render")):
        if key in ep.frames:
            for t, image in enumerate(ep.frames[key]):
                rec.set_time(TIMELINE, sequence=t)
                rec.log(entity, rr.Image(image))
    rec.flush()
    rec.disconnect()
    return save


def log_reward_maps(
    maps: np.ndarray,
    name: str = "reward_map",
    *,
    recording: Any = None,
    start: int = 0,
    cmap: str = "viridis",
) -> None:
    """Log a sequence of reward (or value) maps on the ``step`` timeline, for reward learners.

    Each map is shown as a colour image (one colour scale for the whole sequence, so steps are
    comparable) under ``<name>/map``, with its maximum and mean as scalars under ``<name>/max``
    and ``<name>/mean`` (vPERL's R_Max and R_Mean, seed 000 §3.3).

    Args:
        maps: (T, H, W) float maps, one per step (e.g. vPERL's 84×84 or 18×18 reward maps).
        name: entity prefix.
        recording: an ``rr.RecordingStream``; default: the current global recording.
        start: step of ``maps[0]``.
        cmap: matplotlib colour map name.
    """
    import rerun as rr
    from matplotlib import colormaps

    maps = np.asarray(maps, dtype=np.float64)
    if maps.ndim != 3:
        raise ConfigError(f"reward maps must be (T, H, W), got shape {maps.shape}", "log_reward_maps", "pass one 2-D map per step")
    low, high = float(np.nanmin(maps)), float(np.nanmax(maps))
    scale = (maps - low) / (high - low) if high > low else np.zeros_like(maps)
    colours = (colormaps[cmap](scale)[..., :3] * 255).astype(np.uint8)
    steps = np.arange(start, start + len(maps), dtype=np.int64)
    for t, image in zip(steps, colours):
        rr.set_time(TIMELINE, sequence=int(t), recording=recording)
        rr.log(f"{name}/map", rr.Image(image), recording=recording)
    flat = maps.reshape(len(maps), -1)
    _series(recording, f"{name}/max", steps, flat.max(axis=1))
    _series(recording, f"{name}/mean", steps, flat.mean(axis=1))
