"""Content-addressed file store and the persistence steps shared by the API and the jobs.

Files live under ``DATA_DIR/files/ab/cdef...`` (sha256 hex, first two digits as folder). A file is
written under a temporary name in ``DATA_DIR/tmp`` first and only renamed into the store once it
has been validated, so a failed upload leaves nothing behind. The store moves only files of its own
``tmp`` folder and removes only blobs it created: any other path it is given is copied, never
moved or unlinked.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import stat
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from flightid.db import models
from flightid.io.paths import inside

CHUNK = 1 << 20


@dataclass(frozen=True)
class BlobStore:
    """The file store of one data directory."""

    data_dir: Path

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
                return sha, size, created
        path.unlink()
        return sha, size, created

    def materialize(self, files: dict[str, str], dest: Path) -> Path:
        """Lay out stored files under ``dest`` with their campaign-relative names (hard links
        where possible); returns ``dest``."""
        for rel, sha in files.items():
            target = inside(dest, rel)
            target.parent.mkdir(parents=True, exist_ok=True)
            if target.exists():
                target.unlink()
            try:
                os.link(self.path(sha), target)
            except OSError:
                shutil.copyfile(self.path(sha), target)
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
    """Store the ``point_models`` of a pipeline result, one row each, status ``provisional``.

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
    store gives (``ab/`` + 62 hex digits) are considered. Run at start-up, before any upload."""
    known = set(session.scalars(select(models.File.sha256)))
    removed = []
    for path in sorted((store.data_dir / "files").glob("??/*")):
        sha = path.parent.name + path.name
        if is_sha256(sha) and sha not in known and path.is_file():
            path.unlink()
            removed.append(sha)
    return removed
