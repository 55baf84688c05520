"""Finding facts up an artefact's lineage (its task, its dataset, its expert).

Stages downstream of ``collect`` are given a reward model, a dataset or a policy, and need
what an ancestor knows: the task it was recorded on, the demonstration's return, the expert's
return. These helpers walk the parents breadth-first through the store, nearest first.
"""

from __future__ import annotations

from collections import deque
from typing import Any, Iterator

from demoflow.errors import DataError
from demoflow.store import Artefact, Store


def ancestors(store: Store, start: list[Artefact]) -> Iterator[Artefact]:
    """``start`` then every ancestor, breadth-first, each once (missing parents are skipped)."""
    seen: set[str] = set()
    queue = deque(start)
    while queue:
        artefact = queue.popleft()
        if artefact.id in seen:
            continue
        seen.add(artefact.id)
        yield artefact
        for parent in artefact.manifest.parents:
            found = store.get(parent)
            if found is not None:
                queue.append(found)


def find_ancestor(store: Store, start: list[Artefact], kind: str) -> Artefact | None:
    """The nearest artefact of ``kind`` among ``start`` and their ancestors, or None."""
    return next((a for a in ancestors(store, start) if a.kind == kind), None)


def _task_of(artefact: Artefact) -> str | None:
    for source in (artefact.manifest.params, artefact.manifest.metrics):
        value = source.get("task")
        if isinstance(value, str) and value:
            return value
        if isinstance(value, dict) and isinstance(value.get("name"), str):
            return value["name"]
    if artefact.kind == "dataset":
        try:
            from demoflow.data.lerobot_io import open_dataset

            return open_dataset(artefact.path).task_name
        except Exception:  # noqa: BLE001  (a foreign dataset without demoflow's sidecar)
            return None
    return None


def task_name_of(store: Store, start: list[Artefact], given: str | None = None, where: str = "") -> str:
    """The task name: ``given`` if set, else the nearest ``task`` found up the lineage.

    Raises:
        DataError: no ancestor names a task.
    """
    if given:
        return given
    for artefact in ancestors(store, start):
        if (name := _task_of(artefact)) is not None:
            return name
    raise DataError("cannot tell which task these inputs belong to", where, "pass task=<name> explicitly")


def demo_return(dataset: Artefact) -> float | None:
    """Mean episode return of a dataset's demonstrations.

    Read from the dataset's own episode records (what the data holds, after any truncation),
    else from its manifest metrics.
    """
    try:
        from demoflow.data.lerobot_io import open_dataset

        records = open_dataset(dataset.path).episodes
        if records and all("return" in r for r in records):
            return float(sum(float(r["return"]) for r in records) / len(records))
    except Exception:  # noqa: BLE001  (not a demoflow dataset: fall back to the manifest)
        pass
    metrics = dataset.manifest.metrics
    for key in ("return_mean", "mean_return", "demo_return", "episode_return_mean"):
        if isinstance(metrics.get(key), (int, float)):
            return float(metrics[key])
    return None


def expert_return(expert: Artefact) -> float | None:
    """The expert stage's evaluation return (``eval_return_mean``), or None."""
    value = expert.manifest.metrics.get("eval_return_mean")
    return float(value) if isinstance(value, (int, float)) else None


def describe(artefact: Any) -> str:
    return f"{artefact.kind} {artefact.id}"
