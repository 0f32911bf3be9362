"""`flightid backup DIR` / `flightid restore DIR`: the service's data directory, copied while the
service runs (SQLite's online backup: a consistent snapshot, writers are not stopped) and
restored into an empty data directory.

A backup has the layout of a data directory (``flightid.db``, ``files/``, ``jobs/``) plus
``backup.json``. The stored files copied are those the snapshot's ``file`` rows name, each checked
against its sha256 while it is copied; job folders of the snapshot's jobs are copied as they are.
Both commands build into a temporary sibling folder and rename it into place at the end, so an
interrupted run leaves no half-written backup or data directory. A PostgreSQL database is backed
up with its own tools (``pg_dump -Fc`` / ``pg_restore``, consistent while the service runs) and the
file store copied beside it: a non-SQLite ``database_url`` is refused with that hint.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from flightid.cli import command
from flightid.errors import FlightIdError

MANIFEST = "backup.json"
FORMAT = "flightid-backup"


@command
def _register_backup(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("backup", help="copy the service's database and stored files into a new folder",
                       description="Online backup of DATA_DIR (the SQLite database with SQLite's backup API, the "
                       "stored files with their sha256 checked, the job folders) into DIR, which must not exist or "
                       "be empty. The service may keep running.")
    p.add_argument("dir", type=Path, help="the new backup folder")
    p.add_argument("--data-dir", default=None, help="the data directory (default FLIGHTID_DATA_DIR or ./flightid-data)")
    p.set_defaults(handler=cmd_backup)
    p = sub.add_parser("restore", help="restore a backup into an empty data directory",
                       description="Check a backup made by 'flightid backup' (integrity_check, every file against its "
                       "sha256) and restore it into DATA_DIR, which must not exist or be empty unless --force. "
                       "Stop the service before restoring over its data directory.")
    p.add_argument("dir", type=Path, help="the backup folder")
    p.add_argument("--data-dir", default=None, help="the data directory (default FLIGHTID_DATA_DIR or ./flightid-data)")
    p.add_argument("--force", action="store_true", help="replace a non-empty data directory")
    p.set_defaults(handler=cmd_restore)


def _data_dir_and_db(data_dir: str | None) -> tuple[Path, Path]:
    """The data directory and its SQLite database; refuses other databases and layouts."""
    from sqlalchemy.engine import make_url

    from flightid.api.settings import Settings
    from flightid.db.check import DB_NAME

    settings = Settings(data_dir=Path(data_dir)) if data_dir else Settings()
    url = make_url(settings.db_url)
    if url.get_backend_name() != "sqlite":
        raise FlightIdError("not_available", f"backup and restore support SQLite only; the database is "
                            f"{url.get_backend_name()}: back it up with its own tool (PostgreSQL: pg_dump -Fc "
                            "DBNAME > flightid.dump, restored with pg_restore) and copy the file store "
                            "(DATA_DIR/files or FLIGHTID_STORE_URL) beside it", field="database_url")
    if settings.store_url:
        raise FlightIdError("not_available", "backup and restore copy DATA_DIR/files; the file store is at "
                            "FLIGHTID_STORE_URL: copy it with its own tools (e.g. aws s3 sync) beside a pg_dump or "
                            "SQLite backup", field="store_url")
    root = settings.data_dir.resolve()
    if url.database is None or Path(url.database).resolve() != root / DB_NAME:
        raise FlightIdError("not_available", f"backup and restore need the database at DATA_DIR/{DB_NAME} "
                            "(database_url names another SQLite file)", field="database_url")
    return root, root / DB_NAME


def _is_empty(path: Path) -> bool:
    return not path.exists() or (path.is_dir() and not any(path.iterdir()))


def _copy_db(src: Path, dest: Path) -> None:
    """SQLite's online backup: a consistent snapshot even while the service writes."""
    import sqlite3

    source = sqlite3.connect(src)
    target = sqlite3.connect(dest)
    try:
        source.backup(target)
        target.execute("PRAGMA journal_mode=DELETE")  # one self-contained file
    finally:
        target.close()
        source.close()


def _copy_files(src_root: Path, dest_root: Path, db: Path) -> tuple[int, int]:
    """Copy the stored files the database at ``db`` names, hashing each copy; returns (files, bytes)."""
    import hashlib
    import shutil

    from flightid.db.check import connect_ro
    from flightid.db.store import CHUNK, BlobStore

    src, dest = BlobStore(src_root), BlobStore(dest_root)
    conn = connect_ro(db)
    try:
        shas = [sha for (sha,) in conn.execute("SELECT sha256 FROM file ORDER BY sha256")]
        job_ids = [i for (i,) in conn.execute("SELECT id FROM job ORDER BY id")]
    finally:
        conn.close()
    total = 0
    for sha in shas:
        if not src.path(sha).is_file():
            raise FlightIdError("damaged_data", f"stored file {sha} has a row but no file in {src_root} (damaged, "
                                "or deleted while the backup ran: run it again)")
        target = dest.path(sha)
        target.parent.mkdir(parents=True, exist_ok=True)
        h = hashlib.sha256()
        with open(src.path(sha), "rb") as fin, open(target, "wb") as fout:
            while chunk := fin.read(CHUNK):
                h.update(chunk)
                fout.write(chunk)
                total += len(chunk)
        if h.hexdigest() != sha:
            raise FlightIdError("damaged_data", f"stored file {sha} in {src_root} does not match its sha256 (damaged)")
    for job_id in job_ids:
        if src.job_dir(job_id).is_dir():
            shutil.copytree(src.job_dir(job_id), dest.job_dir(job_id), symlinks=True)
    return len(shas), total


def _counts(db: Path) -> dict[str, int]:
    from flightid.db.check import connect_ro

    conn = connect_ro(db)
    try:
        tables = [t for (t,) in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table' "
                                             "AND name NOT LIKE 'sqlite_%' ORDER BY name")]
        return {t: conn.execute(f'SELECT count(*) FROM "{t}"').fetchone()[0] for t in tables}
    finally:
        conn.close()


def _put_in_place(built: Path, dest: Path, *, replace: bool) -> None:
    """Rename the finished folder ``built`` to ``dest`` (an empty ``dest`` is removed first; a
    non-empty one only with ``replace``, and only once ``built`` is complete)."""
    import shutil
    import uuid

    if dest.exists() and _is_empty(dest):
        dest.rmdir()
    old = None
    if dest.exists():
        if not replace:
            raise FlightIdError("not_empty", f"{dest} is not empty")
        old = dest.with_name(f".{dest.name}.old-{uuid.uuid4().hex[:8]}")
        dest.rename(old)
    built.rename(dest)
    if old is not None:
        shutil.rmtree(old)


def _sibling(dest: Path, what: str) -> Path:
    import uuid

    dest.parent.mkdir(parents=True, exist_ok=True)
    path = dest.with_name(f".{dest.name}.{what}-{uuid.uuid4().hex[:8]}")
    path.mkdir()
    return path


def cmd_backup(args: argparse.Namespace) -> int:
    import json
    import shutil
    from datetime import UTC, datetime

    from flightid import __version__
    from flightid.db.check import DB_NAME

    data_dir, db = _data_dir_and_db(args.data_dir)
    dest = args.dir.resolve()
    if not db.is_file():
        raise FlightIdError("missing_file", f"no database in {data_dir}: nothing to back up")
    if not _is_empty(dest):
        raise FlightIdError("not_empty", f"backup folder {dest} exists and is not empty")
    if dest == data_dir or dest.is_relative_to(data_dir):
        raise FlightIdError("invalid_request", "the backup folder must be outside the data directory")
    tmp = _sibling(dest, "partial")
    try:
        _copy_db(db, tmp / DB_NAME)
        n_files, n_bytes = _copy_files(data_dir, tmp, tmp / DB_NAME)
        rows = _counts(tmp / DB_NAME)
        doc = {"format": FORMAT, "format_version": 1, "software_version": __version__,
               "created_at": datetime.now(UTC).isoformat(), "data_dir": str(data_dir),
               "database": DB_NAME, "files": n_files, "bytes": n_bytes, "rows": rows}
        (tmp / MANIFEST).write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
        _put_in_place(tmp, dest, replace=False)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    print(f"flightid backup: {sum(rows.values())} rows, {n_files} files ({n_bytes / 1e6:.1f} MB) -> {dest}")
    return 0


def cmd_restore(args: argparse.Namespace) -> int:
    import json
    import shutil

    from flightid.db.check import DB_NAME, check_data_dir

    data_dir, _db = _data_dir_and_db(args.data_dir)
    src = args.dir.resolve()
    try:
        doc = json.loads((src / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise FlightIdError("not_a_backup", f"{src} has no readable {MANIFEST}: not a flightid backup") from None
    if doc.get("format") != FORMAT or not (src / DB_NAME).is_file():
        raise FlightIdError("not_a_backup", f"{src} is not a flightid backup")
    if not _is_empty(data_dir) and not args.force:
        raise FlightIdError("not_empty", f"data directory {data_dir} is not empty: restore refuses to overwrite it "
                            "(stop the service and add --force to replace it)")
    found = check_data_dir(src, hash_files=False).problems(running_ok=True)  # the copy checks the hashes
    if found:
        raise FlightIdError("damaged_backup", f"the backup is damaged ({len(found)} problems), first: {found[0]}")
    tmp = _sibling(data_dir, "restore")
    try:
        _copy_db(src / DB_NAME, tmp / DB_NAME)
        n_files, n_bytes = _copy_files(src, tmp, tmp / DB_NAME)
        _rebase_job_paths(tmp / DB_NAME, str(doc.get("data_dir") or ""), str(data_dir))
        _put_in_place(tmp, data_dir, replace=args.force)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    rows = _counts(data_dir / DB_NAME)
    print(f"flightid restore: {sum(rows.values())} rows, {n_files} files ({n_bytes / 1e6:.1f} MB) -> {data_dir}")
    return 0


def _rebase_job_paths(db: Path, old_root: str, new_root: str) -> None:
    """Job result files are stored with absolute paths: move them to the new data directory."""
    if not old_root or old_root == new_root:
        return
    import sqlite3

    conn = sqlite3.connect(db)
    try:
        with conn:
            conn.execute("UPDATE job SET result_path = ? || substr(result_path, ?) WHERE substr(result_path, 1, ?) = ?",
                         (new_root, len(old_root) + 1, len(old_root), old_root))
    finally:
        conn.close()
