"""Content-addressed file store and the persistence steps shared by the API and the jobs.

Files live under ``DATA_DIR/files/ab/cdef...`` (sha256 hex, first two digits as folder). A file is
written under a temporary name in ``DATA_DIR/tmp`` first and only renamed into the store once it
has been validated, so a failed upload leaves nothing behind.
"""

from __future__ import annotations

import hashlib
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from flightid.db import models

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

    def put(self, tmp_path: Path, digest: tuple[str, int] | None = None) -> tuple[str, int]:
        """Move a validated temporary file into the store; returns (sha256, size in bytes), which
        the caller may pass as ``digest`` when it hashed the file already. An identical file
        already stored is kept and the temporary one removed."""
        sha, size = digest or sha256_file(tmp_path)
        dest = self.path(sha)
        if dest.exists():
            tmp_path.unlink()
        else:
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(tmp_path, dest)
        return sha, size

    def materialize(self, files: dict[str, str], dest: Path) -> Path:
        """Lay out stored files under ``dest`` with their campaign-relative names (hard links
        where possible); returns ``dest``."""
        for rel, sha in files.items():
            target = dest / rel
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
