"""Versioned artefacts: typed manifests, a content-addressed store and its SQLite index."""

from demoflow.store.manifest import ARTEFACT_KINDS, FileEntry, Manifest, Provenance, artefact_id
from demoflow.store.store import Artefact, Store

__all__ = ["ARTEFACT_KINDS", "Artefact", "FileEntry", "Manifest", "Provenance", "Store", "artefact_id"]
