"""Receiving uploaded files: streamed into a private folder under ``DATA_DIR/tmp`` with their
original (sanitized) names, so that reader errors name the user's file; the folder is removed
whatever happens. Validated files are then moved into the content-addressed store."""

from __future__ import annotations

import shutil
import uuid
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path, PurePosixPath
from typing import BinaryIO

from flightid.db.store import BlobStore
from flightid.errors import FlightIdError

CHUNK = 1 << 20


@contextmanager
def scratch(store: BlobStore) -> Iterator[Path]:
    """A fresh folder under ``DATA_DIR/tmp``, deleted on exit."""
    path = store.tmp_dir / uuid.uuid4().hex
    path.mkdir(parents=True)
    try:
        yield path
    finally:
        shutil.rmtree(path, ignore_errors=True)


def safe_relpath(name: str | None, default: str = "upload") -> str:
    """A relative POSIX path without ``..``, absolute parts or empty components."""
    parts = [p for p in PurePosixPath((name or default).replace("\\", "/")).parts
             if p not in ("", ".", "..", "/") and not p.endswith(":")]
    return "/".join(parts) or default


def receive(stream: BinaryIO, dest: Path, max_bytes: int) -> Path:
    """Copy ``stream`` to ``dest``; ``file_too_large`` beyond ``max_bytes``."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    size = 0
    with open(dest, "wb") as out:
        while chunk := stream.read(CHUNK):
            size += len(chunk)
            if size > max_bytes:
                raise FlightIdError("file_too_large", f"upload exceeds the limit of {max_bytes} bytes", file=dest.name)
            out.write(chunk)
    return dest


def extract_zip(archive: Path, dest: Path, max_bytes: int) -> Path:
    """Unpack a campaign zip (no paths outside ``dest``, at most ``max_bytes`` unpacked); returns
    the folder holding the manifest when the zip has one top folder."""
    try:
        zf = zipfile.ZipFile(archive)
    except zipfile.BadZipFile as e:
        raise FlightIdError("bad_archive", f"not a readable zip file ({e})", file=archive.name) from None
    with zf:
        infos = [i for i in zf.infolist() if not i.is_dir() and not i.filename.startswith("__MACOSX/")]
        if sum(i.file_size for i in infos) > max_bytes:
            raise FlightIdError("file_too_large", f"unpacked archive exceeds {max_bytes} bytes", file=archive.name)
        for info in infos:
            with zf.open(info) as src:
                receive(src, dest / safe_relpath(info.filename), max_bytes)
    entries = [p for p in dest.iterdir()]
    return entries[0] if len(entries) == 1 and entries[0].is_dir() else dest
