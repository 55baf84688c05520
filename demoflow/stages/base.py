"""What a stage is: a typed function from input artefacts and parameters to one new artefact.

A stage module defines a pydantic ``Params`` model and a ``run(ctx) -> metrics`` function and
registers them with :func:`register_stage`. The runner (``demoflow.pipeline.runner``) computes
the artefact id from the stage name, version, resolved params and parent ids, returns the cached
artefact when it exists, and otherwise calls ``run`` with a :class:`StageContext` whose ``out``
directory is renamed into the store only when ``run`` returns.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

from pydantic import BaseModel, ConfigDict, model_serializer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

from demoflow.errors import DataError
from demoflow.registry import Registry
from demoflow.store import Artefact, Store

console = Console(stderr=True)


#: Mark a parameter added to a stage after artefacts were made with it:
#: ``Field(None, json_schema_extra=ADDED_LATER)``. While it keeps its default it is left out of
#: the resolved params, so the ids of existing artefacts (and their cache hits) stay valid.
ADDED_LATER = {"added_later": True}


class StageParams(BaseModel):
    """Base of every stage's parameter model: unknown keys are errors, values are JSON-able."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @model_serializer(mode="wrap")
    def _omit_later_defaults(self, handler: Any) -> dict[str, Any]:
        data = handler(self)
        for name, field_info in type(self).model_fields.items():
            extra = field_info.json_schema_extra
            if isinstance(extra, dict) and extra.get("added_later") and data.get(name) == field_info.default:
                data.pop(name, None)
        return data


@dataclass(frozen=True)
class InputSlot:
    """One named input of a stage.

    Attributes:
        kind: artefact kind the slot accepts ("dataset", "expert", ...).
        required: whether the stage can run without it.
        many: whether the slot takes a list of artefacts.
    """

    kind: str
    required: bool = True
    many: bool = False


@dataclass(frozen=True)
class StageSpec:
    """A registered stage type.

    Attributes:
        name: the stage type, used in pipeline files and as the CLI verb.
        kind: kind of the artefact it writes.
        version: code version; bump it whenever the stage's output for the same inputs changes.
        params: the pydantic parameter model.
        run: ``run(ctx) -> metrics`` writing files into ``ctx.out``.
        inputs: input slot name -> :class:`InputSlot`.
        resumable: keep a killed run's temporary directory so ``run`` can resume from it.
        cli_argument: parameter given positionally on the CLI (``demoflow expert CartPole-v1``).
        help: one-line description for ``--help``.
    """

    name: str
    kind: str
    version: str
    params: type[StageParams]
    run: Callable[["StageContext"], dict[str, Any]]
    inputs: dict[str, InputSlot] = field(default_factory=dict)
    resumable: bool = False
    cli_argument: str | None = None
    help: str = ""


STAGES: Registry[StageSpec] = Registry("stage type")


def register_stage(**kwargs: Any) -> Callable[[Callable], Callable]:
    """Decorator registering ``run`` as a stage: ``@register_stage(name=..., kind=..., ...)``."""

    def decorate(run: Callable) -> Callable:
        STAGES.add(kwargs["name"], StageSpec(run=run, **kwargs))
        return run

    return decorate


class _RateColumn(ProgressColumn):
    """Shows ``1,234 steps/s``: rich's own speed column is for bytes."""

    def render(self, task: Task) -> Text:
        speed = task.finished_speed or task.speed
        unit = task.fields.get("unit", "it")
        return Text(f"{speed:,.0f} {unit}/s" if speed else f"- {unit}/s", style="progress.data.speed")


class StageProgress:
    """A rich progress bar that also writes a line to the stage log every 10%."""

    def __init__(self, total: int, description: str, unit: str, log: logging.Logger) -> None:
        self.total, self.description, self.unit, self.log = max(int(total), 1), description, unit, log
        self.done, self._next_log, self._started = 0, 0.1, time.perf_counter()
        self._progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            _RateColumn(),
            TimeElapsedColumn(),
            TextColumn("eta"),
            TimeRemainingColumn(),
            TextColumn("{task.fields[extra]}"),
            console=console,
            transient=False,
        )
        self._task = self._progress.add_task(description, total=self.total, unit=unit, extra="")

    def __enter__(self) -> "StageProgress":
        self._progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._progress.stop()

    def advance(self, n: int = 1, **info: Any) -> None:
        """Move the bar by ``n`` units; ``info`` (e.g. ``mean_return=12.3``) is shown beside it."""
        self.done += n
        extra = "  ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in info.items())
        self._progress.update(self._task, advance=n, extra=extra)
        if self.done / self.total >= self._next_log:
            rate = self.done / max(time.perf_counter() - self._started, 1e-9)
            self.log.info("%s: %d/%d %s (%.0f %s/s) %s", self.description, self.done, self.total, self.unit, rate, self.unit, extra)
            while self._next_log <= self.done / self.total:
                self._next_log += 0.1


@dataclass
class StageContext:
    """Everything a stage's ``run`` sees.

    Attributes:
        spec: the stage type.
        params: validated parameters.
        inputs: slot -> committed input artefacts (a list even for single slots).
        out: the temporary directory to write into (renamed into the store on success).
        artefact_id: the id the output will have.
        store: the store (read-only use: look up artefacts, never modify them).
        log: logger writing to ``out/stage.log`` and the console.
        label: human prefix of a dataset directory name (``cartpole-v1-collect``); stages may set it.
        tags: tags to record in the manifest.
    """

    spec: StageSpec
    params: Any
    inputs: dict[str, list[Artefact]]
    out: Path
    artefact_id: str
    store: Store
    log: logging.Logger
    label: str = ""
    tags: list[str] = field(default_factory=list)

    def input(self, slot: str) -> Artefact:
        """The single artefact in ``slot``; a clear error when the slot is empty."""
        items = self.inputs.get(slot) or []
        if not items:
            raise DataError(f"stage {self.spec.name!r} needs an input {slot!r}", self.spec.name, f"pass --{slot} ID")
        return items[0]

    def optional_input(self, slot: str) -> Artefact | None:
        items = self.inputs.get(slot) or []
        return items[0] if items else None

    def progress(self, total: int, description: str, unit: str = "it") -> StageProgress:
        return StageProgress(total, description, unit, self.log)


_STAGE_MODULES = [
    "demoflow.stages.expert",
    "demoflow.stages.collect",
    "demoflow.stages.clean",
    "demoflow.stages.truncate",
    "demoflow.stages.train_reward",
    "demoflow.stages.finetune",
    "demoflow.stages.evaluate",
]


STAGE_MODULES_ENV = "DEMOFLOW_STAGE_MODULES"


def iter_stage_modules() -> Iterator[str]:
    """Module names that register stages: demoflow's own, then any listed (comma-separated) in
    ``$DEMOFLOW_STAGE_MODULES`` — how a user's own stages (or a test's) reach every worker."""
    import os

    yield from _STAGE_MODULES
    yield from (m.strip() for m in os.environ.get(STAGE_MODULES_ENV, "").split(",") if m.strip())


def load_stages() -> Registry[StageSpec]:
    """Import every stage module (registration happens at import) and return the registry."""
    import importlib

    for module in iter_stage_modules():
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name != module:  # a stage module that exists but fails to import is a real bug
                raise
    return STAGES
