"""The typed, versioned manifest written beside every artefact as ``manifest.json``."""

from __future__ import annotations

import hashlib
import json
import platform
import socket
import subprocess
import sys
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

SCHEMA_VERSION = 1
MANIFEST_NAME = "manifest.json"
ArtefactKind = Literal["expert", "dataset", "reward_model", "policy", "evaluation", "report"]
ARTEFACT_KINDS: tuple[str, ...] = ArtefactKind.__args__  # type: ignore[attr-defined]

_TRACKED_LIBRARIES = ("torch", "lerobot", "gymnasium", "stable-baselines3", "sb3-contrib", "ale-py", "mujoco")


class FileEntry(BaseModel):
    """One file of an artefact."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    path: str = Field(description="Path relative to the artefact directory, '/'-separated.")
    sha256: str = Field(description="Hex SHA-256 of the file's bytes.")
    size: int = Field(description="Size in bytes.")


class Provenance(BaseModel):
    """Where and with what an artefact was made."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    demoflow_version: str
    git_commit: str | None = Field(None, description="Commit of the demoflow checkout, if any.")
    python: str
    libraries: dict[str, str] = Field(default_factory=dict, description="Versions of the key libraries.")
    host: str
    created_at: str = Field(description="UTC ISO-8601 time the artefact was committed.")
    duration_s: float = Field(description="Wall-clock seconds the stage ran.")


class Manifest(BaseModel):
    """The manifest of one artefact; the store's source of truth (the SQLite index is a cache)."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    schema_version: int = SCHEMA_VERSION
    kind: ArtefactKind
    id: str = Field(description="Content id: hash of stage, stage version, resolved params and parent ids.")
    parents: list[str] = Field(default_factory=list, description="Ids of the input artefacts.")
    inputs: dict[str, list[str]] = Field(default_factory=dict, description="Input slot -> artefact ids.")
    stage: str = Field(description="Stage type that produced the artefact.")
    stage_version: str
    params: dict[str, Any] = Field(default_factory=dict, description="Resolved stage parameters.")
    files: list[FileEntry] = Field(default_factory=list)
    metrics: dict[str, Any] = Field(default_factory=dict, description="Headline numbers (JSON scalars or lists).")
    tags: list[str] = Field(default_factory=list)
    provenance: Provenance

    @classmethod
    def load(cls, directory: Path) -> "Manifest":
        return cls.model_validate_json((Path(directory) / MANIFEST_NAME).read_text())

    def write(self, directory: Path) -> None:
        (Path(directory) / MANIFEST_NAME).write_text(self.model_dump_json(indent=2) + "\n")


def artefact_id(stage: str, stage_version: str, params: dict[str, Any], parents: dict[str, list[str]]) -> str:
    """Deterministic id of a stage instance (DVC-style: hash the inputs before running).

    Args:
        stage: stage type name.
        stage_version: the stage's code version; bump it when the stage's output changes.
        params: fully resolved parameters (defaults filled in), JSON-serialisable.
        parents: input slot -> list of parent artefact ids.

    Returns:
        A 16-hex-digit id.
    """
    payload = json.dumps(
        {"stage": stage, "version": stage_version, "params": params, "parents": parents},
        sort_keys=True,
        separators=(",", ":"),
        default=str,
    )
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def sha256_file(path: Path, chunk: int = 1 << 20) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        while block := handle.read(chunk):
            digest.update(block)
    return digest.hexdigest()


def list_files(directory: Path) -> list[FileEntry]:
    """Hash every file under ``directory`` except the manifest itself."""
    entries = []
    for path in sorted(p for p in Path(directory).rglob("*") if p.is_file()):
        rel = path.relative_to(directory).as_posix()
        if rel == MANIFEST_NAME:
            continue
        entries.append(FileEntry(path=rel, sha256=sha256_file(path), size=path.stat().st_size))
    return entries


def _git_commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent, capture_output=True, text=True, timeout=5
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def library_versions() -> dict[str, str]:
    versions = {}
    for name in _TRACKED_LIBRARIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def make_provenance(duration_s: float) -> Provenance:
    from demoflow import __version__

    return Provenance(
        demoflow_version=__version__,
        git_commit=_git_commit(),
        python=platform.python_version() + f" ({sys.platform})",
        libraries=library_versions(),
        host=socket.gethostname(),
        created_at=datetime.now(timezone.utc).isoformat(timespec="seconds"),
        duration_s=round(duration_s, 3),
    )
