"""The SQLite index of the store: a cache of the manifests, rebuilt whenever it is missing or bad."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import Iterable

from demoflow.store.manifest import Manifest

INDEX_SCHEMA = 1
_DDL = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS artefacts (
    id TEXT PRIMARY KEY, kind TEXT NOT NULL, stage TEXT NOT NULL, path TEXT NOT NULL,
    created_at TEXT NOT NULL, tags TEXT NOT NULL, metrics TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS parents (child TEXT NOT NULL, parent TEXT NOT NULL, PRIMARY KEY (child, parent));
CREATE INDEX IF NOT EXISTS parents_by_parent ON parents (parent);
"""


class IndexRow(tuple):
    """(id, kind, stage, path, created_at, tags, metrics) as read from the index."""

    __slots__ = ()
    fields = ("id", "kind", "stage", "path", "created_at", "tags", "metrics")

    def as_dict(self) -> dict:
        row = dict(zip(self.fields, self))
        row["tags"] = json.loads(row["tags"])
        row["metrics"] = json.loads(row["metrics"])
        return row


class Index:
    """Thin wrapper over one SQLite file in WAL mode.

    Args:
        path: the database file; a missing or corrupt file is recreated empty (the caller then
            reindexes from the manifests).
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.rebuilt = False
        try:
            self._conn = self._open()
        except sqlite3.OperationalError:
            raise  # locked or unreadable, not corrupt: never throw away a database someone is using
        except sqlite3.DatabaseError:  # "file is not a database", "disk image is malformed"
            self._discard()
            self._conn = self._open()
            self.rebuilt = True

    def _open(self) -> sqlite3.Connection:
        fresh = not self.path.exists()
        conn = sqlite3.connect(self.path, timeout=30, isolation_level=None)
        conn.execute("PRAGMA journal_mode=WAL")
        conn.executescript(_DDL)
        version = conn.execute("SELECT value FROM meta WHERE key='schema'").fetchone()
        if version is None:
            conn.execute("INSERT OR REPLACE INTO meta VALUES ('schema', ?)", (str(INDEX_SCHEMA),))
            self.rebuilt = self.rebuilt or fresh
        conn.execute("SELECT count(*) FROM artefacts").fetchone()  # raises on a corrupt file
        return conn

    def _discard(self) -> None:
        for suffix in ("", "-wal", "-shm"):
            Path(str(self.path) + suffix).unlink(missing_ok=True)

    def close(self) -> None:
        self._conn.close()

    def upsert(self, manifest: Manifest, path: Path) -> None:
        with self._conn:
            self._conn.execute("BEGIN IMMEDIATE")
            self._conn.execute(
                "INSERT OR REPLACE INTO artefacts VALUES (?, ?, ?, ?, ?, ?, ?)",
                (
                    manifest.id,
                    manifest.kind,
                    manifest.stage,
                    str(path),
                    manifest.provenance.created_at,
                    json.dumps(manifest.tags),
                    json.dumps(headline(manifest.metrics)),
                ),
            )
            self._conn.execute("DELETE FROM parents WHERE child=?", (manifest.id,))
            self._conn.executemany(
                "INSERT OR IGNORE INTO parents VALUES (?, ?)", [(manifest.id, p) for p in manifest.parents]
            )

    def remove(self, artefact_id: str) -> None:
        with self._conn:
            self._conn.execute("BEGIN IMMEDIATE")
            self._conn.execute("DELETE FROM artefacts WHERE id=?", (artefact_id,))
            self._conn.execute("DELETE FROM parents WHERE child=?", (artefact_id,))

    def replace_all(self, entries: Iterable[tuple[Manifest, Path]]) -> int:
        entries = list(entries)
        with self._conn:
            self._conn.execute("BEGIN IMMEDIATE")
            self._conn.execute("DELETE FROM artefacts")
            self._conn.execute("DELETE FROM parents")
        for manifest, path in entries:
            self.upsert(manifest, path)
        return len(entries)

    def rows(self, kind: str | None = None, tag: str | None = None) -> list[IndexRow]:
        sql, args = "SELECT * FROM artefacts", []
        if kind:
            sql, args = sql + " WHERE kind=?", [kind]
        rows = [IndexRow(r) for r in self._conn.execute(sql + " ORDER BY created_at, id", args)]
        if tag:
            rows = [r for r in rows if tag in json.loads(r[5])]
        return rows

    def get(self, artefact_id: str) -> IndexRow | None:
        row = self._conn.execute("SELECT * FROM artefacts WHERE id=?", (artefact_id,)).fetchone()
        return IndexRow(row) if row else None

    def find_prefix(self, prefix: str) -> list[str]:
        return [r[0] for r in self._conn.execute("SELECT id FROM artefacts WHERE id LIKE ?", (prefix + "%",))]

    def parents_of(self, artefact_id: str) -> list[str]:
        return [r[0] for r in self._conn.execute("SELECT parent FROM parents WHERE child=?", (artefact_id,))]

    def children_of(self, artefact_id: str) -> list[str]:
        return [r[0] for r in self._conn.execute("SELECT child FROM parents WHERE parent=?", (artefact_id,))]


def headline(metrics: dict) -> dict:
    """Keep the scalar metrics (numbers, short strings) for the index; lists stay in the manifest."""
    return {k: v for k, v in metrics.items() if isinstance(v, (int, float, bool)) or (isinstance(v, str) and len(v) < 80)}
