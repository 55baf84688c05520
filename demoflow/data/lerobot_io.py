"""Write and read demoflow datasets through LeRobot 0.4.4's own API.

Writing goes through ``LeRobotDataset.create / add_frame / save_episode / finalize`` (finalize is
required: it writes the parquet footers). Reading uses pyarrow on the files LeRobot wrote (the
layout of :mod:`demoflow.data.layout`), which is what ``datasets.load_dataset("parquet")`` and
``LeRobotDataset(repo_id, root=...)`` also read, but returns whole episodes as numpy arrays.

LeRobot is imported inside functions: ``demoflow --help`` must not pay its ~5 s import.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Sequence

import numpy as np

from demoflow.data.episode import Episode
from demoflow.data.layout import (
    ACTION,
    DATASET_JSON,
    DONE,
    EPISODES_JSON,
    INFO_JSON,
    LEROBOT_COLUMNS,
    SIDECAR_SCHEMA,
    TERMINAL_PATH,
    is_observation,
)
from demoflow.data.types import Transitions
from demoflow.errors import DataError

os.environ.setdefault("HF_HUB_OFFLINE", "1")

LEROBOT_VERSION = "0.4.4"


# ---------------------------------------------------------------------------- writing
def _embed_images_batched(dataset):  # type: ignore[no-untyped-def]
    """LeRobot's ``embed_images`` with ``batched=True``: the same table, several times faster.

    LeRobot 0.4.4 embeds PNG bytes with ``dataset.map(embed_table_storage, batched=False)``,
    which rebuilds the arrow schema once per frame and costs ~1.6 ms per 84x84 frame, the single
    largest cost of ``save_episode``. ``embed_table_storage`` is a whole-table function, so a
    batched map yields the same parquet table (only the ``datasets`` fingerprint in the schema
    metadata differs; tests/data/test_lerobot_io.py checks it). Applied only on LeRobot 0.4.4,
    only inside demoflow's writer, and undone afterwards.
    """
    from datasets.table import embed_table_storage

    fmt = dataset.format
    dataset = dataset.with_format("arrow")
    dataset = dataset.map(embed_table_storage, batched=True, batch_size=1000)
    return dataset.with_format(**fmt)


@contextmanager
def _quiet_and_fast(batched_embed: bool) -> Iterator[None]:
    """Silence ``datasets`` progress bars and (on LeRobot 0.4.4) batch the image embedding.

    Two warnings LeRobot 0.4.4 triggers on every episode are silenced too: numpy's deprecation
    of ``int(array of shape (1,))`` inside ``datasets`` (LeRobot requires shape-(1,) frames) and
    its own "Converting input from bool" when computing stats of bool features.
    """
    import datasets
    import lerobot
    import lerobot.datasets.lerobot_dataset as lds
    from lerobot.datasets import utils as lr_utils

    bars_were_off = datasets.is_progress_bar_enabled() is False
    datasets.disable_progress_bars()
    patch = batched_embed and lerobot.__version__ == LEROBOT_VERSION and lds.embed_images is lr_utils.embed_images
    if patch:
        lds.embed_images = _embed_images_batched
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Conversion of an array with ndim > 0", category=DeprecationWarning)
            warnings.filterwarnings("ignore", message="Converting input from bool", category=RuntimeWarning)
            yield
    finally:
        if patch:
            lds.embed_images = lr_utils.embed_images
        if not bars_were_off:
            datasets.enable_progress_bars()


class LeRobotWriter:
    """Writes :class:`Episode` objects into a NEW LeRobot v3.0 root, one ``save_episode`` each.

    Args:
        root: dataset root; must not exist (LeRobot creates it).
        repo_id: LeRobot repo id (``demoflow/<label>-<id>``).
        fps: frames per second of the task (LeRobot ``fps``).
        features: LeRobot feature dict (without LeRobot's own index columns).
        task_text: the natural-language "task" string LeRobot stores per frame.
        image_writer_threads: LeRobot's asynchronous PNG writer threads (0: write inline).
        batched_embed: use :func:`_embed_images_batched` inside ``save_episode``.
    """

    def __init__(
        self,
        root: Path,
        repo_id: str,
        fps: int,
        features: dict[str, dict[str, Any]],
        task_text: str,
        *,
        image_writer_threads: int = 0,
        batched_embed: bool = True,
    ) -> None:
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        self.root, self.features, self.task_text = Path(root), _normalise_features(features), task_text
        self.batched_embed = batched_embed
        self._video = any(ft["dtype"] == "video" for ft in self.features.values())
        with _quiet_and_fast(batched_embed):
            self.dataset = LeRobotDataset.create(
                repo_id,
                fps=int(fps),
                features=self.features,
                root=self.root,
                use_videos=self._video,
                image_writer_threads=image_writer_threads,
            )
        self.episodes = 0
        self.frames = 0

    def add_episode(self, episode: Episode) -> None:
        """``add_frame`` every frame of ``episode`` and ``save_episode`` it."""
        missing = set(self.features) - set(episode.frames)
        extra = set(episode.frames) - set(self.features)
        if missing or extra:
            raise DataError(
                f"episode {episode.index} does not fit the dataset features (missing {sorted(missing)}, "
                f"extra {sorted(extra)})",
                str(self.root),
                "write episodes that carry exactly the dataset's features",
            )
        if episode.length == 0:
            raise DataError(f"episode {episode.index} has no frames", str(self.root), "drop empty episodes first")
        columns = {key: _frame_column(episode.frames[key], ft) for key, ft in self.features.items()}
        with _quiet_and_fast(self.batched_embed):
            for t in range(episode.length):
                frame = {key: column[t] for key, column in columns.items()}
                frame["task"] = self.task_text
                self.dataset.add_frame(frame)
            self.dataset.save_episode()
        self.episodes += 1
        self.frames += episode.length

    def finalize(self) -> None:
        """Close LeRobot's parquet writers (writes the footers) and its image writer."""
        with _quiet_and_fast(self.batched_embed):
            self.dataset.finalize()
            self.dataset.stop_image_writer()
        images = self.root / "images"
        if images.is_dir() and not any(p.is_file() for p in images.rglob("*")):
            shutil.rmtree(images)  # LeRobot leaves empty per-key directories behind


def _normalise_features(features: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    out = {}
    for key, ft in features.items():
        if key in LEROBOT_COLUMNS:
            continue
        out[key] = {"dtype": ft["dtype"], "shape": tuple(int(d) for d in ft["shape"]), "names": ft.get("names")}
    return out


def _frame_column(values: np.ndarray, ft: dict[str, Any]) -> np.ndarray:
    """(T, *shape) values in the exact dtype and shape ``add_frame`` validates."""
    if ft["dtype"] in ("image", "video"):
        return np.asarray(values, dtype=np.uint8)
    shape = tuple(ft["shape"])
    return np.asarray(values, dtype=np.dtype(ft["dtype"])).reshape(len(values), *shape)


def write_dataset(
    root: Path,
    episodes: Sequence[Episode],
    *,
    repo_id: str,
    fps: int,
    features: dict[str, dict[str, Any]],
    task_text: str,
    dataset_meta: dict[str, Any],
) -> list[Episode]:
    """Write ``episodes`` as a NEW dataset at ``root`` (LeRobot frames + demoflow sidecars).

    Used by clean and truncate: the pure transforms hand over a list of episodes and this writes
    them, renumbered 0..n-1. The card is written separately (:mod:`demoflow.data.cards`).

    Args:
        root: the new dataset root; must not exist.
        episodes: what to write; an empty list is a :class:`DataError` (never an empty dataset).
        repo_id, fps, features, task_text: as for :class:`LeRobotWriter`.
        dataset_meta: provenance for ``dataset.json``.

    Returns:
        The episodes as written (renumbered).
    """
    if not episodes:
        raise DataError("no episodes to write", str(root), "loosen the filters: an empty dataset is never written")
    renumbered = [ep.with_index(k) for k, ep in enumerate(episodes)]
    writer = LeRobotWriter(root, repo_id, fps, features, task_text)
    for ep in renumbered:
        writer.add_episode(ep)
    writer.finalize()
    write_sidecars(root, renumbered, {**dataset_meta, "repo_id": repo_id}, features)
    return renumbered


def write_sidecars(root: Path, episodes: Sequence[Episode], dataset_meta: dict[str, Any], features: dict) -> None:
    """Write ``meta/demoflow/{dataset.json, episodes.json, terminal.safetensors}``.

    Args:
        root: dataset root (LeRobot's ``meta/`` exists).
        episodes: the episodes in dataset order (index k = episode_index k).
        dataset_meta: provenance (task, expert, lineage, dropped, ...), JSON-able.
        features: the dataset's feature dict; terminal observations are kept for every
            non-video observation feature.
    """
    from safetensors.numpy import save_file

    root = Path(root)
    (root / DATASET_JSON).parent.mkdir(parents=True, exist_ok=True)
    _write_json(root / DATASET_JSON, {"schema_version": SIDECAR_SCHEMA, **dataset_meta})
    _write_json(root / EPISODES_JSON, {"schema_version": SIDECAR_SCHEMA, "episodes": [e.summary() for e in episodes]})
    keys = [k for k, ft in features.items() if is_observation(k) and ft["dtype"] != "video"]
    tensors = {}
    for key in keys:
        if all(key in e.terminal for e in episodes):
            tensors[key] = np.stack([np.asarray(e.terminal[key]) for e in episodes])
    save_file(tensors, str(root / TERMINAL_PATH), metadata={"episodes": str(len(episodes))})


def write_dataset_meta(root: Path, dataset_meta: dict[str, Any]) -> None:
    """(Re)write ``meta/demoflow/dataset.json`` alone (provenance known only after writing)."""
    path = Path(root) / DATASET_JSON
    path.parent.mkdir(parents=True, exist_ok=True)
    _write_json(path, {"schema_version": SIDECAR_SCHEMA, **dataset_meta})


def _write_json(path: Path, payload: dict[str, Any]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(payload, indent=2, default=_json_default) + "\n")
    os.replace(tmp, path)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")


# ---------------------------------------------------------------------------- reading
@dataclass(frozen=True)
class DatasetHandle:
    """A dataset on disk, its metadata read, its frames not.

    Attributes:
        root: the LeRobot root (artefact directory).
        info: LeRobot's ``meta/info.json``.
        meta: demoflow's ``dataset.json`` ({} for a dataset demoflow did not write).
        episodes: one record per episode (``episodes.json``, or LeRobot's episode index).
    """

    root: Path
    info: dict[str, Any]
    meta: dict[str, Any] = field(default_factory=dict)
    episodes: list[dict[str, Any]] = field(default_factory=list)

    @property
    def features(self) -> dict[str, dict[str, Any]]:
        """The dataset's own features (LeRobot's index columns left out)."""
        return {k: v for k, v in self.info["features"].items() if k not in LEROBOT_COLUMNS}

    @property
    def fps(self) -> int:
        return int(self.info["fps"])

    @property
    def total_episodes(self) -> int:
        return int(self.info["total_episodes"])

    @property
    def total_frames(self) -> int:
        return int(self.info["total_frames"])

    @property
    def task_name(self) -> str | None:
        return (self.meta.get("task") or {}).get("name")

    @property
    def repo_id(self) -> str:
        return self.meta.get("repo_id") or f"demoflow/{self.root.name}"

    def returns(self) -> np.ndarray:
        return np.array([float(e.get("return", 0.0)) for e in self.episodes], dtype=np.float64)

    def lengths(self) -> np.ndarray:
        return np.array([int(e.get("length", 0)) for e in self.episodes], dtype=np.int64)


def open_dataset(path: Path | str) -> DatasetHandle:
    """Read a dataset's metadata (LeRobot info + demoflow sidecars); a clear error if it is none."""
    root = Path(path)
    if not (root / INFO_JSON).is_file():
        raise DataError(f"no LeRobot dataset at {root}", str(root), f"expected {INFO_JSON}; pass a dataset directory")
    info = json.loads((root / INFO_JSON).read_text())
    meta = json.loads((root / DATASET_JSON).read_text()) if (root / DATASET_JSON).is_file() else {}
    if (root / EPISODES_JSON).is_file():
        episodes = json.loads((root / EPISODES_JSON).read_text())["episodes"]
    else:
        episodes = _lerobot_episode_records(root)
    return DatasetHandle(root=root, info=info, meta=meta, episodes=episodes)


def _lerobot_episode_records(root: Path) -> list[dict[str, Any]]:
    """Episode records of a dataset demoflow did not write: LeRobot's lengths, returns from ``next.reward``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    files = sorted((root / "meta" / "episodes").glob("*/*.parquet"))
    if not files:
        return []
    records = []
    for file in files:
        table = pq.read_table(file, columns=["episode_index", "length"])
        records += [{"episode_index": int(i), "length": int(n)} for i, n in zip(*(c.to_pylist() for c in table.columns))]
    data = sorted((root / "data").glob("*/*.parquet"))
    if data and "next.reward" in pq.read_schema(data[0]).names:
        frames = pa.concat_tables([pq.read_table(f, columns=["episode_index", "next.reward"]) for f in data])
        index = frames["episode_index"].to_numpy()
        reward = frames["next.reward"].to_numpy(zero_copy_only=False).astype(np.float64)
        sums = {int(k): float(reward[index == k].sum()) for k in np.unique(index)}
        for r in records:
            r["return"] = sums.get(r["episode_index"], 0.0)
    return sorted(records, key=lambda r: r["episode_index"])


def load_episodes(
    path: Path | str, episodes: Sequence[int] | None = None, *, decode_video: bool = False
) -> list[Episode]:
    """Read whole episodes back as numpy arrays.

    Args:
        path: dataset root.
        episodes: episode indices to read (default all), in dataset order.
        decode_video: also decode video features (PyAV) into (T, H, W, 3) uint8 frames; without
            it video features are left out of ``Episode.frames``.

    Returns:
        Episodes in dataset order, with terminal observations and per-episode facts.
    """
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    handle = open_dataset(path)
    features = handle.features
    files = sorted((handle.root / "data").glob("*/*.parquet"))
    if not files:
        raise DataError(f"dataset {handle.root} has no frames", str(handle.root), "collect some episodes first")
    plain = [k for k, ft in features.items() if ft["dtype"] != "video"]
    table = pa.concat_tables([pq.read_table(f, columns=[*plain, "episode_index", "frame_index", "index"]) for f in files])
    if episodes is not None:
        table = table.filter(pc.is_in(table["episode_index"], pa.array(list(episodes), pa.int64())))
    table = table.sort_by("index")
    ep_col = table["episode_index"].to_numpy()
    columns = {key: _column_to_numpy(table[key], features[key]) for key in plain}
    terminal = _load_terminal(handle.root)
    records = {int(r["episode_index"]): r for r in handle.episodes}
    wanted = list(episodes) if episodes is not None else sorted(set(ep_col.tolist()))
    bounds = _episode_bounds(ep_col)
    videos = _decode_videos(handle, wanted) if decode_video else {}
    out = []
    for k in wanted:
        if k not in bounds:
            raise DataError(f"episode {k} is not in dataset {handle.root}", str(handle.root), f"it has {handle.total_episodes}")
        lo, hi = bounds[k]
        frames = {key: col[lo:hi] for key, col in columns.items()}
        frames.update(videos.get(k, {}))
        term = {key: value[k] for key, value in terminal.items() if k < len(value)}
        record = records.get(k, {})
        meta = {m: v for m, v in record.items() if m not in ("episode_index", "length", "return", "success")}
        out.append(Episode(frames=frames, terminal=term, meta=meta, index=k))
    return out


def _episode_bounds(ep_col: np.ndarray) -> dict[int, tuple[int, int]]:
    if len(ep_col) == 0:
        return {}
    change = np.flatnonzero(np.diff(ep_col)) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [len(ep_col)]])
    return {int(ep_col[s]): (int(s), int(e)) for s, e in zip(starts, ends)}


def _column_to_numpy(column, ft: dict[str, Any]) -> np.ndarray:  # type: ignore[no-untyped-def]
    """One parquet column as (T, *shape); shape-(1,) features squeezed to (T,)."""
    import pyarrow as pa

    column = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    if ft["dtype"] == "image":
        from PIL import Image

        blobs = column.field("bytes").to_pylist()
        return np.stack([np.asarray(Image.open(io.BytesIO(b)).convert("RGB")) for b in blobs]) if blobs else np.zeros(
            (0, *ft["shape"]), np.uint8
        )
    shape = tuple(ft["shape"])
    dtype = np.dtype(ft["dtype"])
    if shape == (1,):
        return column.to_numpy(zero_copy_only=False).astype(dtype, copy=False)
    flat = column
    while pa.types.is_list(flat.type) or pa.types.is_fixed_size_list(flat.type) or pa.types.is_large_list(flat.type):
        flat = flat.flatten()
    return flat.to_numpy(zero_copy_only=False).astype(dtype, copy=False).reshape(len(column), *shape)


def _load_terminal(root: Path) -> dict[str, np.ndarray]:
    from safetensors.numpy import load_file

    path = root / TERMINAL_PATH
    return load_file(str(path)) if path.is_file() else {}


def _decode_videos(handle: DatasetHandle, wanted: Sequence[int]) -> dict[int, dict[str, np.ndarray]]:
    """Decode every video feature of the wanted episodes with PyAV (LeRobot's episode timestamps)."""
    import av
    import pyarrow as pa
    import pyarrow.parquet as pq

    keys = [k for k, ft in handle.features.items() if ft["dtype"] == "video"]
    if not keys:
        return {}
    files = sorted((handle.root / "meta" / "episodes").glob("*/*.parquet"))
    meta = pa.concat_tables([pq.read_table(f) for f in files]).to_pylist()
    by_index = {int(r["episode_index"]): r for r in meta}
    decoded: dict[Path, list[tuple[float, np.ndarray]]] = {}
    out: dict[int, dict[str, np.ndarray]] = {}
    fps = handle.fps
    for k in wanted:
        record = by_index[k]
        for key in keys:
            path = handle.root / handle.info["video_path"].format(
                video_key=key, chunk_index=record[f"videos/{key}/chunk_index"], file_index=record[f"videos/{key}/file_index"]
            )
            if path not in decoded:
                with av.open(str(path)) as container:
                    stream = container.streams.video[0]
                    decoded[path] = [(float(f.pts * stream.time_base), f.to_ndarray(format="rgb24")) for f in container.decode(stream)]
            start, stop = record[f"videos/{key}/from_timestamp"], record[f"videos/{key}/to_timestamp"]
            half = 0.5 / fps
            frames = [img for ts, img in decoded[path] if start - half <= ts < stop - half]
            out.setdefault(k, {})[key] = np.stack(frames)
    return out


def load_transitions(path: Path | str, task: Any) -> Transitions:
    """(s_t, a_t, s_{t+1}) samples for learners, with the learner's observations rebuilt.

    Each episode's record observations plus its terminal observation (T + 1 frames) go through
    ``task.learning_obs`` (Atari: grey + 4-frame stack restarting at every episode), so s_{t+1}
    is the next frame of the same episode and, at the last step, the stored terminal one.

    Args:
        path: dataset root.
        task: the :class:`demoflow.tasks.Task` the dataset was recorded on.

    Returns:
        :class:`Transitions` with obs/next_obs (N, *learning_shape), actions (N,) int64 or
        (N, d) float32, dones (N,) bool (True at each episode's last step), episode_index (N,),
        and obs_mean/obs_std from the expert's frozen normalisation when ``dataset.json`` has it.
    """
    episodes = load_episodes(path)
    if not episodes:
        raise DataError(f"dataset {path} has no episodes", str(path), "collect some episodes first")
    rms = ((open_dataset(path).meta.get("expert") or {}).get("obs_rms")) if task.modality == "state" else None
    key = task.obs_key
    if key not in episodes[0].frames:
        raise DataError(
            f"dataset {path} has no {key!r} feature for task {task.name}",
            str(path),
            f"it has {sorted(episodes[0].frames)}; pass the task it was recorded on",
        )
    sequences, starts = [], []
    for ep in episodes:
        seq = np.concatenate([ep.frames[key], ep.next_observation(key)[-1:]], axis=0)
        flags = np.zeros(len(seq), dtype=bool)
        flags[0] = True
        sequences.append(seq)
        starts.append(flags)
    learning = task.learning_obs(np.concatenate(sequences), np.concatenate(starts))
    obs, next_obs, actions, dones, index = [], [], [], [], []
    offset = 0
    for ep, seq in zip(episodes, sequences):
        t = ep.length
        obs.append(learning[offset : offset + t])
        next_obs.append(learning[offset + 1 : offset + t + 1])
        offset += len(seq)
        actions.append(ep.frames[ACTION])
        done = np.asarray(ep.frames.get(DONE, np.zeros(t, bool)), dtype=bool).copy()
        done[-1] = True
        dones.append(done)
        index.append(np.full(t, ep.index, dtype=np.int64))
    action = np.concatenate(actions)
    if task.discrete:
        action = action.astype(np.int64).reshape(-1)
        low = high = None
    else:
        action = action.astype(np.float32).reshape(len(action), -1)
        low = np.asarray(task.action_space.low, dtype=np.float32)
        high = np.asarray(task.action_space.high, dtype=np.float32)
    return Transitions(
        obs=np.concatenate(obs),
        actions=action,
        next_obs=np.concatenate(next_obs),
        dones=np.concatenate(dones),
        episode_index=np.concatenate(index),
        n_actions=task.n_actions,
        action_low=low,
        action_high=high,
        # the expert's frozen VecNormalize statistics (SB3's sqrt(var + 1e-8)), when it had any
        obs_mean=None if rms is None else np.asarray(rms["mean"], dtype=np.float32),
        obs_std=None if rms is None else np.sqrt(np.asarray(rms["var"], dtype=np.float64) + 1e-8).astype(np.float32),
    )


def return_stats(returns: Sequence[float] | np.ndarray) -> dict[str, float]:
    """mean / std / min / max of episode returns (population std, as the studies report)."""
    r = np.asarray(returns, dtype=np.float64)
    if r.size == 0:
        return {"return_mean": float("nan"), "return_std": float("nan"), "return_min": float("nan"), "return_max": float("nan")}
    return {
        "return_mean": float(r.mean()),
        "return_std": float(r.std()),
        "return_min": float(r.min()),
        "return_max": float(r.max()),
    }

