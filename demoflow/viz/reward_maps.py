"""Log a learned reward model's maps over one dataset episode to Rerun.

    demoflow view DATASET --reward-model ID [--episode K] [--save FILE.rrd]

For every step t of the episode the recording holds, on the ``step`` timeline that
:func:`demoflow.viz.rerun_episode.view_episode` also uses (so the two recordings line up):

=====================  ==========================================================================
``frame``              the newest frame of the learner's state s_t (grey 84×84 for Atari)
``next_frame``         the newest frame of s_{t+1}
``reward_map/map``     ``learner.reward_map(s_t, s_{t+1}[, a_t])`` as a colour image, one colour
                       scale for the whole episode (vPERL-Small 18×18, vPERL-Large 84×84,
                       GIRIL 84×84: its next-state squared error averaged over the 4 frames)
``reward_map/max``     R_Max and R_Mean of that map (seed 000 §3)
``reward_map/mean``
``value_map/*``        the VI block's final value map V* (vPERL family, VIN), the same way
``reward/learned``     the scalar reward ``learner.reward(s_t, a_t, s_{t+1})`` PPO would see
                       (before the finetune stage's standardisation)
``reward/env``         the task's own reward of the step, when the dataset stores it
``info``               dataset, episode, learner and map shapes
=====================  ==========================================================================

State-vector learners (maps of shape (T, d)) are shown as 1×d images.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from demoflow.errors import ConfigError, DataError
from demoflow.viz.rerun_episode import TIMELINE, _has_display, _series, log_reward_maps, open_recording

#: transitions scored per forward pass: bounds memory (vPERL-Large: ~0.3 GB per 64 rows)
CHUNK = 64


def episode_transitions(dataset_path: Path | str, task: Any, episode: int) -> tuple[Any, Any, Any, Any]:
    """(obs, actions, next_obs, env_reward) of one episode, as the learners saw them in training.

    Same construction as :func:`demoflow.data.lerobot_io.load_transitions` (the episode's record
    observations plus its terminal one through ``task.learning_obs``), but only one episode is
    read, so a long multi-episode Atari dataset is not stacked into memory.

    Returns:
        obs (T, *learning_shape), actions (T,) int64 or (T, d) float32, next_obs like obs,
        env_reward (T,) float64 or None when the dataset stores no reward.
    """
    from demoflow.data.layout import ACTION, REWARD
    from demoflow.data.lerobot_io import load_episodes

    ep = load_episodes(dataset_path, [episode])[0]
    key = task.obs_key
    if key not in ep.frames:
        raise DataError(f"dataset {dataset_path} has no {key!r} feature for task {task.name}", str(dataset_path),
                        f"it has {sorted(ep.frames)}; pass the dataset the reward model was trained on")
    seq = np.concatenate([ep.frames[key], ep.next_observation(key)[-1:]], axis=0)
    starts = np.zeros(len(seq), dtype=bool)
    starts[0] = True
    learning = task.learning_obs(seq, starts)
    action = ep.frames[ACTION]
    action = action.astype(np.int64).reshape(-1) if task.discrete else action.astype(np.float32).reshape(ep.length, -1)
    reward = ep.frames[REWARD].astype(np.float64) if REWARD in ep.frames else None
    return learning[:-1], action, learning[1:], reward


def _in_chunks(fn: Any, *arrays: Any) -> np.ndarray:
    """``fn`` over row chunks of ``arrays`` (None passes through), concatenated as numpy."""
    n = len(arrays[0])
    out = [fn(*(None if a is None else a[i:i + CHUNK] for a in arrays)).cpu().numpy() for i in range(0, n, CHUNK)]
    return np.concatenate(out) if out else np.zeros((0,), dtype=np.float32)


def _as_images(maps: np.ndarray) -> np.ndarray:
    """(T, H, W) maps stay; (T, d) vector maps become (T, 1, d) images."""
    return maps[:, None, :] if maps.ndim == 2 else maps


def reward_maps_blueprint(has_value_map: bool, has_env_reward: bool) -> Any:
    """Frames and maps on the left, reward time series on the right."""
    import rerun.blueprint as rrb

    images = [rrb.Spatial2DView(origin="frame", name="s_t (newest frame)"),
              rrb.Spatial2DView(origin="next_frame", name="s_t+1 (newest frame)"),
              rrb.Spatial2DView(origin="reward_map/map", name="reward map")]
    if has_value_map:
        images.append(rrb.Spatial2DView(origin="value_map/map", name="value map"))
    series = [rrb.TimeSeriesView(origin="reward", name="learned" + (" and env" if has_env_reward else "") + " reward"),
              rrb.TimeSeriesView(origin="reward_map", name="reward map R_Max / R_Mean")]
    if has_value_map:
        series.append(rrb.TimeSeriesView(origin="value_map", name="value map max / mean"))
    left = rrb.Vertical(rrb.Grid(*images), rrb.TextDocumentView(origin="info", name="reward model"), row_shares=[4, 1])
    return rrb.Blueprint(rrb.Horizontal(left, rrb.Vertical(*series), column_shares=[3, 2]), collapse_panels=True)


def view_reward_maps(
    dataset_path: Path | str,
    reward_model_dir: Path | str,
    episode: int = 0,
    save: Path | str | None = None,
) -> Path | None:
    """Log a reward model's reward (and value) maps over one episode to Rerun.

    Args:
        dataset_path: a dataset root (artefact directory) on the reward model's task.
        reward_model_dir: a reward_model artefact directory (``config.json`` + ``model.safetensors``).
        episode: episode index in the dataset.
        save: write the recording to this .rrd file instead of spawning a viewer.

    Returns:
        The .rrd path when saving, else None (a viewer was spawned).

    Raises:
        ConfigError: no display and no ``save``; a bad episode; a learner without a reward map.
        DataError: the dataset does not match the model (task unknown, observation shapes).
    """
    import rerun as rr
    import torch

    from demoflow.data.lerobot_io import open_dataset
    from demoflow.rewards import load_reward_model
    from demoflow.tasks import get_task

    if save is None and not _has_display():
        raise ConfigError("no display to open the Rerun viewer", "demoflow view --reward-model",
                          "pass --save FILE.rrd and open it with `rerun FILE.rrd`")
    handle = open_dataset(dataset_path)
    if not 0 <= episode < handle.total_episodes:
        raise ConfigError(f"episode {episode} is not in {handle.root.name}", "demoflow view --episode",
                          f"choose 0..{handle.total_episodes - 1}")
    if handle.task_name is None:
        raise DataError(f"dataset {handle.root.name} does not record its task", str(handle.root),
                        "view a dataset written by demoflow (meta/demoflow/dataset.json names the task)")
    model_dir = Path(reward_model_dir)
    learner = load_reward_model(model_dir)
    if not learner.has_reward_map:
        raise ConfigError(f"learner {learner.name!r} has no reward map", "demoflow view --reward-model",
                          "pick a vperl-family, giril or vin reward model, or view the dataset alone")
    task = get_task(handle.task_name)
    obs, actions, next_obs, env_reward = episode_transitions(handle.root, task, episode)
    acts = actions if learner.uses_actions else None
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # small batches of one conv layer: one thread is enough, and fair to others
    try:
        reward = _in_chunks(lambda o, a, n: learner.reward(o, a, n), obs, acts, next_obs)
        maps = _as_images(_in_chunks(lambda o, n, a: learner.reward_map(o, n, a), obs, next_obs, acts))
        values = (_as_images(_in_chunks(lambda o, n: learner.value_map(o, n), obs, next_obs))
                  if learner.has_value_map else None)
    finally:
        torch.set_num_threads(threads)

    blueprint = reward_maps_blueprint(values is not None, env_reward is not None)
    rec = open_recording(f"{handle.root.name}-ep{episode}-{model_dir.name}", blueprint, save)
    info = {"dataset": handle.repo_id, "task": task.name, "episode": episode, "length": len(obs),
            "reward_model": str(model_dir), "learner": learner.name, "config": learner.config.model_dump(mode="json"),
            "reward_map_shape": list(maps.shape[1:]), "value_map_shape": None if values is None else list(values.shape[1:]),
            "learned_reward": {"mean": float(reward.mean()), "min": float(reward.min()), "max": float(reward.max())}}
    rec.log("info", rr.TextDocument("```json\n" + json.dumps(info, indent=2, default=str) + "\n```",
                                    media_type="text/markdown"), static=True)
    steps = np.arange(len(obs), dtype=np.int64)
    _series(rec, "reward/learned", steps, reward)
    if env_reward is not None:
        _series(rec, "reward/env", steps, env_reward)
    log_reward_maps(maps, "reward_map", recording=rec)
    if values is not None:
        log_reward_maps(values, "value_map", recording=rec)
    if task.modality == "image":  # the newest frame of each stack: what the map is about
        for t in range(len(obs)):
            rec.set_time(TIMELINE, sequence=t)
            rec.log("frame", rr.Image(np.ascontiguousarray(obs[t, -1])))
            rec.log("next_frame", rr.Image(np.ascontiguousarray(next_obs[t, -1])))
    rec.flush()
    rec.disconnect()
    return save
