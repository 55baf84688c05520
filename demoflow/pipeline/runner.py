"""Run one stage instance against the store: id, cache check, lock, temp dir, atomic commit."""

from __future__ import annotations

import logging
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from demoflow.errors import DataError
from demoflow.stages.base import StageContext, StageParams, StageSpec, console
from demoflow.store import Artefact, Manifest, Store, artefact_id
from demoflow.store.manifest import list_files, make_provenance

LOG_NAME = "stage.log"


@dataclass(frozen=True)
class Outcome:
    """The result of running (or finding) one stage instance."""

    artefact: Artefact
    cached: bool


def instance_id(spec: StageSpec, params: StageParams, parent_ids: dict[str, list[str]]) -> str:
    """The artefact id a stage instance will have, known before it runs."""
    parents = {slot: list(ids) for slot, ids in sorted(parent_ids.items()) if ids}
    return artefact_id(spec.name, spec.version, params.model_dump(mode="json"), parents)


def check_inputs(spec: StageSpec, inputs: dict[str, list[Artefact]], where: str) -> None:
    """Refuse missing slots, unknown slots and artefacts of the wrong kind before any work."""
    for slot in inputs:
        if slot not in spec.inputs:
            known = ", ".join(spec.inputs) or "none"
            raise DataError(f"stage {spec.name!r} has no input {slot!r}", where, f"its inputs are: {known}")
    for slot, rule in spec.inputs.items():
        items = inputs.get(slot, [])
        if rule.required and not items:
            raise DataError(f"missing input {slot!r} ({rule.kind})", where, f"give {slot}: <stage name or artefact id>")
        if len(items) > 1 and not rule.many:
            raise DataError(f"input {slot!r} takes one artefact, got {len(items)}", where, "pass a single reference")
        for artefact in items:
            if artefact.kind != rule.kind:
                raise DataError(
                    f"input {slot!r} must be a {rule.kind}, {artefact.id} is a {artefact.kind}", where, "pass another artefact"
                )


def _stage_logger(artefact: str, path: Path) -> tuple[logging.Logger, logging.Handler]:
    log = logging.getLogger(f"demoflow.stage.{artefact}")
    log.setLevel(logging.INFO)
    log.propagate = False
    handler = logging.FileHandler(path)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    log.addHandler(handler)
    return log, handler


def run_instance(
    store: Store,
    spec: StageSpec,
    params: StageParams,
    inputs: dict[str, list[Artefact]],
    *,
    force: bool = False,
    where: str = "",
    label: str = "",
) -> Outcome:
    """Return the cached artefact for these inputs, or run the stage and commit a new one.

    The stage writes into a temporary directory inside the store, renamed into place only when
    ``run`` returns; a killed run leaves only that hidden directory, which the next run removes
    (or, for resumable stages, continues from).
    """
    where = where or spec.name
    check_inputs(spec, inputs, where)
    new_id = instance_id(spec, params, {slot: [a.id for a in items] for slot, items in inputs.items()})
    if not force and (hit := store.get(new_id)) is not None:
        return Outcome(hit, cached=True)
    with store.lock(new_id):
        if not force and (hit := store.get(new_id)) is not None:  # a concurrent run made it meanwhile
            return Outcome(hit, cached=True)
        tmp = store.tmp_path(spec.kind, new_id)
        if tmp.exists() and not spec.resumable:
            shutil.rmtree(tmp)
        # LeRobot creates a dataset root itself (and refuses an existing one), so a dataset stage
        # gets no pre-made directory and its log waits beside it until the commit.
        if spec.kind == "dataset":
            log_path = tmp.with_name(tmp.name + ".log")
        else:
            tmp.mkdir(parents=True, exist_ok=True)
            log_path = tmp / LOG_NAME
        log, handler = _stage_logger(new_id, log_path)
        ctx = StageContext(spec, params, inputs, tmp, new_id, store, log, label=label)
        log.info("stage %s (%s) params=%s", spec.name, new_id, params.model_dump(mode="json"))
        started = time.perf_counter()
        try:
            metrics: dict[str, Any] = spec.run(ctx) or {}
        finally:
            log.removeHandler(handler)
            handler.close()
        if not tmp.is_dir():
            raise DataError(f"stage {spec.name!r} wrote no output", where, "this is a bug in the stage")
        if log_path.parent != tmp:
            shutil.move(log_path, tmp / LOG_NAME)
        manifest = Manifest(
            kind=spec.kind,  # type: ignore[arg-type]
            id=new_id,
            parents=sorted({a.id for items in inputs.values() for a in items}),
            inputs={slot: [a.id for a in items] for slot, items in inputs.items()},
            stage=spec.name,
            stage_version=spec.version,
            params=params.model_dump(mode="json"),
            files=list_files(tmp),
            metrics=metrics,
            tags=ctx.tags,
            provenance=make_provenance(time.perf_counter() - started),
        )
        artefact = store.commit(tmp, manifest, ctx.label)
    console.print(f"[green]done[/] {where} -> {artefact.id}  {artefact.path}")
    return Outcome(artefact, cached=False)
