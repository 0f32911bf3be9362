"""The campaign manifest ``campaign.toml``: aircraft, loadings, test points, records, structures.

Format: ``docs/formats.md`` (§7, campaign manifest), plus optional ``[[identification]]`` tables, one
per test point and axis (``longitudinal`` or ``lateral``)::

    [[identification]]
    test_point = "TP3"
    axis = "longitudinal"
    fixed = { Xde = 0.0 }            # parameter -> value held fixed
    eliminated = ["Xq"]              # dropped from the structure
    free = ["Mq", "Mde"]             # identified
    constraints = [                  # each: a parameter and exactly one of `from` or `equation`
      { parameter = "Mu", from = "lss" },                            # value from another analysis
      { parameter = "Zu", equation = { c0 = 0.0, Mw = -0.074 } },   # c0 + sum(c_i * theta_i)
    ]

Constraints are validated here (keys, types) and interpreted by the identification
(``docs/method.md`` §8.3, parameter classes: free, fixed, eliminated, constrained
``theta_dep = c0 + sum(c_i theta_i)``). Loading inertias are ``*_slugft2``; ``*_lbft2``
keys (Table 4 of the paper) are accepted and divided by g = 32.174 ft/s^2. A ``[[record]]`` whose
``file`` is an HDF5 file holding several records selects one with ``name``; keys other than the
known ones are kept in ``RecordEntry.extra`` (``validation = true``, ``kias`` of an off-point
record) and passed on as record metadata. Problems name the manifest file and the field, e.g.
``record[3].file`` (tables counted from 1 in file order).

A record ``file`` is a path relative to the manifest's folder and must stay in it: absolute paths,
``..``, control characters and symlinks leading out are ``unsafe_path`` (:mod:`flightid.io.paths`),
so a manifest cannot make anyone read, say, ``/etc/passwd``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import tomli_w

from flightid import units as U
from flightid.aircraft import Envelope, Geometry, Loading
from flightid.conventions import LBFT2_TO_SLUGFT2
from flightid.errors import FlightIdError, Problem
from flightid.io.paths import inside, safe_name
from flightid.io.records import (
    AXES,
    FREQUENCY_RESPONSE_MANEUVERS,
    IDENTIFICATION_METHODS,
    MANEUVERS,
    Code,
    Hdf5Limits,
    Record,
    atomic_write,
    hdf5_record_names,
    read_csv,
    read_hdf5,
    sniff_format,
)
from flightid.physics.atmosphere import isa, vtas_to_kias

ID_AXES = ("longitudinal", "lateral")

_AXIS_CHANNELS: dict[str, tuple[str, ...]] = {
    "pitch": ("de", "q", "az"), "roll": ("da", "p", "ay"), "yaw": ("dr", "r", "ay"),
    "throttle": ("vtas",), "flaperon": ("df", "q", "az"), "none": (),
}
REQUIRED_CHANNELS: dict[str, dict[str, tuple[str, ...]]] = {
    **{maneuver: _AXIS_CHANNELS for maneuver in ("sweep", "multisine", "doublet", "3211",
                                                 "multistep", "pulse")},
    "lss": {axis: ("vtas", "alpha", "de") for axis in AXES},
    "shss": {axis: ("beta", "da", "dr") for axis in AXES},
    "trim": {axis: () for axis in AXES},
    "other": {axis: () for axis in AXES},
}
"""Channels a record needs, by maneuver and axis; a sweep also needs its ``excited_input``."""

_AIRCRAFT_KEYS = {"name", "wing_area_ft2", "span_ft", "chord_ft", "xref_in", "zref_in", "envelope"}
_ENVELOPE_KEYS = {"kcas_min", "kcas_max", "mach_max", "ceiling_ft", "ground_ft"}
_INERTIAS = ("ixx", "iyy", "izz", "ixz")
_LOADING_KEYS = ({"name", "weight_lb", "xcg_in", "zcg_in", "fuel_lb"}
                 | {f"{i}_slugft2" for i in _INERTIAS} | {f"{i}_lbft2" for i in _INERTIAS})
_TEST_POINT_KEYS = {"id", "alt_ft", "kias", "vtas_ftps", "qbar_psf", "loading"}
_RECORD_KEYS = {"file", "test_point", "maneuver", "axis", "excited_input", "loading", "name",
                "mapping", "units"}
_ID_KEYS = {"test_point", "axis", "fixed", "eliminated", "free", "constraints", "method"}
_CONSTRAINT_KEYS = {"parameter", "from", "equation", "note"}


@dataclass(frozen=True)
class Aircraft:
    """The aircraft of a campaign: its name, reference geometry and, when the manifest gives
    one (``[aircraft.envelope]``), its flight envelope."""

    name: str
    geometry: Geometry
    envelope: Envelope | None = None


@dataclass(frozen=True)
class TestPoint:
    """A flight condition: altitude (ft), indicated airspeed (kt) and the loading flown."""

    __test__ = False  # not a pytest test class

    id: str
    alt_ft: float
    kias: float
    loading: str


@dataclass(frozen=True)
class RecordEntry:
    """One ``[[record]]`` of the manifest; its values win over the record file's metadata."""

    file: str
    test_point: str | None = None
    maneuver: str = "other"
    axis: str = "none"
    excited_input: str | None = None
    loading: str | None = None
    name: str | None = None
    mapping: dict[str, str] | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    units: dict[str, str] | None = None


@dataclass(frozen=True)
class IdentificationSpec:
    """Model structure choices for one test point and axis (``longitudinal`` / ``lateral``)."""

    test_point: str
    axis: str
    fixed: dict[str, float] = field(default_factory=dict)
    eliminated: tuple[str, ...] = ()
    free: tuple[str, ...] = ()
    constraints: tuple[dict[str, Any], ...] = ()
    method: str = "auto"
    """``auto`` (docs/method.md §T8), ``frequency_response``, ``fourier_output_error`` or
    ``output_error``."""

    def to_dict(self) -> dict[str, Any]:
        """The ``[[identification]]`` table (TOML- and JSON-ready)."""
        return {"test_point": self.test_point, "axis": self.axis, "fixed": dict(self.fixed),
                "eliminated": list(self.eliminated), "free": list(self.free),
                "constraints": [dict(c) for c in self.constraints], "method": self.method}


@dataclass
class Campaign:
    """A loaded campaign manifest (docs/formats.md §7); record files are relative to ``root``.

    Made by :func:`load_campaign`; records are read on demand (:meth:`load_record`).

    Parameters
    ----------
    path : Path
        The manifest file.
    root : Path
        Its directory.
    aircraft : Aircraft
        Name and reference geometry.
    loadings : dict of str to Loading
        Loading name -> weight, centre of gravity and inertias.
    test_points : dict of str to TestPoint
        Test point id -> altitude, airspeed and loading flown.
    records : list of RecordEntry
        The ``[[record]]`` tables in file order.
    identification : list of IdentificationSpec, optional
        The ``[[identification]]`` tables: structure choices per test point and axis.
    extra : dict, optional
        Other top-level tables, kept as read.
    located : dict of str to Path, optional
        Record ``file`` -> where it really is when that is not ``root / file`` (an upload whose
        files lost their folders); the caller vouches for those paths.

    Returns
    -------
    Campaign
        The campaign; :meth:`records_for` selects records, :meth:`load_record` reads one.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import flightid as fid
    >>> from flightid.aircraft import HEAVY, Geometry
    >>> from flightid.io.campaign import RecordEntry, TestPoint, write_campaign
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "tp1_trim.csv").write_text("time [s],vtas [ft/s]\\n0.0,600.0\\n0.1,600.2\\n")
    >>> manifest = write_campaign(d / "campaign.toml", aircraft=Geometry(), loadings=[HEAVY],
    ...     test_points=[TestPoint("TP1", 20000.0, 300.0, "heavy")],
    ...     records=[RecordEntry("tp1_trim.csv", "TP1", "trim")])
    >>> campaign = fid.load_campaign(manifest)
    >>> [e.file for e in campaign.records_for(test_point="TP1", maneuver="trim")]
    ['tp1_trim.csv']
    >>> campaign.load_record(campaign.records[0]).metadata["test_point"]
    'TP1'
    """

    path: Path
    root: Path
    aircraft: Aircraft
    loadings: dict[str, Loading]
    test_points: dict[str, TestPoint]
    records: list[RecordEntry]
    identification: list[IdentificationSpec] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    located: dict[str, Path] = field(default_factory=dict)

    def with_identification(self, specs: Iterable[IdentificationSpec]) -> Campaign:
        """A copy in which ``specs`` replace the manifest's tables of the same test point and
        axis (the others stay)."""
        new = list(specs)
        given = {(s.test_point, s.axis) for s in new}
        return replace(self, identification=[s for s in self.identification
                                             if (s.test_point, s.axis) not in given] + new)

    def record_path(self, entry: RecordEntry) -> Path:
        """Where the file of ``entry`` is; ``unsafe_path`` if it would be outside ``root``."""
        if entry.file in self.located:
            return self.located[entry.file]
        index = next((i for i, e in enumerate(self.records, 1) if e is entry), None)
        return inside(self.root, entry.file, file=self.path.name,
                      field=None if index is None else f"record[{index}].file")

    def missing_files(self) -> list[Problem]:
        """A problem for each record file that is not there (or not allowed: ``unsafe_path``)."""
        problems = []
        for i, entry in enumerate(self.records, 1):
            try:
                found = self.record_path(entry).is_file()
            except FlightIdError as err:
                problems += err.problems
                continue
            if not found:
                problems.append(Problem(Code.MISSING_FILE, f"record file {entry.file!r} not found "
                                        "(paths are relative to the manifest's folder)",
                                        file=entry.file, field=f"record[{i}].file"))
        return problems

    def entry_metadata(self, entry: RecordEntry) -> dict[str, str]:
        """Metadata the manifest gives a record: maneuver, axis, test point, loading, extras."""
        meta: dict[str, Any] = {"maneuver": entry.maneuver, "axis": entry.axis}
        tp = self.test_points.get(entry.test_point or "")
        for key, value in (("test_point", entry.test_point), ("excited_input", entry.excited_input),
                           ("loading", entry.loading or (tp.loading if tp else None))):
            if value is not None:
                meta[key] = value
        for key, value in entry.extra.items():
            if isinstance(value, (str, int, float, bool)):
                meta[key] = str(value).lower() if isinstance(value, bool) else str(value)
        return {k: str(v) for k, v in meta.items()}

    def load_record(self, entry: RecordEntry, *, limits: Hdf5Limits | None = None) -> Record:
        """The record of ``entry`` in engine units; manifest metadata wins over the file's;
        ``limits`` bound what an HDF5 file may declare."""
        path = self.record_path(entry)
        meta = self.entry_metadata(entry)
        try:
            if sniff_format(path) == "hdf5":
                names = hdf5_record_names(path, limits) if entry.name is None else []
                if len(names) > 1:
                    raise FlightIdError(Code.BAD_MANIFEST, f"file holds {len(names)} records "
                                        f"({', '.join(names)}); select one with name = ...",
                                        file=path.name, field="name")
                return read_hdf5(path, entry.mapping, entry.units, name=entry.name,
                                 metadata=meta, limits=limits)[0]
            if sniff_format(path) == "mat":
                from flightid.io.matlab import read_mat

                return read_mat(path, entry.mapping, entry.units, name=entry.name, metadata=meta)
            return read_csv(path, entry.mapping, entry.units, name=entry.name, metadata=meta)
        except FlightIdError as err:
            for p in err.problems:  # name the file as the manifest does
                if p.file == path.name:
                    p.file = entry.file
            raise

    def records_for(self, test_point: str | None = None, maneuver: str | None = None,
                    axis: str | None = None) -> list[RecordEntry]:
        return [e for e in self.records
                if (test_point is None or e.test_point == test_point)
                and (maneuver is None or e.maneuver == maneuver)
                and (axis is None or e.axis == axis)]


# --- parsing -----------------------------------------------------------------------------------

class _Parser:
    """Reads manifest tables, collecting every problem instead of stopping at the first."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.problems: list[Problem] = []

    def add(self, code: Code, message: str, where: str) -> None:
        self.problems.append(Problem(code, message, file=self.file, field=where))

    def table(self, value: Any, where: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            self.add(Code.BAD_VALUE, f"expected a table, got {type(value).__name__}", where)
            return {}
        return value

    def tables(self, doc: Mapping[str, Any], key: str) -> list[tuple[str, dict[str, Any]]]:
        value = doc.get(key, [])
        if not isinstance(value, list):
            self.add(Code.BAD_VALUE, f"[[{key}]] must be an array of tables", key)
            return []
        return [(f"{key}[{i}]", t) for i, v in enumerate(value, 1)
                if (t := self.table(v, f"{key}[{i}]"))]

    def unknown(self, table: Mapping[str, Any], allowed: set[str], where: str) -> None:
        for key in table:
            if key not in allowed:
                self.add(Code.UNKNOWN_FIELD, f"unknown key {key!r} (known: "
                         f"{', '.join(sorted(allowed))})", f"{where}.{key}")

    def number(self, table: Mapping[str, Any], key: str, where: str, *, required: bool = True,
               positive: bool = False, nonnegative: bool = False) -> float | None:
        value = table.get(key)
        at = f"{where}.{key}"
        if value is None:
            if required:
                self.add(Code.MISSING_FIELD, f"{key} is required", at)
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
                value):
            self.add(Code.BAD_VALUE, f"{key} must be a finite number, got {value!r}", at)
            return None
        if (positive and value <= 0) or (nonnegative and value < 0):
            self.add(Code.BAD_VALUE, f"{key} must be {'positive' if positive else '>= 0'}, "
                     f"got {value!r}", at)
            return None
        return float(value)

    def string(self, table: Mapping[str, Any], key: str, where: str, *, required: bool = True,
               choices: Sequence[str] | None = None) -> str | None:
        value = table.get(key)
        at = f"{where}.{key}"
        if value is None:
            if required:
                self.add(Code.MISSING_FIELD, f"{key} is required", at)
            return None
        if not isinstance(value, str) or not value.strip():
            self.add(Code.BAD_VALUE, f"{key} must be a non-empty string, got {value!r}", at)
            return None
        if choices is not None and value not in choices:
            self.add(Code.BAD_METADATA, f"{key} {value!r} is not one of {', '.join(choices)}", at)
            return None
        return value

    def str_map(self, table: Mapping[str, Any], key: str, where: str) -> dict[str, str] | None:
        value = table.get(key)
        if value is None:
            return None
        if not isinstance(value, dict) or not all(isinstance(v, str) for v in value.values()):
            self.add(Code.BAD_VALUE, f"{key} must be a table of strings", f"{where}.{key}")
            return None
        return dict(value)

    def names(self, table: Mapping[str, Any], key: str, where: str) -> tuple[str, ...]:
        value = table.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            self.add(Code.BAD_VALUE, f"{key} must be a list of names", f"{where}.{key}")
            return ()
        return tuple(value)


def _parse_aircraft(p: _Parser, doc: Mapping[str, Any]) -> Aircraft | None:
    if "aircraft" not in doc:
        p.add(Code.MISSING_FIELD, "[aircraft] table is required", "aircraft")
        return None
    t = p.table(doc["aircraft"], "aircraft")
    p.unknown(t, _AIRCRAFT_KEYS, "aircraft")
    name = p.string(t, "name", "aircraft", required=False) or "aircraft"
    dims = {k: p.number(t, k, "aircraft", positive=True)
            for k in ("wing_area_ft2", "span_ft", "chord_ft")}
    refs = {k: p.number(t, k, "aircraft", required=False) for k in ("xref_in", "zref_in")}
    if any(v is None for v in dims.values()):
        return None
    given = {k: v for k, v in refs.items() if v is not None}
    envelope = _parse_envelope(p, t["envelope"]) if "envelope" in t else None
    return Aircraft(name, Geometry(name=name, **dims, **given), envelope)  # type: ignore[arg-type]


def _parse_envelope(p: _Parser, value: Any) -> Envelope | None:
    where = "aircraft.envelope"
    t = p.table(value, where)
    p.unknown(t, _ENVELOPE_KEYS, where)
    got = {k: p.number(t, k, where, positive=True, required=k in ("kcas_max", "mach_max", "ceiling_ft"))
           for k in ("kcas_min", "kcas_max", "mach_max", "ceiling_ft")}
    ground = p.number(t, "ground_ft", where, required=False)
    if got["kcas_max"] is None or got["mach_max"] is None or got["ceiling_ft"] is None:
        return None
    if got["kcas_min"] is not None and got["kcas_min"] >= got["kcas_max"]:
        p.add(Code.BAD_VALUE, "kcas_min must be below kcas_max", f"{where}.kcas_min")
        return None
    if ground is not None and ground >= got["ceiling_ft"]:
        p.add(Code.BAD_VALUE, "ground_ft must be below ceiling_ft", f"{where}.ground_ft")
        return None
    return Envelope(kcas_max=got["kcas_max"], mach_max=got["mach_max"], ceiling_ft=got["ceiling_ft"],
                    kcas_min=got["kcas_min"], ground_ft=ground or 0.0)


def _parse_loading(p: _Parser, t: Mapping[str, Any], where: str) -> Loading | None:
    p.unknown(t, _LOADING_KEYS, where)
    name = p.string(t, "name", where)
    values = {k: p.number(t, k, where, positive=k == "weight_lb")
              for k in ("weight_lb", "xcg_in", "zcg_in")}
    fuel = p.number(t, "fuel_lb", where, required=False, nonnegative=True)
    for i in _INERTIAS:
        slug, lb = f"{i}_slugft2", f"{i}_lbft2"
        if slug in t and lb in t:
            p.add(Code.BAD_VALUE, f"give {slug} or {lb}, not both", f"{where}.{slug}")
            values[slug] = None
        elif lb in t:
            v = p.number(t, lb, where, positive=i != "ixz")
            values[slug] = None if v is None else v * LBFT2_TO_SLUGFT2
        else:
            values[slug] = p.number(t, slug, where, positive=i != "ixz")
    if name is None or any(v is None for v in values.values()):
        return None
    return Loading(name=name, fuel_lb=fuel, **values)  # type: ignore[arg-type]


def _parse_record(p: _Parser, t: Mapping[str, Any], where: str) -> RecordEntry | None:
    file = p.string(t, "file", where)
    if file is not None:
        try:
            safe_name(file, file=p.file, field=f"{where}.file")
        except FlightIdError as err:
            p.problems += err.problems
            file = None
    maneuver = p.string(t, "maneuver", where, choices=MANEUVERS)
    axis = p.string(t, "axis", where, required=False, choices=AXES) or "none"
    opt = {k: p.string(t, k, where, required=False)
           for k in ("test_point", "excited_input", "loading", "name")}
    mapping = p.str_map(t, "mapping", where)
    units = p.str_map(t, "units", where)
    for channel, unit in (units or {}).items():
        try:
            U.normalize_unit(unit)
        except FlightIdError as err:
            p.add(Code.UNKNOWN_UNIT, err.problem.message, f"{where}.units.{channel}")
    if file is None or maneuver is None:
        return None
    extra = {k: v for k, v in t.items() if k not in _RECORD_KEYS}
    return RecordEntry(file=file, maneuver=maneuver, axis=axis, mapping=mapping, units=units,
                       extra=extra, **opt)


def _parse_identification(p: _Parser, t: Mapping[str, Any],
                          where: str) -> IdentificationSpec | None:
    p.unknown(t, _ID_KEYS, where)
    tp = p.string(t, "test_point", where)
    axis = p.string(t, "axis", where, choices=ID_AXES)
    fixed: dict[str, float] = {}
    for name, value in p.table(t.get("fixed", {}), f"{where}.fixed").items():
        v = p.number({name: value}, name, f"{where}.fixed")
        if v is not None:
            fixed[name] = v
    eliminated = p.names(t, "eliminated", where)
    free = p.names(t, "free", where)
    groups = {"fixed": set(fixed), "eliminated": set(eliminated), "free": set(free)}
    for a, b in (("fixed", "eliminated"), ("fixed", "free"), ("eliminated", "free")):
        for name in sorted(groups[a] & groups[b]):
            p.add(Code.BAD_VALUE, f"{name} is both {a} and {b}", f"{where}.{b}")
    constraints = []
    raw = t.get("constraints", [])
    if not isinstance(raw, list):
        p.add(Code.BAD_VALUE, "constraints must be a list of tables", f"{where}.constraints")
        raw = []
    for j, c in enumerate(raw, 1):
        at = f"{where}.constraints[{j}]"
        c = p.table(c, at)
        if not c:
            continue
        p.unknown(c, _CONSTRAINT_KEYS, at)
        p.string(c, "parameter", at)
        if ("from" in c) == ("equation" in c):
            p.add(Code.BAD_VALUE, "give exactly one of 'from' or 'equation'", at)
        elif "from" in c:
            p.string(c, "from", at)
        else:
            eq = p.table(c["equation"], f"{at}.equation")
            for name in eq:
                p.number(eq, name, f"{at}.equation")
        constraints.append(dict(c))
    method = p.string(t, "method", where, required=False, choices=IDENTIFICATION_METHODS)
    if tp is None or axis is None:
        return None
    return IdentificationSpec(tp, axis, fixed, eliminated, free, tuple(constraints),
                              method or "auto")


def _parse_identifications(p: _Parser, doc: Mapping[str, Any],
                           point_names: Iterable[Any] | None) -> list[IdentificationSpec]:
    """The ``[[identification]]`` tables of ``doc``: test points must exist (unless
    ``point_names`` is None), one table per test point and axis."""
    names = None if point_names is None else set(point_names)
    identification: list[IdentificationSpec] = []
    seen_id: set[tuple[str, str]] = set()
    for where, t in p.tables(doc, "identification"):
        spec = _parse_identification(p, t, where)
        if spec is None:
            continue
        if names is not None and spec.test_point not in names:
            p.add(Code.UNKNOWN_TEST_POINT, f"test point {spec.test_point!r} is not defined",
                  f"{where}.test_point")
        if (spec.test_point, spec.axis) in seen_id:
            p.add(Code.DUPLICATE_ID, f"{spec.test_point} {spec.axis} given twice", where)
        seen_id.add((spec.test_point, spec.axis))
        identification.append(spec)
    return identification


def identification_specs(tables: Any, test_points: Iterable[str] | None,
                         prefix: str = "") -> list[IdentificationSpec]:
    """``[[identification]]`` tables given outside the manifest (a list of dicts with the
    manifest's keys, e.g. the ``identification`` parameter of a pipeline job), checked exactly
    as the manifest's are, the test points against ``test_points`` (None: not checked); every
    problem is raised at once, its field ``{prefix}identification[i].key`` (counted from 1)."""
    p = _Parser("")
    specs = _parse_identifications(p, {"identification": tables}, test_points)
    if p.problems:
        raise FlightIdError.from_problems([replace(q, file=None, field=f"{prefix}{q.field}")
                                           for q in p.problems])
    return specs


def _parse_doc(doc: Mapping[str, Any], path: Path) -> tuple[Campaign | None, list[Problem]]:
    """Build a campaign from a parsed manifest and list every problem found."""
    p = _Parser(path.name)
    aircraft = _parse_aircraft(p, doc)
    loadings: dict[str, Loading] = {}
    loading_tables = p.tables(doc, "loading")
    point_tables = p.tables(doc, "test_point")
    # names of tables with other problems still resolve references (no cascade of problems)
    loading_names = {t.get("name") for _, t in loading_tables}
    point_names = {t.get("id") for _, t in point_tables}
    for where, t in loading_tables:
        ld = _parse_loading(p, t, where)
        if ld is not None:
            if ld.name in loadings:
                p.add(Code.DUPLICATE_ID, f"loading {ld.name!r} defined twice", f"{where}.name")
            loadings[ld.name] = ld
    test_points: dict[str, TestPoint] = {}
    for where, t in point_tables:
        p.unknown(t, _TEST_POINT_KEYS, where)
        tid = p.string(t, "id", where)
        alt = p.number(t, "alt_ft", where)
        kias = _test_point_kias(p, t, where, alt)
        loading = p.string(t, "loading", where)
        if loading is not None and loading not in loading_names:
            p.add(Code.UNKNOWN_LOADING, f"loading {loading!r} is not defined", f"{where}.loading")
        if tid is not None and tid in test_points:
            p.add(Code.DUPLICATE_ID, f"test point {tid!r} defined twice", f"{where}.id")
        if tid is not None and alt is not None and kias is not None and loading is not None:
            test_points[tid] = TestPoint(tid, alt, kias, loading)
    records: list[RecordEntry] = []
    seen: dict[tuple[str, str | None], str] = {}
    tables = p.tables(doc, "record")
    if "record" not in doc:
        p.add(Code.MISSING_FIELD, "at least one [[record]] is required", "record")
    for where, t in tables:
        entry = _parse_record(p, t, where)
        if isinstance(t.get("test_point"), str) and t["test_point"] not in point_names:
            p.add(Code.UNKNOWN_TEST_POINT, f"test point {t['test_point']!r} is not defined",
                  f"{where}.test_point")
        if isinstance(t.get("loading"), str) and t["loading"] not in loading_names:
            p.add(Code.UNKNOWN_LOADING, f"loading {t['loading']!r} is not defined",
                  f"{where}.loading")
        if entry is None:
            continue
        key = (entry.file, entry.name)
        if key in seen:
            p.add(Code.DUPLICATE_ID, f"same file and name as {seen[key]}", f"{where}.file")
        seen[key] = where
        records.append(entry)
    identification = _parse_identifications(p, doc, point_names)
    extra = {k: v for k, v in doc.items()
             if k not in ("aircraft", "loading", "test_point", "record", "identification")}
    if aircraft is None:
        return None, p.problems
    campaign = Campaign(path, path.parent, aircraft, loadings, test_points, records,
                        identification, extra)
    return campaign, p.problems


def _test_point_kias(p: _Parser, t: Mapping[str, Any], where: str,
                     alt_ft: float | None) -> float | None:
    """``kias`` of a test point, or derived from ``vtas_ftps`` or ``qbar_psf`` and ``alt_ft``
    (ISA, calibrated = indicated airspeed, subsonic): test cards of real flights often give
    those instead. Given together, they must agree within 1 %."""
    kias = p.number(t, "kias", where, positive=True, required=False)
    vtas = p.number(t, "vtas_ftps", where, positive=True, required=False)
    qbar = p.number(t, "qbar_psf", where, positive=True, required=False)
    if kias is None and vtas is None and qbar is None:
        p.add(Code.MISSING_FIELD, "kias is required (or vtas_ftps or qbar_psf, with alt_ft)",
              f"{where}.kias")
        return None
    if alt_ft is None:
        return kias
    atm = isa(alt_ft)
    derived = {"vtas_ftps": vtas,
               "qbar_psf": None if qbar is None else math.sqrt(2.0 * qbar / float(atm.density_slugft3))}
    for key, v in derived.items():
        if v is None:
            continue
        implied = float(vtas_to_kias(v, alt_ft))
        if kias is None:
            kias = implied
        elif abs(implied / kias - 1.0) > 0.01:
            p.add(Code.BAD_VALUE, f"kias {kias:g} disagrees with {key} {t[key]:g} (which gives "
                  f"{implied:.1f} kt at {alt_ft:g} ft)", f"{where}.{key}")
    return kias


def _read_manifest(path: Path, mapping: Mapping[str, str] | None = None,
                   units: Mapping[str, str] | None = None) -> tuple[Campaign | None, list[Problem]]:
    campaign, problems = _parse_manifest(path)
    if campaign is not None and (mapping or units):
        campaign.records = [replace(e, mapping={**(mapping or {}), **(e.mapping or {})} or None,
                                    units={**(units or {}), **(e.units or {})} or None)
                            for e in campaign.records]
    return campaign, problems


def _parse_manifest(path: Path) -> tuple[Campaign | None, list[Problem]]:
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None, [Problem(Code.MISSING_FILE, "manifest not found", file=path.name)]
    except (OSError, UnicodeDecodeError) as e:
        return None, [Problem(Code.UNREADABLE_FILE, f"cannot read manifest: {getattr(e, 'strerror', None) or e}", file=path.name)]
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+)", str(e))
        return None, [Problem(Code.BAD_MANIFEST, f"not valid TOML: {e}", file=path.name,
                              row=int(m.group(1)) if m else None)]
    except RecursionError:  # tomllib parses nested arrays and tables recursively
        return None, [Problem(Code.BAD_MANIFEST, "not usable TOML: nested too deeply", file=path.name)]
    return _parse_doc(doc, path)


def load_campaign(path: str | os.PathLike[str], *, check_files: bool = True,
                  mapping: Mapping[str, str] | None = None,
                  units: Mapping[str, str] | None = None) -> Campaign:
    """Load a campaign manifest ``campaign.toml`` (docs/formats.md §7); every problem at once.

    Parameters
    ----------
    path : str or os.PathLike
        The manifest.
    check_files : bool, default True
        Also check that each record file exists (without reading it; :func:`validate_campaign`
        reads them).
    mapping : dict of str to str, optional
        {file column: channel} for every record; a record's own ``mapping`` wins.
    units : dict of str to str, optional
        {column or channel: unit} for every record; a record's own ``units`` win.

    Returns
    -------
    Campaign
        The loaded manifest.

    Raises
    ------
    FlightIdError
        Carrying every problem of the manifest, each naming the file and field
        (e.g. ``record[3].file``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import flightid as fid
    >>> from flightid.aircraft import HEAVY, Geometry
    >>> from flightid.io.campaign import RecordEntry, TestPoint, write_campaign
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "tp1_trim.csv").write_text("time [s],vtas [ft/s]\\n0.0,600.0\\n0.1,600.2\\n")
    >>> manifest = write_campaign(d / "campaign.toml", aircraft=Geometry(), loadings=[HEAVY],
    ...     test_points=[TestPoint("TP1", 20000.0, 300.0, "heavy")],
    ...     records=[RecordEntry("tp1_trim.csv", "TP1", "trim")])
    >>> campaign = fid.load_campaign(manifest)
    >>> campaign.test_points["TP1"].kias, campaign.loadings["heavy"].weight_lb
    (300.0, 27387.0)
    >>> _ = manifest.write_text(manifest.read_text().replace('"trim"', '"loop"'))
    >>> try:
    ...     fid.load_campaign(manifest)
    ... except fid.FlightIdError as err:
    ...     print(err.problem.field)
    record[1].maneuver
    """
    campaign, problems = _read_manifest(Path(path), mapping, units)
    if campaign is not None and check_files:
        problems += campaign.missing_files()
    if problems or campaign is None:
        raise FlightIdError.from_problems(problems)
    return campaign


def _channel_problems(index: int, entry: RecordEntry, record: Record) -> list[Problem]:
    """The channels the maneuver of ``entry`` needs that ``record`` lacks."""
    where = f"record[{index}]"
    need = list(REQUIRED_CHANNELS[entry.maneuver].get(entry.axis, ()))
    excited = entry.excited_input or record.metadata.get("excited_input")
    if excited:
        need.insert(0, excited)
    elif entry.maneuver in FREQUENCY_RESPONSE_MANEUVERS:
        return [Problem(Code.MISSING_FIELD, f"a {entry.maneuver} needs its excited_input",
                        file=entry.file,
                        field=f"{where}.excited_input")]
    return [Problem(Code.MISSING_CHANNEL, f"a {entry.axis} {entry.maneuver} needs channel {ch!r} "
                    f"(has {', '.join(record.channels)})", file=entry.file, channel=ch,
                    field=where) for ch in dict.fromkeys(need) if ch not in record]


def check_records(campaign: Campaign, *, limits: Hdf5Limits | None = None
                  ) -> tuple[dict[int, Record], list[Problem]]:
    r"""Read every record of ``campaign`` once and judge it: the records that are usable, by
    their position in ``campaign.records`` (from 1), and the problems of all the others at once
    (file missing or outside the manifest's folder, unreadable, a channel its maneuver needs
    absent), so one pass reports everything (docs/formats.md).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from flightid.io.campaign import check_records, load_campaign
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "campaign.toml").write_text(
    ...     '[aircraft]\nname = "x"\nwing_area_ft2 = 300\nspan_ft = 30\nchord_ft = 11\n'
    ...     '[[loading]]\nname = "heavy"\nweight_lb = 20000\n'
    ...     'xcg_in = 300\nzcg_in = 0\nixx_slugft2 = 1\niyy_slugft2 = 1\nizz_slugft2 = 1\nixz_slugft2 = 0\n'
    ...     '[[test_point]]\nid = "TP1"\nalt_ft = 1000\nkias = 200\nloading = "heavy"\n'
    ...     '[[record]]\nfile = "a.csv"\ntest_point = "TP1"\nmaneuver = "doublet"\naxis = "pitch"\n')
    >>> records, problems = check_records(load_campaign(d / "campaign.toml", check_files=False))
    >>> records, [str(p.code) for p in problems]
    ({}, ['missing_file'])
    """
    records: dict[int, Record] = {}
    problems = campaign.missing_files()
    absent = {p.field for p in problems}
    for i, entry in enumerate(campaign.records, 1):
        if f"record[{i}].file" in absent:
            continue
        try:
            record = campaign.load_record(entry, limits=limits)
        except FlightIdError as err:
            problems += err.problems
            continue
        lacking = _channel_problems(i, entry, record)
        problems += lacking
        if not lacking:
            records[i] = record
    return records, problems


def validate_campaign(path: str | os.PathLike[str], *, mapping: Mapping[str, str] | None = None,
                      units: Mapping[str, str] | None = None) -> list[Problem]:
    """Every problem of a campaign at once: manifest, files, unreadable records, channels.

    Unlike :func:`load_campaign` it reads every record and checks that it has the channels its
    maneuver needs (docs/formats.md §6); it returns the problems instead of raising them.

    Parameters
    ----------
    path : str or os.PathLike
        The manifest.
    mapping, units : dict of str to str, optional
        As in :func:`load_campaign`.

    Returns
    -------
    list of Problem
        Empty when the campaign is valid; each problem names its code, file and field.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import flightid as fid
    >>> from flightid.aircraft import HEAVY, Geometry
    >>> from flightid.io.campaign import RecordEntry, TestPoint, write_campaign
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "tp1_trim.csv").write_text("time [s],vtas [ft/s]\\n0.0,600.0\\n0.1,600.2\\n")
    >>> manifest = write_campaign(d / "campaign.toml", aircraft=Geometry(), loadings=[HEAVY],
    ...     test_points=[TestPoint("TP1", 20000.0, 300.0, "heavy")],
    ...     records=[RecordEntry("tp1_trim.csv", "TP1", "trim")])
    >>> fid.validate_campaign(manifest)
    []
    >>> (d / "tp1_trim.csv").unlink()
    >>> [(str(p.code), p.field) for p in fid.validate_campaign(manifest)]
    [('missing_file', 'record[1].file')]
    """
    campaign, problems = _read_manifest(Path(path), mapping, units)
    if campaign is None:
        return problems
    return problems + check_records(campaign)[1]


def read_manifest(path: str | os.PathLike[str], *, mapping: Mapping[str, str] | None = None,
                  units: Mapping[str, str] | None = None) -> tuple[Campaign | None, list[Problem]]:
    """The manifest at ``path`` without its record files, and every problem of the manifest
    itself (None when it cannot be read at all); :func:`load_campaign` raises them instead.
    ``mapping`` and ``units`` as in :func:`load_campaign`."""
    return _read_manifest(Path(path), mapping, units)


# --- writing -----------------------------------------------------------------------------------

def _drop_none(d: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in d.items() if v is not None}


def _values(items: Mapping[str, Any] | Iterable[Any]) -> list[Any]:
    return list(items.values()) if isinstance(items, Mapping) else list(items)


def write_campaign(target: Campaign | str | os.PathLike[str],
                   path: str | os.PathLike[str] | None = None, *,
                   aircraft: Aircraft | Geometry | None = None,
                   loadings: Mapping[str, Loading] | Iterable[Loading] = (),
                   test_points: Mapping[str, TestPoint] | Iterable[TestPoint] = (),
                   records: Iterable[RecordEntry] = (),
                   identification: Iterable[IdentificationSpec] = (),
                   extra: Mapping[str, Any] | None = None) -> Path:
    """Write a manifest atomically and return its path.

    Either ``write_campaign(campaign[, path])`` or ``write_campaign(path, aircraft=Geometry(...),
    loadings=[...], test_points=[...], records=[...], identification=[...])``. The document is
    checked with the reader before it is written (record files are not checked).
    """
    if isinstance(target, Campaign):
        out = Path(path or target.path)
        aircraft, loadings, test_points = target.aircraft, target.loadings, target.test_points
        records, identification = target.records, target.identification
        extra = target.extra if extra is None else extra
    else:
        out = Path(target)
    if aircraft is None:
        raise FlightIdError(Code.MISSING_FIELD, "write_campaign needs the aircraft",
                            field="aircraft")
    geo = aircraft.geometry if isinstance(aircraft, Aircraft) else aircraft
    name = aircraft.name if isinstance(aircraft, Aircraft) else geo.name
    env = aircraft.envelope if isinstance(aircraft, Aircraft) else None
    doc: dict[str, Any] = {
        "aircraft": {"name": name, "wing_area_ft2": geo.wing_area_ft2, "span_ft": geo.span_ft,
                     "chord_ft": geo.chord_ft, "xref_in": geo.xref_in, "zref_in": geo.zref_in,
                     **({"envelope": _drop_none(dataclasses.asdict(env))} if env is not None else {})},
        "loading": [_drop_none({"name": ld.name, "weight_lb": ld.weight_lb, "xcg_in": ld.xcg_in,
                                "zcg_in": ld.zcg_in, "ixx_slugft2": ld.ixx_slugft2,
                                "iyy_slugft2": ld.iyy_slugft2, "izz_slugft2": ld.izz_slugft2,
                                "ixz_slugft2": ld.ixz_slugft2, "fuel_lb": ld.fuel_lb})
                    for ld in _values(loadings)],
        "test_point": [{"id": tp.id, "alt_ft": tp.alt_ft, "kias": tp.kias, "loading": tp.loading}
                       for tp in _values(test_points)],
        "record": [_drop_none({"file": e.file, "test_point": e.test_point, "maneuver": e.maneuver,
                               "axis": e.axis, "excited_input": e.excited_input,
                               "loading": e.loading, "name": e.name, "mapping": e.mapping,
                               "units": e.units, **e.extra})
                   for e in records],
        "identification": [s.to_dict() for s in identification],
        **dict(extra or {}),
    }
    doc = {k: v for k, v in doc.items() if v != []}
    _, problems = _parse_doc(doc, out)
    if problems:
        raise FlightIdError.from_problems(problems)
    text = tomli_w.dumps(doc)
    atomic_write(out, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return out
