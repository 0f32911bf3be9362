"""Consistency of a data directory (or of a backup, which has the same layout): the SQLite
``integrity_check``, every stored file against its ``file`` row (sha256 of the content), files
without a row, rows without a file, records and campaigns naming a file that has no row, and the
jobs left ``running``. Plain :mod:`sqlite3`, read-only: usable on a copy, with no service running.
"""

from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass, field
from pathlib import Path

from flightid.db.store import BlobStore, sha256_file

DB_NAME = "flightid.db"


@dataclass
class StoreCheck:
    """What :func:`check_data_dir` found; ``problems()`` is empty for a sound directory."""

    integrity: str = "ok"
    n_file_rows: int = 0
    n_files: int = 0
    mismatched: list[str] = field(default_factory=list)  # content differs from its sha256
    missing: list[str] = field(default_factory=list)  # a file row without its file
    orphans: list[str] = field(default_factory=list)  # a stored file without its row
    dangling: list[str] = field(default_factory=list)  # a record or campaign naming an unknown sha256
    running_jobs: list[int] = field(default_factory=list)

    def problems(self, *, running_ok: bool = False) -> list[str]:
        out = [] if self.integrity == "ok" else [f"integrity_check: {self.integrity}"]
        for name, items in (("content differs from its sha256", self.mismatched), ("row without file", self.missing),
                            ("file without row", self.orphans), ("names an unknown file", self.dangling)):
            out += [f"{name}: {x}" for x in items]
        if not running_ok:
            out += [f"job {j} is left running" for j in self.running_jobs]
        return out


def connect_ro(db_path: Path) -> sqlite3.Connection:
    return sqlite3.connect(f"file:{db_path}?mode=ro", uri=True)


def check_data_dir(data_dir: Path, *, hash_files: bool = True) -> StoreCheck:
    """Check ``data_dir/flightid.db`` and ``data_dir/files`` against each other."""
    out = StoreCheck()
    store = BlobStore(data_dir)
    conn = connect_ro(data_dir / DB_NAME)
    try:
        rows = conn.execute("PRAGMA integrity_check").fetchall()
        out.integrity = "ok" if rows == [("ok",)] else "; ".join(r[0] for r in rows[:5])
        shas = {sha for (sha,) in conn.execute("SELECT sha256 FROM file")}
        named = {sha for (sha,) in conn.execute("SELECT file_sha256 FROM record")}
        for (files,) in conn.execute("SELECT files FROM campaign"):
            named |= set(json.loads(files or "{}").values())
        named |= {sha for (sha,) in conn.execute("SELECT manifest_sha256 FROM campaign") if sha}
        out.running_jobs = [i for (i,) in conn.execute("SELECT id FROM job WHERE status = 'running' ORDER BY id")]
    finally:
        conn.close()
    out.n_file_rows = len(shas)
    out.dangling = sorted(named - shas)
    on_disk = {p.parent.name + p.name: p for p in (data_dir / "files").glob("??/*") if p.is_file()}
    out.n_files = len(on_disk)
    out.orphans = sorted(set(on_disk) - shas)
    for sha in sorted(shas):
        path = store.path(sha)
        if not path.is_file():
            out.missing.append(sha)
        elif hash_files and sha256_file(path)[0] != sha:
            out.mismatched.append(sha)
    return out
