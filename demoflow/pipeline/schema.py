"""Pipeline files (``pipelines/*.yaml``): schema, loading and one-line validation errors.

A pipeline names its stages; each has a stage ``type``, ``params``, ``inputs`` (slot -> an
earlier stage's name, an artefact id/tag, or a dataset path) and an optional ``matrix`` that
expands it into one instance per combination::

    name: quickstart
    stages:
      expert:
        type: expert
        params: {task: CartPole-v1, algo: ppo, steps: 50000}
        matrix: {seed: [0, 1]}
      demos:
        type: collect
        inputs: {expert: expert}      # fans out: one dataset per expert seed
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from demoflow.errors import ConfigError


class StageEntry(BaseModel):
    """One stage of a pipeline file."""

    model_config = ConfigDict(extra="forbid")
    type: str = Field(description="Registered stage type (collect, clean, ...).")
    params: dict[str, Any] = Field(default_factory=dict, description="Stage parameters.")
    inputs: dict[str, str | list[str]] = Field(default_factory=dict, description="Input slot -> reference(s).")
    matrix: dict[str, list[Any]] = Field(default_factory=dict, description="Param -> values; one instance per combination.")
    description: str = ""


class PipelineFile(BaseModel):
    """A whole pipeline file."""

    model_config = ConfigDict(extra="forbid")
    name: str
    description: str = ""
    stages: dict[str, StageEntry]


def _location(loc: tuple[Any, ...]) -> tuple[str, str]:
    """Split a pydantic error location into (stage, key path)."""
    parts = [str(p) for p in loc]
    if len(parts) >= 2 and parts[0] == "stages":
        return parts[1], ".".join(parts[2:]) or "<stage>"
    return "", ".".join(parts) or "<file>"


def load_pipeline(path: Path, overrides: list[str] | None = None) -> PipelineFile:
    """Read and validate the structure of a pipeline file (stage types are checked by the planner).

    Args:
        path: the YAML file.
        overrides: ``stage.key=value`` strings (value parsed as YAML) applied to ``params``.

    Raises:
        ConfigError: naming the file, the stage and the key.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError("pipeline file not found", str(path), "give a path such as pipelines/quickstart.yaml")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path}:{mark.line + 1}" if mark else str(path)
        raise ConfigError("invalid YAML", where, str(getattr(exc, "problem", exc))) from None
    if not isinstance(raw, dict):
        raise ConfigError("a pipeline must be a mapping with 'name' and 'stages'", str(path), "see pipelines/quickstart.yaml")
    for item in overrides or []:
        _apply_override(raw, item, path)
    try:
        return PipelineFile.model_validate(raw)
    except ValidationError as exc:
        err = exc.errors()[0]
        stage, key = _location(err["loc"])
        where = f"{path}, stage {stage!r}, key {key!r}" if stage else f"{path}, key {key!r}"
        message = {"extra_forbidden": "unknown key", "missing": "missing key"}.get(err["type"], err["msg"])
        raise ConfigError(message, where, _fix_for(err["type"])) from None


def _fix_for(error_type: str) -> str:
    return {
        "extra_forbidden": "allowed stage keys are type, params, inputs, matrix, description",
        "missing": "add it",
    }.get(error_type, "fix the value")


def _apply_override(raw: dict, item: str, path: Path) -> None:
    target, sep, value = item.partition("=")
    stage, dot, key = target.partition(".")
    if not sep or not dot or not key:
        raise ConfigError(f"bad --set {item!r}", str(path), "use --set stage.key=value")
    stages = raw.get("stages") or {}
    if stage not in stages:
        raise ConfigError(f"--set names unknown stage {stage!r}", str(path), f"stages are: {', '.join(stages)}")
    params = stages[stage].setdefault("params", {})
    *parents, leaf = key.split(".")
    for part in parents:
        params = params.setdefault(part, {})
    params[leaf] = yaml.safe_load(value)
