"""The shared body of the clean and truncate stages: load, transform, write a NEW dataset.

An input dataset is only ever read; the output is written into the stage's ``ctx.out`` (which
LeRobot creates), with its own sidecars, lineage and card. An empty result is a
:class:`DataError` that says what removed the episodes, never an empty dataset.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from demoflow.data.episode import Episode
from demoflow.data.lerobot_io import DatasetHandle, load_episodes, open_dataset, return_stats, write_dataset
from demoflow.data.transforms import Result, rebase
from demoflow.errors import DataError


@dataclass(frozen=True)
class Source:
    """A stage's input dataset, loaded.

    Attributes:
        artefact: the input artefact.
        handle: its metadata.
        task: the task it was recorded on.
        episodes: its episodes, ``meta["source"]`` pointing at themselves (for the child's lineage).
    """

    artefact: Any
    handle: DatasetHandle
    task: Any
    episodes: list[Episode]


def load_source(artefact: Any, task_name: str | None = None) -> Source:
    """Load an input dataset artefact and the task it belongs to (``task_name`` overrides)."""
    from demoflow.tasks import get_task

    handle = open_dataset(artefact.path)
    name = task_name or handle.task_name
    if not name:
        raise DataError(
            f"dataset {artefact.id} does not say which task it was recorded on",
            str(artefact.path),
            "pass task: <name> (see `demoflow tasks`)",
        )
    task = get_task(name)
    _check_features(handle, task)
    video = any(ft["dtype"] == "video" for ft in handle.features.values())
    episodes = rebase(load_episodes(artefact.path, decode_video=video), artefact.id)
    return Source(artefact, handle, task, episodes)


def _check_features(handle: DatasetHandle, task: Any) -> None:
    """The dataset's observation and action features must be the task's (dtype and shape)."""
    for key, want in task.features().items():
        have = handle.features.get(key)
        if have is None:
            raise DataError(
                f"dataset {handle.root.name} has no {key!r} feature, which task {task.name} needs",
                str(handle.root),
                f"it has {sorted(handle.features)}; pass the task it was recorded on",
            )
        if have["dtype"] != want["dtype"] or tuple(have["shape"]) != tuple(want["shape"]):
            raise DataError(
                f"feature {key!r} is {have['dtype']} {tuple(have['shape'])} but task {task.name} stores "
                f"{want['dtype']} {tuple(want['shape'])}",
                str(handle.root),
                "pass the task the dataset was recorded on",
            )


def action_bounds(task: Any) -> dict[str, Any]:
    """Keyword arguments of :func:`demoflow.data.transforms.clean` for the task's action space."""
    if task.discrete:
        return {"n_actions": task.n_actions}
    return {"action_low": np.asarray(task.action_space.low), "action_high": np.asarray(task.action_space.high)}


def write_result(ctx: Any, source: Source, result: Result, stage: str, verb: str) -> dict[str, Any]:
    """Write ``result.kept`` as the stage's NEW dataset (+ card); return the headline metrics."""
    from demoflow.data.cards import write_card
    from demoflow.data.layout import repo_id_for, task_label
    from demoflow.data.provenance import derived_meta, lineage_entry

    if not result.kept:
        reasons = ", ".join(f"{n} {why}" for why, n in sorted(result.reasons().items())) or "nothing kept"
        raise DataError(
            f"{stage} would leave no episodes (all {len(source.episodes)} dropped: {reasons})",
            f"{stage} of {source.artefact.id}",
            "loosen the thresholds; an empty dataset is never written",
        )
    ctx.label = task_label(source.task.name, verb)
    repo_id = repo_id_for(ctx.label, ctx.artefact_id)
    dropped = [d.to_json(stage) for d in result.dropped]
    entry = lineage_entry(
        stage, ctx.artefact_id, ctx.params.model_dump(mode="json"), result.kept, source.artefact.id, dropped, result.notes
    )
    meta = derived_meta(source.handle.meta, stage, ctx.artefact_id, entry)
    meta.setdefault("task", {"name": source.task.name, "env_id": source.task.env_id, "family": source.task.family})
    written = write_dataset(
        Path(ctx.out),
        result.kept,
        repo_id=repo_id,
        fps=source.handle.fps,
        features=source.handle.features,
        task_text=meta.get("task_text", source.task.name),
        dataset_meta=meta,
    )
    write_card(ctx.out)
    for d in result.dropped:
        ctx.log.info("dropped episode %d: %s", d.episode, d.reason)
    for note in result.notes:
        ctx.log.info("%s", note)
    return {
        "task": source.task.name,
        "input": source.artefact.id,
        "episodes": len(written),
        "frames": int(sum(e.length for e in written)),
        **return_stats([e.ret for e in written]),
        "dropped": len(result.dropped),
        "dropped_by_reason": result.reasons(),
        "dropped_episodes": dropped,
    }
