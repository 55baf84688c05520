import sqlite3
from pathlib import Path

import pytest

import tests.stage_fixtures  # noqa: F401
from demoflow.errors import NotFoundError
from demoflow.pipeline.runner import run_instance
from demoflow.stages.base import STAGES
from demoflow.store import Store


def _make(store: Store, text: str = "hello", seed: int = 0, inputs=None):
    spec = STAGES.get("tiny-write" if not inputs else "tiny-follow")
    return run_instance(store, spec, spec.params(text=text, seed=seed), inputs or {}).artefact


def test_commit_writes_manifest_files_and_index(store: Store):
    artefact = _make(store)
    assert (artefact.path / "manifest.json").exists()
    assert artefact.path == store.home / "artefacts" / "report" / artefact.id
    manifest = artefact.manifest
    assert [f.path for f in manifest.files] == ["part-000.txt", "stage.log"]
    assert manifest.metrics == {"chunks": 1, "seed": 0}
    assert manifest.provenance.libraries["torch"] != ""
    assert store.index.get(artefact.id)[1] == "report"
    assert not any((store.home / "tmp").iterdir())


def test_resolve_by_prefix_tag_and_path(store: Store):
    artefact = _make(store)
    assert store.resolve(artefact.id[:6]).id == artefact.id
    store.tag("best", artefact.id)
    assert store.resolve("best").id == artefact.id
    assert store.resolve(str(artefact.path)).id == artefact.id
    with pytest.raises(NotFoundError, match="no artefact"):
        store.resolve("ffffffffffff")


def test_reindex_after_deleting_or_corrupting_the_index(store_dirs):
    home, datasets = store_dirs
    store = Store(home, datasets)
    first, second = _make(store, "a"), _make(store, "b")
    child = _make(store, "c", inputs={"source": [first]})
    store.index.close()
    (home / "index.sqlite").unlink()
    for suffix in ("-wal", "-shm"):
        Path(str(home / "index.sqlite") + suffix).unlink(missing_ok=True)
    rebuilt = Store(home, datasets)
    assert {a.id for a in rebuilt.all()} == {first.id, second.id, child.id}
    assert rebuilt.index.parents_of(child.id) == [first.id]
    rebuilt.index.close()
    (home / "index.sqlite").write_bytes(b"this is not a database" * 100)
    for suffix in ("-wal", "-shm"):
        Path(str(home / "index.sqlite") + suffix).unlink(missing_ok=True)
    again = Store(home, datasets)
    assert {a.id for a in again.all()} == {first.id, second.id, child.id}
    assert sqlite3.connect(home / "index.sqlite").execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_garbage_keeps_tagged_and_recorded_artefacts_with_ancestors(store: Store):
    kept_parent = _make(store, "p")
    kept_child = _make(store, "c", inputs={"source": [kept_parent]})
    tagged = _make(store, "t")
    orphan = _make(store, "o")
    store.record_pipeline("demo", [kept_child.id])
    store.tag("keep", tagged.id)
    assert [a.id for a in store.garbage()] == [orphan.id]
    store.delete(orphan)
    assert not orphan.path.exists() and store.get(orphan.id) is None


def test_stale_index_row_is_dropped_when_files_vanish(store: Store):
    import shutil

    artefact = _make(store)
    shutil.rmtree(artefact.path)
    assert store.get(artefact.id) is None
    assert store.index.get(artefact.id) is None


WRITER = """
import sys
import tests.stage_fixtures
from demoflow.pipeline.runner import run_instance
from demoflow.stages.base import STAGES
from demoflow.store import Store
store = Store(sys.argv[1], sys.argv[2])
spec = STAGES.get("tiny-write")
print(run_instance(store, spec, spec.params(text=sys.argv[3]), {}).artefact.id)
"""


def test_many_processes_opening_a_fresh_store_at_once(tmp_path):
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[2]
    home, datasets = tmp_path / "home", tmp_path / "datasets"
    procs = [
        subprocess.Popen([sys.executable, "-c", WRITER, str(home), str(datasets), f"t{k}"], cwd=root,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        for k in range(6)
    ]
    outputs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0] * 6, [e.decode()[-1500:] for _, e in outputs]
    ids = {o.decode().split()[-1] for o, _ in outputs}
    assert len(ids) == 6
    assert {a.id for a in Store(home, datasets).all()} == ids
