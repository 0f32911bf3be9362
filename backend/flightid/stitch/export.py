"""Export of the stitched tables (CSV, JSON, HDF5) with provenance, and the reader.

Every format carries the same content: the reference loading, reference altitude, filter time
constant, the derivative table (anchors x :data:`flightid.stitch.tables.TABLE_NAMES`), the trim
table (grid x :data:`flightid.stitch.baseline.TRIM_KEYS`), and ``provenance``: the anchors (test
point, identified loading, model id, reviewer, approval time as given by the point models'
``source``), the trim fits, ``software_version`` (``flightid.__version__``), ``created_at`` (UTC)
and ``input_hashes`` (given by the caller). A SHA-256 ``digest`` of the numbers and names is
stored and checked on reading, so a truncated or edited export raises FlightIdError
``stitch.corrupt_export``. Floats are written in shortest round-trip form (CSV/JSON) or float64
(HDF5): :func:`load_stitched` rebuilds a model whose tables - and so whose simulations - are
bit-identical to the exported one.

Layouts
    JSON   one file (``*.json``): ``{"format": "flightid-stitched", "version": 1, ...}``.
    HDF5   one file (``*.h5``/``*.hdf5``): datasets ``anchor_vtas_ftps``, ``derivatives``,
           ``trim_vtas_ftps``, ``trim``, ``anchor_names``; attributes ``columns``, ``units``,
           ``meta`` (JSON) and ``digest``.
    CSV    a directory: ``derivatives.csv`` and ``trim.csv``, header ``name [unit]``, preceded
           by ``# key: value`` lines (format, table, meta JSON, rows, digest).
Writes are atomic: a temporary file (or directory) beside the target, then ``os.replace``.
"""

from __future__ import annotations

import csv
import datetime as _dt
import hashlib
import io
import json
import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from flightid import __version__
from flightid.aircraft import Loading
from flightid.errors import FlightIdError
from flightid.jsonutil import jsonable
from flightid.stitch.baseline import TRIM_KEYS
from flightid.stitch.model import StitchedModel
from flightid.stitch.tables import TABLE_NAMES, StitchTables, unit_of

FORMAT = "flightid-stitched"
VERSION = 1
_LOADING_FIELDS = ("name", "weight_lb", "xcg_in", "zcg_in", "ixx_slugft2", "iyy_slugft2",
                   "izz_slugft2", "ixz_slugft2", "fuel_lb")


def _digest(t: StitchTables, tau_f_s: float) -> str:
    h = hashlib.sha256()
    for a in (t.anchor_vtas_ftps, t.derivatives, t.trim_vtas_ftps, t.trim):
        h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
    h.update(json.dumps([list(t.anchor_names), list(TABLE_NAMES), list(TRIM_KEYS),
                         [getattr(t.reference, f) for f in _LOADING_FIELDS],
                         t.ref_alt_ft, tau_f_s]).encode())
    return h.hexdigest()


def _meta(model: StitchedModel, input_hashes: Mapping[str, str] | None) -> dict[str, Any]:
    t = model.tables
    prov = dict(jsonable(t.provenance))
    prov.update(software_version=__version__,
                created_at=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
                input_hashes=dict(input_hashes or {}))
    return {"format": FORMAT, "version": VERSION,
            "reference_loading": {f: getattr(t.reference, f) for f in _LOADING_FIELDS},
            "ref_alt_ft": t.ref_alt_ft, "tau_f_s": model.tau_f_s, "provenance": prov}


def _atomic_write(path: Path, write: Any) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _format_of(path: Path, fmt: str | None) -> str:
    if fmt is not None:
        if fmt not in ("csv", "json", "hdf5"):
            raise FlightIdError("stitch.bad_format", f"format {fmt!r} (csv, json or hdf5)",
                                field="format")
        return fmt
    suffix = path.suffix.lower()
    return {".json": "json", ".h5": "hdf5", ".hdf5": "hdf5"}.get(suffix, "csv")


def export_stitched(model: StitchedModel, path: str | os.PathLike[str], fmt: str | None = None,
                    input_hashes: Mapping[str, str] | None = None) -> Path:
    """Write the stitched tables to ``path`` (format from ``fmt`` or the suffix: ``.json``,
    ``.h5``/``.hdf5``, anything else a CSV directory). Returns the path written."""
    p = Path(path)
    kind = _format_of(p, fmt)
    p.parent.mkdir(parents=True, exist_ok=True)
    meta = _meta(model, input_hashes)
    t = model.tables
    digest = _digest(t, model.tau_f_s)
    if kind == "json":
        doc = {**meta, "digest": digest,
               "derivative_table": {
                   "columns": ["test_point", "vtas_ftps", *TABLE_NAMES],
                   "units": ["", "ft/s", *map(unit_of, TABLE_NAMES)],
                   "rows": [[n, float(v), *map(float, r)] for n, v, r in
                            zip(t.anchor_names, t.anchor_vtas_ftps, t.derivatives)]},
               "trim_table": {
                   "columns": ["vtas_ftps", *TRIM_KEYS],
                   "units": ["ft/s", *map(unit_of, TRIM_KEYS)],
                   "rows": [[float(v), *map(float, r)]
                            for v, r in zip(t.trim_vtas_ftps, t.trim)]}}
        text = json.dumps(doc, indent=1, allow_nan=False)
        _atomic_write(p, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    elif kind == "hdf5":
        import h5py

        def write(tmp: Path) -> None:
            with h5py.File(tmp, "w") as f:
                f.attrs["meta"] = json.dumps(meta)
                f.attrs["digest"] = digest
                f.create_dataset("anchor_names", data=np.array(t.anchor_names, dtype="S"))
                f.create_dataset("anchor_vtas_ftps", data=t.anchor_vtas_ftps)
                d = f.create_dataset("derivatives", data=t.derivatives)
                d.attrs["columns"] = json.dumps(list(TABLE_NAMES))
                d.attrs["units"] = json.dumps([unit_of(n) for n in TABLE_NAMES])
                f.create_dataset("trim_vtas_ftps", data=t.trim_vtas_ftps)
                d = f.create_dataset("trim", data=t.trim)
                d.attrs["columns"] = json.dumps(list(TRIM_KEYS))
                d.attrs["units"] = json.dumps([unit_of(n) for n in TRIM_KEYS])
        _atomic_write(p, write)
    else:
        tmpdir = Path(tempfile.mkdtemp(prefix=f".{p.name}.", dir=p.parent))
        try:
            tables = {
                "derivatives": (["test_point", "vtas [ft/s]",
                                 *(f"{n} [{unit_of(n)}]" for n in TABLE_NAMES)],
                                [[n, repr(float(v)), *map(repr, map(float, r))] for n, v, r in
                                 zip(t.anchor_names, t.anchor_vtas_ftps, t.derivatives)]),
                "trim": (["vtas [ft/s]", *(f"{n} [{unit_of(n)}]" for n in TRIM_KEYS)],
                         [[repr(float(v)), *map(repr, map(float, r))]
                          for v, r in zip(t.trim_vtas_ftps, t.trim)]),
            }
            for name, (header, rows) in tables.items():
                buf = io.StringIO()
                buf.write(f"# {FORMAT}: {VERSION}\n# table: {name}\n")
                buf.write(f"# meta: {json.dumps(meta)}\n# rows: {len(rows)}\n")
                buf.write(f"# digest: {digest}\n")
                csv.writer(buf, lineterminator="\n").writerows([header, *rows])
                (tmpdir / f"{name}.csv").write_text(buf.getvalue(), encoding="utf-8")
            old = None
            if p.exists():
                old = p.parent / f".{p.name}.old.{os.getpid()}"
                os.replace(p, old)
            os.replace(tmpdir, p)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        except BaseException:
            shutil.rmtree(tmpdir, ignore_errors=True)
            raise
    return p


def _corrupt(path: Path, why: str) -> FlightIdError:
    return FlightIdError("stitch.corrupt_export", f"cannot read stitched export: {why}",
                         file=str(path))


def _build(meta: Mapping[str, Any], names: list[str], v_a: Any, D: Any, v_t: Any, T: Any,
           digest: str, path: Path) -> StitchedModel:
    try:
        if meta.get("format") != FORMAT or int(meta.get("version", -1)) != VERSION:
            raise _corrupt(path, f"not a {FORMAT} version {VERSION} export")
        lo = dict(meta["reference_loading"])
        fields: dict[str, Any] = {f: lo.get(f) for f in _LOADING_FIELDS}
        reference = Loading(**fields)
        tables = StitchTables(reference=reference, ref_alt_ft=float(meta["ref_alt_ft"]),
                              anchor_names=tuple(names),
                              anchor_vtas_ftps=np.asarray(v_a, dtype=float),
                              derivatives=np.asarray(D, dtype=float).reshape(len(names), -1),
                              trim_vtas_ftps=np.asarray(v_t, dtype=float),
                              trim=np.asarray(T, dtype=float).reshape(np.size(v_t), -1),
                              provenance=dict(meta.get("provenance", {})))
        tau = float(meta["tau_f_s"])
    except FlightIdError as err:
        if err.code == "stitch.corrupt_export":
            raise
        raise _corrupt(path, err.problem.message) from None
    except (KeyError, TypeError, ValueError) as exc:
        raise _corrupt(path, f"bad content ({exc!r})") from None
    if _digest(tables, tau) != digest:
        raise _corrupt(path, "digest mismatch (truncated or edited)")
    return StitchedModel(tables, tau_f_s=tau)


def _read_csv(path: Path, name: str) -> tuple[dict[str, str], list[list[str]]]:
    f = path / f"{name}.csv"
    try:
        text = f.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise _corrupt(f, f"unreadable ({exc.__class__.__name__})") from None
    head: dict[str, str] = {}
    lines = text.splitlines()
    i = 0
    while i < len(lines) and lines[i].startswith("#"):
        key, _, value = lines[i][1:].partition(":")
        head[key.strip()] = value.strip()
        i += 1
    rows = list(csv.reader(lines[i:]))
    if not rows or "rows" not in head or len(rows) - 1 != int(head["rows"] or -1):
        raise _corrupt(f, "row count does not match its header (truncated?)")
    width = len(rows[0])
    for j, r in enumerate(rows):
        if len(r) != width:
            raise FlightIdError("stitch.corrupt_export", f"row has {len(r)} fields, header "
                                f"{width}", file=str(f), row=i + j + 1)
    return head, rows[1:]


def load_stitched(path: str | os.PathLike[str], tau_f_s: float | None = None) -> StitchedModel:
    """Read an export back into a runnable :class:`StitchedModel` (format from the path).

    ``tau_f_s`` overrides the exported filter constant. Raises FlightIdError
    ``stitch.corrupt_export`` for a missing, truncated or inconsistent export.
    """
    p = Path(path)
    if not p.exists():
        raise FlightIdError("stitch.no_export", f"no stitched export at {p}", file=str(p))
    kind = _format_of(p, None) if p.is_file() else "csv"
    if kind == "json":
        try:
            doc = json.loads(p.read_text(encoding="utf-8"))
            dt, tt = doc["derivative_table"], doc["trim_table"]
            if (dt["columns"][2:] != list(TABLE_NAMES) or tt["columns"][1:] != list(TRIM_KEYS)):
                raise _corrupt(p, "table columns differ from this version")
            names = [r[0] for r in dt["rows"]]
            v_a = [r[1] for r in dt["rows"]]
            D = [r[2:] for r in dt["rows"]]
            v_t = [r[0] for r in tt["rows"]]
            T = [r[1:] for r in tt["rows"]]
            meta, digest = doc, doc["digest"]
        except FlightIdError:
            raise
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError,
                IndexError) as exc:
            raise _corrupt(p, f"bad JSON ({exc.__class__.__name__}: {exc})") from None
    elif kind == "hdf5":
        import h5py
        try:
            with h5py.File(p, "r") as f:
                meta = json.loads(f.attrs["meta"])
                digest = str(f.attrs["digest"])
                if json.loads(f["derivatives"].attrs["columns"]) != list(TABLE_NAMES):
                    raise _corrupt(p, "table columns differ from this version")
                names = [n.decode() for n in f["anchor_names"][()]]
                v_a, D = f["anchor_vtas_ftps"][()], f["derivatives"][()]
                v_t, T = f["trim_vtas_ftps"][()], f["trim"][()]
        except FlightIdError:
            raise
        except (OSError, KeyError, ValueError, TypeError, json.JSONDecodeError) as exc:
            raise _corrupt(p, f"bad HDF5 ({exc.__class__.__name__}: {exc})") from None
    else:
        hd, rows_d = _read_csv(p, "derivatives")
        ht, rows_t = _read_csv(p, "trim")
        try:
            meta = json.loads(hd["meta"])
            digest = hd["digest"]
            if ht.get("digest") != digest:
                raise _corrupt(p, "derivatives.csv and trim.csv belong to different exports")
            names = [r[0] for r in rows_d]
            v_a = [float(r[1]) for r in rows_d]
            D = [[float(x) for x in r[2:]] for r in rows_d]
            v_t = [float(r[0]) for r in rows_t]
            T = [[float(x) for x in r[1:]] for r in rows_t]
        except FlightIdError:
            raise
        except (KeyError, ValueError, json.JSONDecodeError) as exc:
            raise _corrupt(p, f"bad CSV ({exc.__class__.__name__}: {exc})") from None
    model = _build(meta, names, v_a, D, v_t, T, digest, p)
    return model if tau_f_s is None else StitchedModel(model.tables, tau_f_s)
