"""Turn a validated pipeline file into an ordered list of stage instances with known ids.

Matrix semantics: a stage's ``matrix`` expands it into one instance per combination of values.
A stage whose single-artefact input comes from an expanded stage fans out with it (one instance
per upstream instance); inputs from several expanded stages are combined only where their
matrix coordinates agree (so ``seed`` pairs across stages). A matrix key that an upstream stage
already fixed is filtered to the upstream value, which is how seed-paired runs are written.
Slots that take many artefacts (``InputSlot(many=True)``) gather every upstream instance instead.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from demoflow.errors import ConfigError, DemoflowError
from demoflow.pipeline.runner import instance_id
from demoflow.pipeline.schema import PipelineFile
from demoflow.stages.base import STAGES, StageParams, StageSpec, load_stages
from demoflow.store import Artefact, Store


@dataclass
class Instance:
    """One concrete stage run: a pipeline stage at one matrix coordinate.

    Attributes:
        stage: the pipeline's name for the stage.
        coords: matrix coordinates (own and inherited), e.g. ``{"seed": 0}``.
        spec: the stage type.
        params: validated parameters.
        inputs: slot -> upstream instances or external artefacts.
        id: the artefact id this instance produces.
    """

    stage: str
    coords: dict[str, Any]
    spec: StageSpec
    params: StageParams
    inputs: dict[str, list["Instance | Artefact"]] = field(default_factory=dict)
    id: str = ""

    @property
    def key(self) -> str:
        if not self.coords:
            return self.stage
        return f"{self.stage}[{','.join(f'{k}={v}' for k, v in sorted(self.coords.items()))}]"

    def parent_ids(self) -> dict[str, list[str]]:
        return {slot: [ref.id for ref in refs] for slot, refs in self.inputs.items()}


def _order(pipeline: PipelineFile, where: str) -> list[str]:
    """Topological order of the stage names; a cycle is a ConfigError naming its stages."""
    deps = {
        name: {ref for refs in entry.inputs.values() for ref in ([refs] if isinstance(refs, str) else refs) if ref in pipeline.stages}
        for name, entry in pipeline.stages.items()
    }
    order: list[str] = []
    ready = [n for n in pipeline.stages if not deps[n]]
    while ready:
        name = ready.pop(0)
        order.append(name)
        for other in pipeline.stages:
            if name in deps[other]:
                deps[other].discard(name)
                if not deps[other] and other not in order and other not in ready:
                    ready.append(other)
    if len(order) != len(pipeline.stages):
        cyclic = [n for n in pipeline.stages if n not in order]
        raise ConfigError("inputs form a cycle", f"{where}, stages {', '.join(cyclic)}", "remove one of the inputs")
    return order


def _validate_params(spec: StageSpec, params: dict[str, Any], where: str) -> StageParams:
    try:
        return spec.params.model_validate(params)
    except ValidationError as exc:
        err = exc.errors()[0]
        key = ".".join(str(p) for p in err["loc"]) or "params"
        message = {"extra_forbidden": "unknown parameter", "missing": "missing parameter"}.get(err["type"], err["msg"])
        known = ", ".join(spec.params.model_fields)
        raise ConfigError(message, f"{where}, key 'params.{key}'", f"{spec.name} takes: {known}") from None


def _external(store: Store, ref: str, where: str) -> Artefact:
    from demoflow.store.external import import_dataset

    path = Path(ref)
    if path.is_dir() and (path / "meta" / "info.json").exists() and not (path / "manifest.json").exists():
        return import_dataset(store, path)
    try:
        return store.resolve(ref)
    except DemoflowError:
        raise ConfigError(
            f"missing input {ref!r}", where, "name an earlier stage, an artefact id or tag, or a dataset directory"
        ) from None


def plan(pipeline: PipelineFile, store: Store, where: str) -> list[Instance]:
    """Expand a pipeline into instances in dependency order, each with its artefact id."""
    load_stages()
    for name, entry in pipeline.stages.items():
        if entry.type not in STAGES:
            raise ConfigError(
                f"unknown stage type {entry.type!r}", f"{where}, stage {name!r}, key 'type'", f"choose one of: {', '.join(STAGES.names())}"
            )
        spec = STAGES.get(entry.type)
        for slot in entry.inputs:
            if slot not in spec.inputs:
                raise ConfigError(
                    f"stage type {entry.type!r} has no input {slot!r}",
                    f"{where}, stage {name!r}, key 'inputs.{slot}'",
                    f"its inputs are: {', '.join(spec.inputs) or 'none'}",
                )
        for slot, rule in spec.inputs.items():
            if rule.required and slot not in entry.inputs:
                raise ConfigError(f"missing input {slot!r}", f"{where}, stage {name!r}, key 'inputs'", f"give {slot}: <stage or id>")
    instances: dict[str, list[Instance]] = {}
    for name in _order(pipeline, where):
        entry = pipeline.stages[name]
        spec = STAGES.get(entry.type)
        here = f"{where}, stage {name!r}"
        choices: list[list[tuple[str, Any, dict[str, Any]]]] = []  # per input: (slot, refs, coords) options
        gathered: dict[str, list[Instance | Artefact]] = {}
        for slot, refs in entry.inputs.items():
            for ref in [refs] if isinstance(refs, str) else refs:
                if ref in pipeline.stages:
                    upstream = instances[ref]
                    if spec.inputs[slot].many:
                        gathered.setdefault(slot, []).extend(upstream)
                    else:
                        choices.append([(slot, inst, inst.coords) for inst in upstream])
                else:
                    gathered.setdefault(slot, []).append(_external(store, ref, f"{here}, key 'inputs.{slot}'"))
        result: list[Instance] = []
        for combo in itertools.product(*choices) if choices else [()]:
            coords: dict[str, Any] = {}
            if not _merge_coords(coords, [c for _, _, c in combo]):
                continue
            matrix = {k: [v for v in vals if k not in coords or coords[k] == v] for k, vals in entry.matrix.items()}
            for values in itertools.product(*matrix.values()):
                own = dict(zip(matrix, values))
                params = _validate_params(spec, {**entry.params, **own}, here)
                inputs: dict[str, list[Instance | Artefact]] = {s: list(v) for s, v in gathered.items()}
                for slot, inst, _ in combo:
                    inputs.setdefault(slot, []).append(inst)
                inst = Instance(name, {**coords, **own}, spec, params, inputs)
                inst.id = instance_id(spec, params, inst.parent_ids())
                result.append(inst)
        if not result:
            raise ConfigError("matrix leaves no instance to run", here, "check that matrix values agree with upstream ones")
        instances[name] = result
    return [inst for name in _order(pipeline, where) for inst in instances[name]]


def _merge_coords(coords: dict[str, Any], parts: list[dict[str, Any]]) -> bool:
    for part in parts:
        for key, value in part.items():
            if key in coords and coords[key] != value:
                return False
            coords[key] = value
    return True
