"""Index a LeRobot dataset that demoflow did not write (a user's own directory), read-only."""

from __future__ import annotations

import json
import time
from pathlib import Path

from demoflow.store.manifest import Manifest, artefact_id, list_files, make_provenance, sha256_file
from demoflow.store.store import Artefact, Store

IMPORT_STAGE = "import"


def import_dataset(store: Store, root: Path) -> Artefact:
    """Register ``root`` as a dataset artefact; its id changes when its metadata changes."""
    root = Path(root).absolute()
    started = time.perf_counter()
    info_path = root / "meta" / "info.json"
    params = {"root": str(root), "info_sha256": sha256_file(info_path)}
    new_id = artefact_id(IMPORT_STAGE, "1", params, {})
    if (existing := store.get(new_id)) is not None:
        return existing
    info = json.loads(info_path.read_text())
    manifest = Manifest(
        kind="dataset",
        id=new_id,
        stage=IMPORT_STAGE,
        stage_version="1",
        params=params,
        files=list_files(root),
        metrics={"episodes": info.get("total_episodes"), "frames": info.get("total_frames")},
        provenance=make_provenance(time.perf_counter() - started),
    )
    return store.register_external(manifest, root)
