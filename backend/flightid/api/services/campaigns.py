"""Campaigns: create an empty one, upload a whole one (manifest plus files, a zip of the folder,
or one HDF5 file carrying its manifest), list, and the overview the dashboard shows.

An upload is received into its own scratch folder (:mod:`flightid.api.services.uploads`); the
manifest's record files are found there (:func:`_locate`) without linking or moving anything, and
only a fully validated upload is moved into the store."""

from __future__ import annotations

import dataclasses
import zipfile
from collections import Counter
from collections.abc import Sequence
from pathlib import Path, PurePosixPath
from typing import IO, Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session, defer

from flightid.api.deps import AppState
from flightid.api.problems import ApiError
from flightid.api.schemas import (
    CampaignDetail,
    CampaignOut,
    CampaignUploadOut,
    RecordAttach,
    TestPointOverview,
)
from flightid.api.services.jobs import job_out
from flightid.api.services.records import (
    MEDIA_TYPES,
    discard_new,
    record_out,
    record_row,
    store_files,
)
from flightid.api.services.uploads import extract_zip, receive_parts, scratch
from flightid.db import models
from flightid.db.session import read_session
from flightid.db.store import sha256_file
from flightid.errors import FlightIdError
from flightid.io.campaign import Campaign, RecordEntry, check_records, read_manifest, write_campaign
from flightid.io.paths import safe_name
from flightid.io.records import Hdf5Limits, open_hdf5, sniff_format

MANIFEST = "campaign.toml"
EMBEDDED_MANIFEST_ATTR = "campaign.toml"
"""Root attribute of an HDF5 upload that carries the manifest text (single-file campaigns)."""


def campaign_out(row: models.Campaign, n_records: int = 0) -> CampaignOut:
    return CampaignOut(id=row.id, name=row.name, created_at=row.created_at, manifest_sha256=row.manifest_sha256,
                       files=row.files or {}, n_records=n_records)


def get_campaign(session: Session, campaign_id: int) -> models.Campaign:
    row = session.get(models.Campaign, campaign_id)
    if row is None:
        raise ApiError(404, "not_found", f"campaign {campaign_id} does not exist")
    return row


def create_campaign(session: Session, name: str) -> CampaignOut:
    row = models.Campaign(name=name, files={}, summary={})
    session.add(row)
    session.commit()
    return campaign_out(row)


def _summary(campaign: Campaign) -> dict[str, Any]:
    def plain(x: Any) -> Any:
        return dataclasses.asdict(x) if dataclasses.is_dataclass(x) and not isinstance(x, type) else x
    envelope = campaign.aircraft.envelope
    return {"aircraft": {"name": campaign.aircraft.name, "geometry": plain(campaign.aircraft.geometry),
                         "envelope": plain(envelope) if envelope is not None else None},
            "loadings": [plain(v) | {"name": k} if isinstance(plain(v), dict) else {"name": k}
                         for k, v in campaign.loadings.items()],
            "test_points": [plain(tp) for tp in campaign.test_points.values()]}


def _find_manifest(root: Path) -> Path | None:
    if (root / MANIFEST).is_file():
        return root / MANIFEST
    tomls = sorted(root.rglob("*.toml"), key=lambda p: (len(p.parts), str(p)))
    return tomls[0] if tomls else None


def _embedded_manifest(root: Path, files: list[Path], limits: Hdf5Limits) -> Path | None:
    """The manifest inside a lone HDF5 upload (root attribute ``campaign.toml``), written next
    to it in the scratch folder; the file's names in it obey the manifest's path rule."""
    if len(files) != 1 or sniff_format(files[0]) != "hdf5":
        return None
    with open_hdf5(files[0], limits) as h5:
        text = h5.attrs.get(EMBEDDED_MANIFEST_ATTR)
    if text is None:
        raise FlightIdError("missing_manifest", f"an HDF5 campaign needs its manifest in the root attribute "
                            f"{EMBEDDED_MANIFEST_ATTR!r}", file=files[0].name)
    manifest = root / MANIFEST
    manifest.write_text(text.decode() if isinstance(text, bytes) else str(text), encoding="utf-8")
    return manifest


def _locate(campaign: Campaign, uploaded: list[Path]) -> dict[str, Path]:
    """Which upload is each record file of the manifest: the one at its path (``unsafe_path``
    when that path leaves the manifest's folder); else, as browsers send base names, the upload
    of that base name when it is unique; else the lone data file left when one name is missing.
    Only reads the scratch folder: nothing is linked or moved."""
    found: dict[str, Path] = {}
    for entry in campaign.records:
        path = campaign.record_path(entry)
        if path.is_file():
            found[entry.file] = path
    by_name = Counter(p.name for p in uploaded)
    wanted = {e.file for e in campaign.records}
    for rel in sorted(wanted - set(found)):
        base = PurePosixPath(rel).name
        if by_name[base] == 1:
            found[rel] = next(p for p in uploaded if p.name == base)
    missing = wanted - set(found)
    spare = [p for p in uploaded if p.suffix != ".toml" and p.name not in {PurePosixPath(r).name for r in wanted}]
    if len(missing) == 1 and len(spare) == 1:  # a lone data file under another name
        found[missing.pop()] = spare[0]
    return found


def find_same_campaign(session: Session, files: dict[str, str]) -> models.Campaign | None:
    """The stored campaign whose files (campaign path -> sha256) are exactly ``files``."""
    for row in session.scalars(select(models.Campaign).where(models.Campaign.manifest_sha256.in_(set(files.values())))
                               .order_by(models.Campaign.id)):
        if dict(row.files or {}) == files:
            return row
    return None


def _stored(session: Session, files: dict[str, str]) -> CampaignUploadOut | None:
    same = find_same_campaign(session, files)
    if same is None:
        return None
    n = session.scalar(select(func.count()).select_from(models.Record).where(models.Record.campaign_id == same.id))
    return CampaignUploadOut(**campaign_out(same, n or 0).model_dump(), created=False)


def upload_campaign(state: AppState, session: Session, parts: Sequence[tuple[str | None, IO[bytes]]],
                    name: str | None) -> tuple[int, CampaignUploadOut]:
    """Validate a whole campaign (manifest and every record it names) and store it at once:
    (201, the new campaign), or (200, the stored one) when the same files were uploaded before."""
    settings = state.settings
    limit, per_file, limits = settings.max_campaign_bytes, settings.max_upload_bytes, settings.hdf5_limits
    if not parts:
        raise FlightIdError("missing_manifest", "upload the manifest and its files, a zip, or one HDF5 file")
    with scratch(state.store) as tmp:
        inbox = tmp / "in"
        uploaded = receive_parts(parts, inbox, limit)
        if sum(p.stat().st_size for p in uploaded) > limit:
            raise FlightIdError("file_too_large", f"campaign upload exceeds the limit of {limit} bytes")
        root = inbox
        if len(uploaded) == 1 and sniff_format(uploaded[0]) != "hdf5" and zipfile.is_zipfile(uploaded[0]):
            root = extract_zip(uploaded[0], tmp / "zip", settings)
            uploaded = [p for p in root.rglob("*") if p.is_file()]
        for p in uploaded:
            if p.stat().st_size > per_file:
                raise FlightIdError("file_too_large", f"{p.stat().st_size} bytes: over the limit of {per_file} bytes "
                                    "for one file", file=p.relative_to(root).as_posix() if p.is_relative_to(root) else p.name)
        manifest = _find_manifest(root) or _embedded_manifest(root, uploaded, limits)
        if manifest is None:
            raise FlightIdError("missing_manifest", f"no {MANIFEST} among the uploaded files")
        campaign, problems = read_manifest(manifest)
        if campaign is None:
            raise FlightIdError.from_problems(problems)
        campaign.located = _locate(campaign, uploaded)
        readable, record_problems = check_records(campaign, limits=limits)
        if problems := problems + record_problems:  # every problem of the upload in one answer
            raise FlightIdError.from_problems(problems)
        rel_files = {manifest.relative_to(campaign.root).as_posix(): manifest}
        rel_files |= {entry.file: campaign.record_path(entry) for entry in campaign.records}
        digests = {p: sha256_file(p) for p in rel_files.values()}
        wanted = {rel: digests[p][0] for rel, p in rel_files.items()}
        with read_session(state.factory) as reader:  # stored before? then nothing is written
            same = _stored(reader, wanted)
        if same is not None:
            return 200, same
        loaded = [(entry, readable[i]) for i, entry in enumerate(campaign.records, 1)]
        summary = _summary(campaign) | {"manifest": manifest.relative_to(campaign.root).as_posix()}
        paths = {p.resolve(): p for p in rel_files.values()}
        media = [(p, "application/toml" if p == manifest else MEDIA_TYPES[sniff_format(p)]) for p in paths.values()]
        # everything is valid and hashed: the write transaction starts here and only inserts
        same = _stored(session, wanted)  # a concurrent upload of the same files may have won
        if same is not None:
            session.rollback()
            return 200, same
        hashes, created = store_files(session, state.store, media, digests)
        try:
            files = {rel: hashes[paths[p.resolve()]] for rel, p in rel_files.items()}
            row = models.Campaign(name=name or campaign.aircraft.name or manifest.parent.name,
                                  manifest_sha256=files[summary["manifest"]], files=files, summary=summary)
            session.add(row)
            session.flush()
            session.add_all([record_row(rec, files[entry.file], campaign_id=row.id, path=entry.file,
                                        read_options={"mapping": entry.mapping or {}, "units": entry.units or {}})
                             for entry, rec in loaded])
            session.commit()
        except BaseException:
            session.rollback()
            discard_new(state.store, created)
            raise
        return 201, CampaignUploadOut(**campaign_out(row, len(loaded)).model_dump(), created=True)


def list_campaigns(session: Session) -> list[CampaignOut]:
    counts = dict(session.execute(select(models.Record.campaign_id, func.count()).group_by(models.Record.campaign_id)).all())
    return [campaign_out(c, counts.get(c.id, 0)) for c in session.scalars(select(models.Campaign).order_by(models.Campaign.id))]


def campaign_detail(session: Session, campaign_id: int) -> CampaignDetail:
    """The overview: test points with their records and the review state of the newest point
    model per axis, the records, the recent jobs."""
    row = get_campaign(session, campaign_id)
    records = session.scalars(select(models.Record).where(models.Record.campaign_id == campaign_id).order_by(models.Record.id)).all()
    jobs = session.scalars(select(models.Job).options(defer(models.Job.log)).where(models.Job.campaign_id == campaign_id)
                           .order_by(models.Job.id.desc()).limit(50)).all()
    pms = session.execute(select(models.PointModel.id, models.PointModel.test_point, models.PointModel.loading,
                                 models.PointModel.axis, models.PointModel.version, models.PointModel.status)
                          .where(models.PointModel.campaign_id == campaign_id).order_by(models.PointModel.version)).all()
    newest: dict[tuple[str, str, str], Any] = {(p.test_point, p.loading, p.axis): p for p in pms}
    summary = row.summary or {}
    tps = {tp["id"]: TestPointOverview(**{k: tp.get(k) for k in ("id", "alt_ft", "kias", "loading")})
           for tp in summary.get("test_points", [])}
    for rec in records:
        if rec.test_point:
            tps.setdefault(rec.test_point, TestPointOverview(id=rec.test_point)).n_records += 1
    for (tp_id, loading, axis), p in newest.items():
        entry = tps.setdefault(tp_id, TestPointOverview(id=tp_id, loading=loading))
        entry.point_models[axis if loading == entry.loading else f"{axis}@{loading}"] = {
            "id": p.id, "version": p.version, "status": p.status}
    base = campaign_out(row, len(records))
    return CampaignDetail(**base.model_dump(), aircraft=summary.get("aircraft", {}), loadings=summary.get("loadings", []),
                          test_points=list(tps.values()), records=[record_out(r) for r in records],
                          jobs=[job_out(j) for j in jobs], review_counts=dict(Counter(p.status for p in newest.values())))


ATTACHED = "records/attached"
"""Where an attached record's file goes in the campaign's folder."""


def attach_record(state: AppState, session: Session, campaign_id: int, body: RecordAttach) -> CampaignDetail:
    """Put a stored record into the campaign's manifest as a record of ``body.test_point``, so
    the next pipeline job reads it: a new manifest version (its own blob; the old one stays for
    the jobs that used it) and the record's file among the campaign's files under
    ``records/attached/``. Checked as an upload is, before anything changes: the test point is
    the manifest's, the record has the channels its maneuver needs (422 naming them); a record
    of another campaign, or one already in this manifest, is a 409."""
    row = session.scalar(select(models.Campaign).where(models.Campaign.id == campaign_id).with_for_update())
    if row is None:
        raise ApiError(404, "not_found", f"campaign {campaign_id} does not exist")
    rec = session.get(models.Record, body.record_id)
    if rec is None:
        raise ApiError(404, "not_found", f"record {body.record_id} does not exist", field="record_id")
    if rec.campaign_id not in (None, campaign_id):
        raise ApiError(409, "record_in_other_campaign", f"record {rec.id} belongs to campaign {rec.campaign_id}",
                       field="record_id")
    if rec.campaign_id == campaign_id and rec.path is not None:
        raise ApiError(409, "already_attached", f"record {rec.id} is already the manifest's {rec.path!r}",
                       field="record_id")
    files = dict(row.files or {})
    manifest_rel = (row.summary or {}).get("manifest")
    if not manifest_rel or manifest_rel not in files:
        raise ApiError(409, "no_manifest", f"campaign {campaign_id} has no manifest: upload the campaign "
                       "(campaign.toml with its records) first", field="campaign_id")
    file_row = session.get(models.File, rec.file_sha256)
    original = PurePosixPath((file_row.original_name if file_row else None) or f"{rec.name}.csv").name
    rel = f"{ATTACHED}/{rec.file_sha256[:12]}-{safe_name(original, field='record_id')}"
    options = rec.read_options or {}
    entry = RecordEntry(file=rel, test_point=body.test_point, maneuver=body.maneuver, axis=body.axis,
                        excited_input=body.excited_input, name=rec.name,
                        mapping=options.get("mapping") or None, units=options.get("units") or None,
                        extra={"validation": True} if body.validation else {})
    with scratch(state.store) as tmp:
        folder = state.store.materialize({manifest_rel: files[manifest_rel], rel: rec.file_sha256}, tmp / "c")
        campaign, problems = read_manifest(folder / manifest_rel)
        if campaign is None or problems:
            raise ApiError(409, "bad_manifest", f"the stored manifest of campaign {campaign_id} does not read")
        if body.test_point not in campaign.test_points:
            raise ApiError(422, "unknown_test_point", f"test point {body.test_point!r} is not in the manifest "
                           f"(it has {', '.join(campaign.test_points)})", field="test_point")
        if any(e.file == rel and e.name == rec.name for e in campaign.records):
            raise ApiError(409, "already_attached", f"record {rec.id} is already in the manifest as {rel!r}",
                           field="record_id")
        _, problems = check_records(dataclasses.replace(campaign, records=[entry]),
                                    limits=state.settings.hdf5_limits)
        if problems:
            raise FlightIdError.from_problems(problems)
        campaign.records.append(entry)
        manifest = write_campaign(campaign, folder / manifest_rel)
        hashes, created = store_files(session, state.store, [(manifest, "application/toml")])
        try:
            session.flush()  # the new manifest's file row before the campaign refers to it
            files |= {manifest_rel: hashes[manifest], rel: rec.file_sha256}
            row.files, row.manifest_sha256 = files, hashes[manifest]
            row.summary = _summary(campaign) | {"manifest": manifest_rel}
            meta = dict(rec.meta or {}) | campaign.entry_metadata(entry)
            rec.campaign_id, rec.path, rec.meta = campaign_id, rel, meta
            rec.test_point, rec.maneuver, rec.axis = body.test_point, body.maneuver, body.axis
            session.commit()
        except BaseException:
            session.rollback()
            discard_new(state.store, created)
            raise
    return campaign_detail(session, campaign_id)
