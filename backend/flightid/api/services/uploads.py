"""Receiving uploaded files: streamed into a private scratch folder under ``DATA_DIR/tmp`` under
the client's own names, so that reader errors name the user's file; the folder is removed whatever
happens. Validated files are then moved into the content-addressed store.

Every client name (multipart filename, zip member) passes :func:`flightid.io.paths.inside` against
the scratch folder first: an unsafe one refuses the whole upload (``unsafe_path``), none is
rewritten. Nothing is written outside the scratch folder, nothing is ever overwritten, and zip
members are checked (count, sizes, compression ratio) before a byte is unpacked.
"""

from __future__ import annotations

import re
import shutil
import stat
import uuid
import zipfile
import zlib
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path, PurePosixPath
from typing import IO

from flightid.api.settings import Settings
from flightid.db.store import BlobStore
from flightid.errors import FlightIdError
from flightid.io.paths import inside, safe_name

CHUNK = 1 << 20
RATIO_FLOOR = 1 << 20
"""Unpacked size (bytes) below which a zip member's or the whole zip's ratio is not checked."""


def _scrub(text: str | None, prefixes: tuple[str, ...]) -> str | None:
    """``text`` with every path under one of ``prefixes`` cut to its last part."""
    if not text:
        return text
    for prefix in prefixes:
        text = re.sub(re.escape(prefix) + r"[^\s'\"]*", lambda m: PurePosixPath(m.group()).name or "DATA_DIR", text)
    return text


@contextmanager
def scratch(store: BlobStore) -> Iterator[Path]:
    """A fresh folder under ``DATA_DIR/tmp``, deleted on exit. A :class:`FlightIdError` leaving
    it names files by their own name only, never by a path of the server's data directory."""
    path = store.tmp_dir / uuid.uuid4().hex
    path.mkdir(parents=True)
    try:
        yield path
    except FlightIdError as err:
        prefixes = tuple(sorted({str(d) for d in (store.data_dir, store.data_dir.resolve()) if d.is_absolute()},
                                key=len, reverse=True))
        for p in err.problems:
            p.message, p.file = _scrub(p.message, prefixes) or "", _scrub(p.file, prefixes)
        raise FlightIdError.from_problems(err.problems) from None
    finally:
        shutil.rmtree(path, ignore_errors=True)


def upload_name(filename: str | None, default: str) -> str:
    """The base name to keep a lone uploaded file under: the client's name (its folders
    dropped) when it passes the path rule, ``default`` when it sent none; else ``unsafe_path``."""
    return PurePosixPath(safe_name(filename)).name if filename else default


def receive(stream: IO[bytes], dest: Path, max_bytes: int, *, name: str | None = None) -> Path:
    """Copy ``stream`` to the new file ``dest`` (never over an existing one: ``duplicate_file``);
    ``file_too_large`` beyond ``max_bytes``. ``name`` is the client's name for messages."""
    name = name or dest.name
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        out = open(dest, "xb")
    except OSError:  # the name, or a folder of it, is another uploaded file's
        raise FlightIdError("duplicate_file", "two uploaded files have this name (or one is the "
                            "folder of another)", file=name) from None
    size = 0
    with out:
        while chunk := stream.read(CHUNK):
            size += len(chunk)
            if size > max_bytes:
                raise FlightIdError("file_too_large", f"upload exceeds the limit of {max_bytes} bytes", file=name)
            out.write(chunk)
    return dest


def receive_parts(parts: Sequence[tuple[str | None, IO[bytes]]], dest: Path, max_bytes: int) -> list[Path]:
    """The multipart files of a campaign upload under ``dest`` by their client names (folders
    kept, unnamed parts ``part<i>``); every name is checked before any file is written."""
    names = [fname if fname else f"part{i}" for i, (fname, _) in enumerate(parts)]
    paths = [inside(dest, n) for n in names]
    return [receive(stream, path, max_bytes, name=n) for path, n, (_, stream) in zip(paths, names, parts, strict=True)]


def _zip_error(reason: str, archive: Path, file: str | None = None) -> FlightIdError:
    return FlightIdError("bad_archive", reason, file=file or archive.name)


def _declared_entries(archive: Path) -> int | None:
    """The entry count the zip's end record declares, read before ``ZipFile`` builds one object
    per entry (a crafted directory of millions of entries would take gigabytes)."""
    try:
        with open(archive, "rb") as fh:
            end = zipfile._EndRecData(fh)  # type: ignore[attr-defined]  # the stdlib's own parser
        return None if end is None else int(end[zipfile._ECD_ENTRIES_TOTAL])  # type: ignore[attr-defined]
    except (OSError, AttributeError, IndexError, ValueError):
        return None


def check_zip(zf: zipfile.ZipFile, archive: Path, settings: Settings) -> list[zipfile.ZipInfo]:
    """The file members of ``zf`` once they all pass, judged from the zip's directory alone:
    ``too_many_entries``, ``unsafe_path`` names and symbolic links, ``duplicate_file``, ``bad_archive`` (encrypted,
    empty), ``file_too_large`` (a member over ``max_upload_bytes``, all over
    ``max_campaign_bytes``, or unpacking more than ``max_zip_ratio`` times its packed size)."""
    infos = [i for i in zf.infolist() if not i.filename.startswith("__MACOSX/")]
    if len(infos) > settings.max_zip_members:
        raise FlightIdError("too_many_entries", f"the zip holds {len(infos)} entries, the limit is "
                            f"{settings.max_zip_members}", file=archive.name)
    seen: dict[str, str] = {}
    for info in infos:
        rel = safe_name(info.filename)
        if stat.S_ISLNK(info.external_attr >> 16):  # unpacked it would be a file holding a path
            raise FlightIdError("unsafe_path", "symbolic links are not allowed in a campaign zip",
                                file=info.filename)
        if not info.is_dir() and rel in seen.values():
            raise FlightIdError("duplicate_file", "the zip holds this name twice", file=info.filename)
        seen[info.filename] = rel
    files = [i for i in infos if not i.is_dir()]
    if not files:
        raise _zip_error("the zip holds no file", archive)
    one_top = len({rel.split("/")[0] for rel in seen.values()}) == 1 and all("/" in seen[i.filename] for i in files)

    def shown(info: zipfile.ZipInfo) -> str:  # as the campaign names it: the one top folder dropped
        return seen[info.filename].split("/", 1)[1] if one_top else seen[info.filename]
    total = packed = 0
    for info in files:
        if info.flag_bits & 0x1:
            raise _zip_error("encrypted zip members are not supported", archive, file=info.filename)
        if info.file_size > settings.max_upload_bytes:
            raise FlightIdError("file_too_large", f"{info.file_size} bytes unpacked: over the limit of "
                                f"{settings.max_upload_bytes} bytes for one file", file=shown(info))
        ratio = info.file_size / max(info.compress_size, 1)
        if info.file_size > RATIO_FLOOR and ratio > settings.max_zip_ratio:
            raise FlightIdError("file_too_large", f"unpacks {ratio:.0f} times its packed size (limit "
                                f"{settings.max_zip_ratio:g}): refused as a zip bomb", file=shown(info))
        total, packed = total + info.file_size, packed + info.compress_size
    if total > settings.max_campaign_bytes:
        raise FlightIdError("file_too_large", f"unpacked archive exceeds {settings.max_campaign_bytes} bytes",
                            file=archive.name)
    if total > RATIO_FLOOR and total / max(packed, 1) > settings.max_zip_ratio:
        raise FlightIdError("file_too_large", f"unpacks {total / max(packed, 1):.0f} times its packed size "
                            f"(limit {settings.max_zip_ratio:g}): refused as a zip bomb", file=archive.name)
    return files


def extract_zip(archive: Path, dest: Path, settings: Settings) -> Path:
    """Unpack a campaign zip into ``dest`` once :func:`check_zip` passed (no member written
    beyond its declared size, which ``zipfile`` holds it to); returns the folder holding the manifest when the zip has one top
    folder. A damaged zip is ``bad_archive``."""
    declared = _declared_entries(archive)
    if declared is not None and declared > settings.max_zip_members:
        raise FlightIdError("too_many_entries", f"the zip declares {declared} entries, the limit is "
                            f"{settings.max_zip_members}", file=archive.name)
    try:
        with zipfile.ZipFile(archive) as zf:
            for info in check_zip(zf, archive, settings):
                with zf.open(info) as src:
                    receive(src, inside(dest, info.filename), info.file_size, name=info.filename)
    except (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, RuntimeError, ValueError) as e:
        raise _zip_error(f"not a readable zip file ({e})", archive) from None
    entries = list(dest.iterdir())
    return entries[0] if len(entries) == 1 and entries[0].is_dir() else dest
