"""Content-addressed file store and the persistence steps shared by the API and the jobs.

Files live under ``DATA_DIR/files/ab/cdef...`` (sha256 hex, first two digits as folder). A file is
written under a temporary name in ``DATA_DIR/tmp`` first and only renamed into the store once it
has been validated, so a failed upload leaves nothing behind. The store moves only files of its own
``tmp`` folder and removes only blobs it created: any other path it is given is copied, never
moved or unlinked.

With a store URL (``FLIGHTID_STORE_URL``: any fsspec URL, ``s3://bucket/prefix`` or
``file:///shared/store``) the blobs live there, under the same ``ab/cdef...`` names, shared by the
services and workers of several machines; ``DATA_DIR/files`` is then each machine's read-through
cache. Every read (:meth:`BlobStore.read_path`) checks the content against its sha256, whichever
the backend: a damaged blob is refused (``stored_file_corrupt``), never used.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import stat
import tempfile
import uuid
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from flightid.db import models
from flightid.errors import FlightIdError
from flightid.io.paths import inside

CHUNK = 1 << 20


def corrupt(sha256: str, where: str) -> FlightIdError:
    return FlightIdError("stored_file_corrupt", f"stored file {sha256} in {where} does not match its sha256: "
                         "the file store is damaged (restore the file from a backup)", file=sha256)


@dataclass(frozen=True)
class RemoteBlobs:
    """Blobs under an fsspec URL, named ``ab/cdef...`` below it. ``options`` are the file
    system's (e.g. ``{"endpoint_url": ...}`` for an S3-compatible server; credentials come from
    the usual environment of that file system, e.g. ``AWS_ACCESS_KEY_ID``)."""

    url: str
    options: dict[str, Any] = field(default_factory=dict)

    @cached_property
    def _fs(self) -> tuple[Any, str]:
        from fsspec.core import url_to_fs

        fs, root = url_to_fs(self.url, **self.options)
        return fs, root.rstrip("/")

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k != "_fs"}  # each process opens its own

    @property
    def _local(self) -> bool:
        protocol = self._fs[0].protocol
        return "file" in (protocol if isinstance(protocol, tuple) else (protocol,))

    def key(self, sha256: str) -> str:
        return f"{self._fs[1]}/{sha256[:2]}/{sha256[2:]}"

    def exists(self, sha256: str) -> bool:
        fs = self._fs[0]
        fs.invalidate_cache()  # another machine may have stored it since the last listing
        return bool(fs.exists(self.key(sha256)))

    def upload(self, path: Path, sha256: str) -> None:
        """Store the local file ``path`` as ``sha256`` unless it is there already. On a shared
        file system the copy gets a temporary name first and is renamed: readers never see half
        a file (an object store's PUT is atomic by itself)."""
        if self.exists(sha256):
            return
        fs, key = self._fs[0], self.key(sha256)
        if not self._local:
            fs.put_file(str(path), key)
            return
        fs.makedirs(key.rsplit("/", 1)[0], exist_ok=True)
        tmp = f"{key}.{uuid.uuid4().hex}.tmp"
        try:
            fs.put_file(str(path), tmp)
            fs.mv(tmp, key)
        finally:
            if fs.exists(tmp):
                fs.rm_file(tmp)

    def download(self, sha256: str, dest: Path) -> bool:
        """Copy the blob to the local file ``dest``; False when the store has no such blob."""
        try:
            self._fs[0].get_file(self.key(sha256), str(dest))
        except FileNotFoundError:
            return False
        return True

    def delete(self, sha256: str) -> None:
        try:
            self._fs[0].rm_file(self.key(sha256))
        except FileNotFoundError:
            pass


@dataclass(frozen=True)
class BlobStore:
    """The file store of one data directory: ``DATA_DIR/files``, or ``remote`` with
    ``DATA_DIR/files`` as its local cache."""

    data_dir: Path
    remote: RemoteBlobs | None = None

    @classmethod
    def open(cls, data_dir: Path, url: str | None = None, options: dict[str, Any] | None = None) -> BlobStore:
        """The store of the settings ``data_dir``, ``store_url``, ``store_options``."""
        return cls(Path(data_dir), RemoteBlobs(url, dict(options or {})) if url else None)

    @property
    def where(self) -> str:
        """The store's name in messages (no server path)."""
        return "the file store" if self.remote is None else f"the file store {self.remote.url}"

    @property
    def tmp_dir(self) -> Path:
        return self.data_dir / "tmp"

    def path(self, sha256: str) -> Path:
        return self.data_dir / "files" / sha256[:2] / sha256[2:]

    def job_dir(self, job_id: int) -> Path:
        return self.data_dir / "jobs" / str(job_id)

    def owns(self, path: Path) -> bool:
        """Whether ``path`` is a temporary file of this store: a regular file with no other name
        (no hard link elsewhere), not a symlink, under ``tmp_dir`` with symlinks resolved."""
        try:
            st = os.lstat(path)
            real = Path(path).resolve(strict=True)
        except (OSError, RuntimeError):
            return False
        return stat.S_ISREG(st.st_mode) and st.st_nlink == 1 and real.is_relative_to(self.tmp_dir.resolve())

    def put(self, path: Path, digest: tuple[str, int] | None = None) -> tuple[str, int, bool]:
        """Store a validated file; returns (sha256, size in bytes, whether this call created the
        blob). ``digest`` is (sha256, size) when the caller hashed the file already. A temporary
        file of the store (:meth:`owns`) is moved in (removed when an identical blob is stored
        already); any other file is copied and left untouched."""
        if not self.owns(path):
            self.tmp_dir.mkdir(parents=True, exist_ok=True)
            fd, name = tempfile.mkstemp(dir=self.tmp_dir, suffix=".put")
            try:
                with os.fdopen(fd, "wb") as out, open(path, "rb") as src:
                    shutil.copyfileobj(src, out, CHUNK)
            except BaseException:
                Path(name).unlink(missing_ok=True)
                raise
            path = Path(name)
        sha, size = digest or sha256_file(path)
        dest = self.path(sha)
        dest.parent.mkdir(parents=True, exist_ok=True)
        try:
            os.link(path, dest)  # atomic: never replaces a blob stored meanwhile
            created = True
        except FileExistsError:
            created = False
        except OSError:  # a file system without hard links
            created = not dest.exists()
            if created:
                os.replace(path, dest)
                if self.remote is not None:
                    self.remote.upload(dest, sha)
                return sha, size, created
        path.unlink()
        if created and self.remote is not None:
            self.remote.upload(dest, sha)
        return sha, size, created

    def read_path(self, sha256: str) -> Path:
        """A local file with the content of ``sha256``, checked against it: the stored file, or
        the remote blob fetched into the local cache. ``stored_file_corrupt`` when the content
        does not match, ``stored_file_missing`` when the store has no such blob."""
        local = self.path(sha256)
        if not local.is_file() and self.remote is not None:
            self.tmp_dir.mkdir(parents=True, exist_ok=True)
            tmp = self.tmp_dir / f"{uuid.uuid4().hex}.get"
            try:
                if self.remote.download(sha256, tmp):
                    if sha256_file(tmp)[0] != sha256:
                        raise corrupt(sha256, self.where)
                    local.parent.mkdir(parents=True, exist_ok=True)
                    os.replace(tmp, local)
            finally:
                tmp.unlink(missing_ok=True)
        if not local.is_file():
            raise FlightIdError("stored_file_missing", f"stored file {sha256} is not in {self.where}", file=sha256)
        if sha256_file(local)[0] != sha256:
            raise corrupt(sha256, "the local file store" if self.remote is not None else self.where)
        return local

    def delete(self, sha256: str) -> None:
        """Remove a blob no row names any more (and its cached copy)."""
        self.path(sha256).unlink(missing_ok=True)
        if self.remote is not None:
            self.remote.delete(sha256)

    def materialize(self, files: dict[str, str], dest: Path) -> Path:
        """Lay out stored files under ``dest`` with their campaign-relative names (hard links
        where possible), each checked against its sha256 (:meth:`read_path`); returns ``dest``."""
        for rel, sha in files.items():
            source = self.read_path(sha)
            target = inside(dest, rel)
            target.parent.mkdir(parents=True, exist_ok=True)
            if target.exists():
                target.unlink()
            try:
                os.link(source, target)
            except OSError:
                shutil.copyfile(source, target)
        return dest


def is_sha256(name: str) -> bool:
    return len(name) == 64 and set(name) <= set("0123456789abcdef")


def sha256_file(path: Path) -> tuple[str, int]:
    h = hashlib.sha256()
    size = 0
    with open(path, "rb") as fh:
        while chunk := fh.read(CHUNK):
            h.update(chunk)
            size += len(chunk)
    return h.hexdigest(), size


def ensure_file_row(session: Session, sha256: str, size: int, original_name: str, media_type: str) -> models.File:
    row = session.get(models.File, sha256)
    if row is None:
        row = models.File(sha256=sha256, size=size, original_name=original_name, media_type=media_type)
        session.add(row)
    return row


def etag_of(pm: models.PointModel, last_review_id: int | None) -> str:
    """The ETag of a point model: a hash of (id, version, status, last review id), quoted."""
    raw = f"{pm.id}:{pm.version}:{pm.status}:{last_review_id or 0}".encode()
    return '"' + hashlib.sha256(raw).hexdigest()[:20] + '"'


def store_point_models(session: Session, campaign_id: int, job_id: int | None, results: dict[str, Any]) -> list[models.PointModel]:
    """Store the ``point_models`` of a pipeline result (:meth:`flightid.results.PipelineResult.to_json`),
    one row each (its ``data`` a :class:`flightid.results.PointModel` as JSON), status ``provisional``.

    A point model whose (campaign, test_point, loading, axis) already exists becomes version n+1;
    earlier versions and their reviews are never changed.
    """
    stored = []
    for pm in results.get("point_models", []):
        key = (str(pm["test_point"]), str(pm.get("loading", "")), str(pm["axis"]))
        latest = session.scalar(
            select(func.max(models.PointModel.version)).where(
                models.PointModel.campaign_id == campaign_id,
                models.PointModel.test_point == key[0],
                models.PointModel.loading == key[1],
                models.PointModel.axis == key[2],
            )
        )
        row = models.PointModel(
            campaign_id=campaign_id, test_point=key[0], loading=key[1], axis=key[2],
            version=(latest or 0) + 1, job_id=job_id, data=pm, status="provisional", j_ave=_number(pm.get("j_ave")),
        )
        session.add(row)
        session.flush()
        row.etag = etag_of(row, None)
        stored.append(row)
    return stored


def _number(value: Any) -> float | None:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def store_stitched(session: Session, campaign_id: int, job_id: int | None, stitched: dict[str, Any], point_model_ids: list[int]) -> models.StitchedModel:
    row = models.StitchedModel(campaign_id=campaign_id, job_id=job_id, data=stitched, point_model_ids=point_model_ids)
    session.add(row)
    session.flush()
    return row


def sweep_orphans(session: Session, store: BlobStore) -> list[str]:
    """Remove the stored files no ``file`` row names (a crash between moving an upload in and its
    commit, or between a delete's commit and its unlink); returns their sha256. Only names the
    store gives (``ab/`` + 62 hex digits) are considered. Run at start-up, before any upload.
    With a store URL only the local cache is swept: the shared store may hold the blob of another
    service's upload between its move and its commit."""
    known = set(session.scalars(select(models.File.sha256)))
    removed = []
    for path in sorted((store.data_dir / "files").glob("??/*")):
        sha = path.parent.name + path.name
        if is_sha256(sha) and sha not in known and path.is_file():
            path.unlink()
            removed.append(sha)
    return removed
