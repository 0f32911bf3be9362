"""Records: upload (CSV or HDF5, validated before anything is stored), list, channel data
decimated for plotting, delete."""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from numpy.typing import NDArray
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from flightid.api.deps import AppState
from flightid.api.problems import ApiError
from flightid.api.schemas import (
    ChannelSeries,
    ChannelsOut,
    FileOut,
    RecordOut,
    RecordUploadOut,
)
from flightid.api.services.uploads import receive, scratch, upload_name
from flightid.db import models
from flightid.db.store import BlobStore, ensure_file_row, sha256_file
from flightid.errors import FlightIdError
from flightid.io.records import Hdf5Limits, Record, read_records, sniff_format

MEDIA_TYPES = {"hdf5": "application/x-hdf5", "csv": "text/csv", "mat": "application/x-matlab-data"}


def record_out(row: models.Record) -> RecordOut:
    return RecordOut(id=row.id, campaign_id=row.campaign_id, name=row.name, file_sha256=row.file_sha256,
                     path=row.path, test_point=row.test_point, maneuver=row.maneuver, axis=row.axis,
                     metadata=row.meta, channels=row.channels, n_samples=row.n_samples,
                     sample_rate_hz=row.sample_rate_hz, duration_s=row.duration_s, created_at=row.created_at)


def record_row(rec: Record, sha: str, *, campaign_id: int | None, path: str | None,
               read_options: dict[str, Any]) -> models.Record:
    meta = dict(rec.metadata)
    return models.Record(campaign_id=campaign_id, file_sha256=sha, name=rec.name, path=path,
                         test_point=meta.get("test_point"), maneuver=meta.get("maneuver"), axis=meta.get("axis"),
                         meta=meta, channels=dict(rec.units), read_options=read_options,
                         n_samples=rec.n_samples, sample_rate_hz=rec.sample_rate_hz, duration_s=rec.duration_s)


def store_files(session: Session, store: BlobStore, files: list[tuple[Path, str]],
                digests: dict[Path, tuple[str, int]] | None = None
                ) -> tuple[dict[Path, str], set[str]]:
    """Move validated temporary files into the store and add their ``file`` rows; returns
    path -> sha256 and the blobs this call created. Call right before ``commit``;
    :func:`discard_new` undoes it on failure. ``digests`` (path -> (sha256, size), hashed before
    the write transaction) keeps the hashing of large uploads out of the transaction, which
    holds the database's write lock."""
    digests = {path: (digests or {}).get(path) or sha256_file(path) for path, _ in files}
    for path, media_type in files:
        ensure_file_row(session, *digests[path], path.name, media_type)
    created: set[str] = set()
    try:
        for path, _ in files:
            sha, _, new = store.put(path, digests[path])
            if new:
                created.add(sha)
    except BaseException:
        discard_new(store, created)
        raise
    return {path: sha for path, (sha, _) in digests.items()}, created


def discard_new(store: BlobStore, created: set[str]) -> None:
    """Remove the blobs a failed upload created (never one stored before it)."""
    for sha in created:
        store.delete(sha)


def upload_record(state: AppState, session: Session, stream: BinaryIO, filename: str | None, *,
                  mapping: dict[str, str] | None, units: dict[str, str] | None,
                  metadata: dict[str, Any] | None, campaign_id: int | None) -> tuple[int, RecordUploadOut]:
    """Validate and store one uploaded record file; 201 with its records, 200 when the same file
    (same content, same campaign) was stored before."""
    limit = state.settings.max_upload_bytes
    read_options = {"mapping": mapping or {}, "units": units or {}}
    with scratch(state.store) as tmp:
        path = receive(stream, tmp / upload_name(filename, "record.csv"), limit)
        records = read_records(path, mapping=mapping, units=units, max_bytes=limit, metadata=metadata,
                               limits=state.settings.hdf5_limits)
        media_type = MEDIA_TYPES[sniff_format(path)]
        sha, size = sha256_file(path)
        # file work is done: the write transaction starts here
        if campaign_id is not None and session.get(models.Campaign, campaign_id) is None:
            raise ApiError(404, "not_found", f"campaign {campaign_id} does not exist")
        same_campaign = (models.Record.campaign_id.is_(None) if campaign_id is None
                         else models.Record.campaign_id == campaign_id)
        existing = session.scalars(select(models.Record).where(models.Record.file_sha256 == sha, same_campaign)).all()
        if existing and {r.name for r in existing} >= {r.name for r in records}:
            file_row = session.get(models.File, sha)
            session.rollback()
            return 200, RecordUploadOut(file=FileOut.model_validate(file_row), records=[record_out(r) for r in existing], created=False)
        _, created = store_files(session, state.store, [(path, media_type)], {path: (sha, size)})
        try:
            rows = [record_row(r, sha, campaign_id=campaign_id, path=None, read_options=read_options) for r in records]
            session.add_all(rows)
            file_row = session.get(models.File, sha)
            session.commit()
        except BaseException:
            session.rollback()
            discard_new(state.store, created)
            raise
        return 201, RecordUploadOut(file=FileOut.model_validate(file_row), records=[record_out(r) for r in rows], created=True)


def get_record(session: Session, record_id: int) -> models.Record:
    row = session.get(models.Record, record_id)
    if row is None:
        raise ApiError(404, "not_found", f"record {record_id} does not exist")
    return row


def list_records(session: Session, campaign_id: int | None, limit: int, offset: int) -> list[RecordOut]:
    q = select(models.Record).order_by(models.Record.id).limit(limit).offset(offset)
    if campaign_id is not None:
        q = q.where(models.Record.campaign_id == campaign_id)
    return [record_out(r) for r in session.scalars(q)]


@lru_cache(maxsize=32)
def _load(path: str, name: str, mapping: tuple[tuple[str, str], ...], units: tuple[tuple[str, str], ...],
          limits: Hdf5Limits) -> Record:
    """A stored record, read once per process (stored files never change: content-addressed)."""
    recs = read_records(Path(path), mapping=dict(mapping) or None, units=dict(units) or None,
                        max_bytes=1 << 40, name=name, limits=limits)
    if len(recs) != 1:
        raise FlightIdError("missing_record", f"record {name!r} is not found once in its stored file")
    return recs[0]


def load_stored(state: AppState, row: models.Record) -> Record:
    """The stored record of a ``record`` row, read with the mapping and units of its upload."""
    opts = row.read_options or {}
    return _load(str(state.store.read_path(row.file_sha256)), row.name,
                 tuple(sorted((opts.get("mapping") or {}).items())), tuple(sorted((opts.get("units") or {}).items())),
                 state.settings.hdf5_limits)


def decimate(n: int, max_points: int, values: NDArray[np.float64], method: str) -> NDArray[np.intp]:
    """Indices of the samples to plot: all of them when ``n <= max_points``; ``stride`` every
    k-th sample; ``minmax`` the smallest and the largest sample of each of ``max_points // 2``
    equal buckets in time order, so peaks survive (the envelope of the full-rate trace)."""
    if n <= max_points:
        return np.arange(n)
    if method == "stride":
        return np.arange(0, n, math.ceil(n / max_points))
    buckets = max(1, max_points // 2)
    k = math.ceil(n / buckets)
    padded = np.concatenate([values, np.full(buckets * k - n, values[-1])]).reshape(buckets, k)
    base = np.arange(buckets) * k
    pairs = np.sort(np.stack([padded.argmin(1) + base, padded.argmax(1) + base], axis=1), axis=1)
    return np.unique(np.minimum(pairs.ravel(), n - 1))


def channels(state: AppState, session: Session, record_id: int, names: list[str] | None,
             max_points: int, method: str) -> ChannelsOut:
    row = get_record(session, record_id)
    rec = load_stored(state, row)
    wanted = names or list(rec.channels)
    missing = [n for n in wanted if n not in rec.channels]
    if missing:
        raise ApiError(404, "unknown_channel", f"record {row.name!r} has no channel {missing[0]!r}",
                       channel=missing[0], available=sorted(rec.channels))
    out = {}
    for name in wanted:
        values = rec.channels[name]
        idx = decimate(rec.n_samples, max_points, values, method)
        out[name] = ChannelSeries(unit=rec.units.get(name, ""), time_s=rec.time_s[idx].tolist(), values=values[idx].tolist())
    used = "none" if rec.n_samples <= max_points else method
    return ChannelsOut(record_id=record_id, n_samples=rec.n_samples, method=used, max_points=max_points, channels=out)


def delete_record(state: AppState, session: Session, record_id: int) -> None:
    """Delete a record that no campaign and no job uses; its file goes when nothing names it."""
    row = get_record(session, record_id)
    if row.campaign_id is not None:
        raise ApiError(409, "record_in_use", f"record {record_id} belongs to campaign {row.campaign_id}")
    sha = row.file_sha256
    for job in session.execute(select(models.Job.id, models.Job.input_hashes)):
        if sha in (job.input_hashes or {}).values():
            raise ApiError(409, "record_in_use", f"record {record_id} is an input of job {job.id}")
    session.delete(row)
    session.flush()
    others = session.scalar(select(func.count()).select_from(models.Record).where(models.Record.file_sha256 == sha))
    used_by_campaign = any(sha in (c.files or {}).values() for c in session.scalars(select(models.Campaign)))
    remove_file = not others and not used_by_campaign
    if remove_file:
        session.delete(session.get(models.File, sha))
    session.commit()
    if remove_file and session.get(models.File, sha) is None:  # under the write lock: no upload re-adds it meanwhile
        state.store.delete(sha)
    session.rollback()
