"""The content-addressed artefact store.

Layout under the store home (``.demoflow/`` in the working directory, or ``$DEMOFLOW_HOME``)::

    artefacts/<kind>/<id>/manifest.json   every non-dataset artefact
    external/<id>/manifest.json           datasets imported from a path outside the store
    tmp/<id>/                             a stage being written (invisible until renamed)
    locks/<id>.lock                       held while a stage instance runs
    pipelines/<name>.json                 the artefact ids of a pipeline's last run (kept by gc)
    tags.json                             tag -> artefact id (kept by gc)
    index.sqlite                          cache of the manifests (rebuilt when missing or corrupt)

Dataset artefacts are LeRobot roots under the dataset root (``datasets/`` in the working
directory, or ``$DEMOFLOW_DATASETS``), named ``<label>-<id>``, with ``manifest.json`` inside;
their temporary directories are ``.tmp-<id>`` in the same root so the final rename is atomic.
"""

from __future__ import annotations

import json
import os
import shutil
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from filelock import FileLock, Timeout

from demoflow.errors import NotFoundError, StoreError
from demoflow.store.index import Index
from demoflow.store.manifest import MANIFEST_NAME, Manifest

LOCK_TIMEOUT_S = 6 * 3600  # a concurrent run of the same stage instance may legitimately take hours


@dataclass(frozen=True)
class Artefact:
    """A committed artefact: its manifest and the directory holding its files."""

    manifest: Manifest
    path: Path

    @property
    def id(self) -> str:
        return self.manifest.id

    @property
    def kind(self) -> str:
        return self.manifest.kind


def default_home() -> Path:
    return Path(os.environ.get("DEMOFLOW_HOME", ".demoflow")).absolute()


def default_datasets_root() -> Path:
    return Path(os.environ.get("DEMOFLOW_DATASETS", "datasets")).absolute()


class Store:
    """Artefacts on disk plus their SQLite index.

    Args:
        home: store directory; created if missing.
        datasets_root: where dataset artefacts (LeRobot roots) live.
    """

    def __init__(self, home: Path | None = None, datasets_root: Path | None = None) -> None:
        self.home = Path(home or default_home()).absolute()
        self.datasets_root = Path(datasets_root or default_datasets_root()).absolute()
        for sub in ("artefacts", "external", "tmp", "locks", "pipelines"):
            (self.home / sub).mkdir(parents=True, exist_ok=True)
        self.datasets_root.mkdir(parents=True, exist_ok=True)
        # Opening (and, when missing or corrupt, rebuilding) the index is serialised across
        # processes: two runs starting at once must not both create, judge or rebuild one file.
        with self.lock("index", timeout=120):
            self.index = Index(self.home / "index.sqlite")
            if self.index.rebuilt:
                self.reindex()

    # ----------------------------------------------------------------- paths and locks
    def final_path(self, kind: str, artefact_id: str, label: str = "") -> Path:
        if kind == "dataset":
            return self.datasets_root / (f"{label}-{artefact_id}" if label else artefact_id)
        return self.home / "artefacts" / kind / artefact_id

    def tmp_path(self, kind: str, artefact_id: str) -> Path:
        if kind == "dataset":
            return self.datasets_root / f".tmp-{artefact_id}"
        return self.home / "tmp" / artefact_id

    @contextmanager
    def lock(self, name: str, timeout: float = LOCK_TIMEOUT_S) -> Iterator[None]:
        """Inter-process lock on one name (an artefact id, or 'store' for whole-store work)."""
        lock = FileLock(str(self.home / "locks" / f"{name}.lock"))
        try:
            lock.acquire(timeout=timeout)
        except Timeout:
            raise StoreError(
                f"store lock {name!r} is held by another run", str(self.home), "wait for it or remove a stale lock"
            ) from None
        try:
            yield
        finally:
            lock.release()

    # ----------------------------------------------------------------- lookup
    def get(self, artefact_id: str) -> Artefact | None:
        """The committed artefact with this exact id, or None (checks disk, not only the index)."""
        row = self.index.get(artefact_id)
        if row is not None:
            path = Path(row[3])
            if (path / MANIFEST_NAME).exists() or (self.home / "external" / artefact_id / MANIFEST_NAME).exists():
                return Artefact(self._load_manifest(artefact_id, path), path)
            self.index.remove(artefact_id)  # stale row: the files were removed by hand
        return None

    def _load_manifest(self, artefact_id: str, path: Path) -> Manifest:
        external = self.home / "external" / artefact_id
        try:
            return Manifest.load(external if (external / MANIFEST_NAME).exists() else path)
        except (OSError, ValueError) as exc:
            raise StoreError(f"unreadable manifest for {artefact_id}", str(path), f"run `demoflow store reindex` ({exc})")

    def resolve(self, ref: str) -> Artefact:
        """Find an artefact by id, unique id prefix, tag, or directory path."""
        tags = self.tags()
        if ref in tags:
            ref = tags[ref]
        if (artefact := self.get(ref)) is not None:
            return artefact
        path = Path(ref)
        if path.is_dir() and (path / MANIFEST_NAME).exists():
            manifest = Manifest.load(path)
            if self.get(manifest.id) is None:
                self.index.upsert(manifest, path.absolute())
            return Artefact(manifest, path.absolute())
        matches = self.index.find_prefix(ref) if len(ref) >= 4 else []
        if len(matches) == 1:
            return self.resolve(matches[0])
        if len(matches) > 1:
            raise NotFoundError(f"artefact prefix {ref!r} is ambiguous", ", ".join(matches[:5]), "give more digits")
        raise NotFoundError(f"no artefact {ref!r}", str(self.home), "list artefacts with `demoflow ls`")

    def all(self, kind: str | None = None) -> list[Artefact]:
        return [a for row in self.index.rows(kind) if (a := self.get(row[0])) is not None]

    # ----------------------------------------------------------------- writing
    def commit(self, tmp: Path, manifest: Manifest, label: str = "") -> Artefact:
        """Write the manifest into ``tmp`` and rename it into place atomically."""
        manifest.write(tmp)
        final = self.final_path(manifest.kind, manifest.id, label)
        final.parent.mkdir(parents=True, exist_ok=True)
        if final.exists():  # a --force re-run: swap the new copy in, then drop the old one
            old = tmp.with_name(tmp.name + ".old")
            os.replace(final, old)
            os.replace(tmp, final)
            shutil.rmtree(old)
        else:
            os.replace(tmp, final)
        self.index.upsert(manifest, final)
        return Artefact(manifest, final)

    def register_external(self, manifest: Manifest, root: Path) -> Artefact:
        """Index a dataset that lives outside the store without touching its directory."""
        directory = self.home / "external" / manifest.id
        directory.mkdir(parents=True, exist_ok=True)
        manifest.write(directory)
        self.index.upsert(manifest, root.absolute())
        return Artefact(manifest, root.absolute())

    def delete(self, artefact: Artefact) -> None:
        external = self.home / "external" / artefact.id
        if external.exists():
            shutil.rmtree(external)  # never delete a user's own dataset directory
        elif artefact.path.exists():
            shutil.rmtree(artefact.path)
        self.index.remove(artefact.id)

    # ----------------------------------------------------------------- index maintenance
    def scan_manifests(self) -> Iterator[tuple[Manifest, Path]]:
        for path in sorted((self.home / "artefacts").glob(f"*/*/{MANIFEST_NAME}")):
            yield Manifest.load(path.parent), path.parent
        for path in sorted(self.datasets_root.glob(f"*/{MANIFEST_NAME}")):
            yield Manifest.load(path.parent), path.parent
        for path in sorted((self.home / "external").glob(f"*/{MANIFEST_NAME}")):
            manifest = Manifest.load(path.parent)
            yield manifest, Path(manifest.params.get("root", path.parent))

    def reindex(self) -> int:
        """Rebuild the index from the manifests on disk; returns the number of artefacts."""
        return self.index.replace_all(self.scan_manifests())

    # ----------------------------------------------------------------- references (gc roots)
    def tags(self) -> dict[str, str]:
        path = self.home / "tags.json"
        return json.loads(path.read_text()) if path.exists() else {}

    def tag(self, name: str, artefact_id: str) -> None:
        with self.lock("store"):
            tags = self.tags()
            tags[name] = artefact_id
            _write_json_atomic(self.home / "tags.json", tags)

    def record_pipeline(self, name: str, ids: list[str]) -> None:
        _write_json_atomic(self.home / "pipelines" / f"{name}.json", {"artefacts": sorted(set(ids))})

    def referenced_ids(self) -> set[str]:
        """Ids a pipeline record or a tag refers to, with all their ancestors."""
        roots = set(self.tags().values())
        for record in (self.home / "pipelines").glob("*.json"):
            roots.update(json.loads(record.read_text())["artefacts"])
        keep, stack = set(), list(roots)
        while stack:
            current = stack.pop()
            if current not in keep:
                keep.add(current)
                stack.extend(self.index.parents_of(current))
        return keep

    def garbage(self) -> list[Artefact]:
        keep = self.referenced_ids()
        return [a for a in self.all() if a.id not in keep]

    def clean_tmp(self) -> list[Path]:
        """Remove temporary directories left by killed runs that nobody holds a lock on."""
        removed = []
        for tmp in [*(self.home / "tmp").iterdir(), *self.datasets_root.glob(".tmp-*")]:
            artefact_id = tmp.name.removeprefix(".tmp-").removesuffix(".log")
            try:
                with self.lock(artefact_id, timeout=0):
                    if tmp.is_dir():
                        shutil.rmtree(tmp, ignore_errors=True)
                    else:
                        tmp.unlink(missing_ok=True)
                    removed.append(tmp)
            except StoreError:
                continue
        return removed


def _write_json_atomic(path: Path, payload: dict) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(payload, indent=2, sort_keys=True) + "\n")
    os.replace(tmp, path)
