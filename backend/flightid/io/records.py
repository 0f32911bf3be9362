"""Flight records: the :class:`Record` type, CSV and HDF5 reading and writing, validation.

Implements ``docs/formats.md`` (§4 CSV and §5 HDF5). Every reader converts channels into
engine units (:mod:`flightid.units`) and rejects bad input with a :class:`FlightIdError` whose
``code`` is one of :class:`Code` and whose place names the file, the row (1-based line number of
a CSV file, 1-based sample number in HDF5), the column and the channel. No other exception
escapes a reader. Writers are atomic (temporary file in the target directory, then
``os.replace``) and write floats ``repr``-exact, so CSV -> HDF5 -> CSV is bit-exact.
"""

from __future__ import annotations

import csv
import math
import os
import re
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flightid import units as U
from flightid.errors import FlightIdError
from flightid.io.paths import UNSAFE_PATH

FORMAT_VERSION = "1"
"""Value of the ``flightid-record`` marker (CSV comment, HDF5 root attribute)."""
DEFAULT_MAX_BYTES = 200 * 1024 * 1024
JITTER_TOL = 0.01
"""Accepted deviation of one sample step from the mean step, as a fraction of the step."""
MANEUVERS = ("sweep", "multisine", "doublet", "3211", "multistep", "pulse", "lss", "shss", "trim",
             "other")
"""Maneuver vocabulary (``docs/formats.md``). ``3211`` is the 3-2-1-1; ``multistep`` any other
multistep. Sweeps and multisines feed the frequency-response path; every other excitation the
transient path."""
FREQUENCY_RESPONSE_MANEUVERS = ("sweep", "multisine")
TRANSIENT_MANEUVERS = ("doublet", "3211", "multistep", "pulse")
"""Excitations of the transient path; a sweep or multisine shorter than
``SHORT_FOR_METHOD_S["sweep"]`` joins them."""
IDENTIFICATION_METHODS = ("auto", "frequency_response", "fourier_output_error", "output_error")
"""``method`` of an ``[[identification]]`` table (docs/method.md §T8)."""
AXES = ("pitch", "roll", "yaw", "throttle", "flaperon", "none")
SHORT_FOR_METHOD_S: dict[str, float] = {
    "sweep": 20.0, "multisine": 20.0, "doublet": 3.0, "3211": 5.0, "multistep": 5.0, "pulse": 2.0,
    "lss": 10.0, "shss": 5.0, "trim": 1.0,
}
"""Record length (s) below which a maneuver is short for its method: a warning, never an error.
A sweep or multisine shorter than 20 s resolves too few decades for composite windows (lowest
window about 10 s) and goes to the transient path instead; the transient lengths are those
below which the modes of a fighter (short period, Dutch roll, roll subsidence) are not excited
for a full cycle. Only a record that can determine nothing (fewer than 2 samples) is an error."""
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
TIME = "time"


class Code(StrEnum):
    """Machine-readable codes of bad records and manifests (the API maps them to problems)."""

    MISSING_TIME = "missing_time"
    TIME_NOT_INCREASING = "time_not_increasing"
    NONUNIFORM_SAMPLING = "nonuniform_sampling"
    NON_FINITE = "non_finite"
    UNKNOWN_UNIT = U.UNKNOWN_UNIT
    MISSING_UNIT = U.MISSING_UNIT
    UNIT_MISMATCH = U.UNIT_MISMATCH
    DUPLICATE_COLUMN = "duplicate_column"
    EMPTY_FILE = "empty_file"
    NOT_CSV = "not_csv"
    NOT_HDF5 = "not_hdf5"
    HDF5_MISSING_GROUP = "hdf5_missing_group"
    RECORD_TOO_SHORT = "record_too_short"
    FILE_TOO_LARGE = "file_too_large"
    BAD_METADATA = "bad_metadata"
    RAGGED_ROW = "ragged_row"
    NOT_A_NUMBER = "not_a_number"
    BAD_HEADER = "bad_header"
    BAD_DATASET = "bad_dataset"
    LENGTH_MISMATCH = "length_mismatch"
    NO_TIME_OVERLAP = "no_time_overlap"
    DUPLICATE_RECORD = "duplicate_record"
    MISSING_FILE = "missing_file"
    UNREADABLE_FILE = "unreadable_file"
    UNKNOWN_FORMAT = "unknown_format"
    WRITE_FAILED = "write_failed"
    UNSAFE_PATH = UNSAFE_PATH
    UNSAFE_HDF5 = "unsafe_hdf5"
    TOO_MANY_ENTRIES = "too_many_entries"
    # campaign manifest (flightid.io.campaign)
    BAD_MANIFEST = "bad_manifest"
    MISSING_FIELD = "missing_field"
    UNKNOWN_FIELD = "unknown_field"
    BAD_VALUE = "bad_value"
    DUPLICATE_ID = "duplicate_id"
    UNKNOWN_TEST_POINT = "unknown_test_point"
    UNKNOWN_LOADING = "unknown_loading"
    MISSING_CHANNEL = "missing_channel"


@dataclass(eq=False)  # arrays: compare records channel by channel, not with ==
class Record:
    """One flight record on a uniform time base, channels in engine units (docs/formats.md §2-4).

    The constructor validates everything and raises :class:`~flightid.errors.FlightIdError`
    naming the record and channel; :meth:`create` converts other units (``rps``, ``g``, ``%``)
    first. ``record["q"]`` is a channel, ``record["time"]`` the time base.

    Parameters
    ----------
    name : str
        The record's name (messages, manifests, the service).
    time_s : array of float, shape (n,)
        Time (s), strictly increasing and uniform within ``JITTER_TOL`` of the mean step.
    channels : dict of str to array of float, shape (n,)
        Canonical channel name (docs/formats.md §2) -> samples in engine units.
    units : dict of str to str
        Channel -> engine unit (``flightid.units.CHANNEL_UNITS``).
    metadata : dict of str to str, optional
        ``test_point``, ``maneuver``, ``axis``, ``excited_input``, ``loading`` and any other
        ``key: value``; ``None`` values are dropped.

    Returns
    -------
    Record
        The validated record; ``n_samples``, ``dt_s``, ``duration_s`` describe its time base.

    Examples
    --------
    >>> import numpy as np
    >>> import flightid as fid
    >>> t = np.arange(0.0, 2.0, 0.02)
    >>> rec = fid.Record.create("doublet", t, {"q": 0.1 * np.sin(t)}, {"q": "rps"},
    ...                         {"maneuver": "doublet", "axis": "pitch"})
    >>> rec.units["q"], round(rec.dt_s, 3), rec.n_samples
    ('deg/s', 0.02, 100)
    >>> round(float(rec["q"][50]), 4)  # 0.1 rad/s * sin(1 s), in deg/s
    4.8213
    """

    name: str
    time_s: NDArray[np.float64]
    channels: dict[str, NDArray[np.float64]]
    units: dict[str, str]
    metadata: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.name = str(self.name)
        self.time_s = np.asarray(self.time_s, dtype=np.float64)
        self.channels = {str(k): np.asarray(v, dtype=np.float64) for k, v in self.channels.items()}
        self.units = {k: str(self.units[k]) for k in self.channels if k in self.units}
        self.metadata = {str(k): str(v) for k, v in self.metadata.items() if v is not None}
        _validate(self.name, self.time_s, self.channels, self.units, self.metadata)

    @classmethod
    def create(cls, name: str, time_s: ArrayLike, channels: Mapping[str, ArrayLike],
               units: Mapping[str, str], metadata: Mapping[str, Any] | None = None,
               time_unit: str = "s") -> Record:
        """A record from values in any units of the table, converted into engine units."""
        time, _ = U.to_engine(TIME, time_s, time_unit)
        conv = {ch: U.to_engine(ch, v, units.get(ch)) for ch, v in channels.items()}
        return cls(name, time, {ch: v for ch, (v, _) in conv.items()},
                   {ch: u for ch, (_, u) in conv.items()}, dict(metadata or {}))

    @property
    def n_samples(self) -> int:
        return int(self.time_s.size)

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def dt_s(self) -> float:
        """Mean sample interval (s)."""
        return self.duration_s / (self.n_samples - 1)

    @property
    def sample_rate_hz(self) -> float:
        return 1.0 / self.dt_s

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.time_s if name == TIME else self.channels[name]

    def __contains__(self, name: object) -> bool:
        return name in self.channels

    def with_metadata(self, **metadata: Any) -> Record:
        """A copy with ``metadata`` merged over the record's own (values as str)."""
        return replace(self, metadata={**self.metadata, **{k: str(v) for k, v in metadata.items()}})


# --- validation --------------------------------------------------------------------------------

def _validate(name: str, time: NDArray[np.float64], channels: Mapping[str, NDArray[np.float64]],
              units: Mapping[str, str], metadata: Mapping[str, str], *, file: str | None = None,
              rows: NDArray[np.int64] | None = None,
              columns: Mapping[str, str] | None = None) -> None:
    """Check one record's arrays; ``rows`` maps sample index -> row reported (default index+1)."""
    columns = columns or {}

    def row(i: int) -> int:
        return int(rows[i]) if rows is not None else i + 1

    def err(code: Code, msg: str, i: int | None = None,
            channel: str | None = None) -> FlightIdError:
        return FlightIdError(code, msg, file=file, row=None if i is None else row(i),
                             column=columns.get(channel) if channel else None, channel=channel)

    if not name.strip() or any(c in name for c in "/\n\r"):
        raise FlightIdError(Code.BAD_METADATA, f"bad record name {name!r}", file=file, field="name")
    if time.ndim != 1:
        raise err(Code.MISSING_TIME, "time must be a 1-D array", channel=TIME)
    if time.size == 0:
        raise FlightIdError(Code.EMPTY_FILE, "record has no samples", file=file)
    if time.size < 2:
        raise err(Code.RECORD_TOO_SHORT, "record needs at least 2 samples", 0)
    _check_finite(time, TIME, err)
    with np.errstate(over="ignore"):
        dt = np.diff(time)
    bad = np.flatnonzero(dt <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise err(Code.TIME_NOT_INCREASING, f"time {float(time[i])!r} s does not increase after "
                  f"{float(time[i - 1])!r} s", i, TIME)
    with np.errstate(over="ignore", invalid="ignore"):
        mean = (time[-1] - time[0]) / (time.size - 1)
        bad = np.flatnonzero(~(np.abs(dt - mean) <= JITTER_TOL * mean))
    if bad.size:
        i = int(bad[0]) + 1
        raise err(Code.NONUNIFORM_SAMPLING, f"time step {float(dt[i - 1])!r} s deviates from the "
                  f"mean step {float(mean)!r} s by more than {JITTER_TOL:.0%}", i, TIME)
    for ch, values in channels.items():
        if ch == TIME:
            raise err(Code.DUPLICATE_COLUMN, "'time' is the time base, not a channel", channel=ch)
        if values.ndim != 1 or values.size != time.size:
            raise err(Code.LENGTH_MISMATCH, f"channel has shape {values.shape}, time has "
                      f"{time.size} samples", channel=ch)
        if ch not in units:
            raise err(Code.MISSING_UNIT, "channel has no unit", channel=ch)
        if U.engine_unit(ch, units[ch], file=file, column=columns.get(ch)) != units[ch]:
            raise err(Code.UNIT_MISMATCH, f"unit {units[ch]!r} is not the engine unit; build the "
                      "record with Record.create to convert", channel=ch)
        _check_finite(values, ch, err)
    _check_metadata(metadata, file)


def _check_finite(values: NDArray[np.float64], channel: str,
                  err: Callable[..., FlightIdError]) -> None:
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        i = int(bad[0])
        raise err(Code.NON_FINITE, f"non-finite value {float(values[i])!r}", i, channel)


def _check_metadata(metadata: Mapping[str, str], file: str | None) -> None:
    for key, allowed in (("maneuver", MANEUVERS), ("axis", AXES)):
        value = metadata.get(key)
        if value is not None and value not in allowed:
            raise FlightIdError(Code.BAD_METADATA, f"{key} {value!r} is not one of "
                                f"{', '.join(allowed)}", file=file, field=key)


def record_warnings(record: Record) -> list[str]:
    """Warnings about a readable record: shorter than its maneuver's method wants
    (:data:`SHORT_FOR_METHOD_S`). Empty when there is nothing to say."""
    maneuver = record.metadata.get("maneuver", "other")
    need = SHORT_FOR_METHOD_S.get(maneuver, 0.0)
    if record.duration_s >= need:
        return []
    if maneuver in FREQUENCY_RESPONSE_MANEUVERS:
        return [f"{record.name}: a {record.duration_s:.3g} s {maneuver} is short for frequency "
                f"responses (at least {need:g} s); it goes to the transient path"]
    return [f"{record.name}: a {record.duration_s:.3g} s {maneuver} is short for its method "
            f"(at least {need:g} s wanted); results may be poorly determined"]


def _checked(name: str, time: NDArray[np.float64], channels: dict[str, NDArray[np.float64]],
             units: dict[str, str], metadata: dict[str, str], file: str,
             rows: NDArray[np.int64] | None = None,
             columns: Mapping[str, str] | None = None) -> Record:
    """Validate with the place known to the reader and build the record."""
    _validate(name, time, channels, units, metadata, file=file, rows=rows, columns=columns)
    return Record(name, time, channels, units, metadata)


def _merge_metadata(file_meta: dict[str, str], override: Mapping[str, Any] | None,
                    name: str | None, default_name: str) -> tuple[str, dict[str, str]]:
    """Manifest or request metadata wins over the file's; ``name`` comes out separately."""
    meta = {**file_meta, **{str(k): str(v) for k, v in (override or {}).items() if v is not None}}
    meta_name = meta.pop("name", None)
    return name or meta_name or default_name, meta


# --- files -------------------------------------------------------------------------------------

def _check_size(path: Path, max_bytes: int) -> None:
    """``missing_file``, ``unreadable_file`` or ``file_too_large`` before anything is read."""
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        raise FlightIdError(Code.MISSING_FILE, "file not found", file=path.name) from None
    except OSError as e:
        raise FlightIdError(Code.UNREADABLE_FILE, f"cannot read: {e.strerror or e}",
                            file=path.name) from None
    if not path.is_file():
        raise FlightIdError(Code.UNREADABLE_FILE, "not a regular file", file=path.name)
    if size > max_bytes:
        raise FlightIdError(Code.FILE_TOO_LARGE, f"file has {size} bytes, the limit is "
                            f"{max_bytes}", file=path.name)


def _read_bytes(path: Path, max_bytes: int) -> bytes:
    _check_size(path, max_bytes)
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise FlightIdError(Code.MISSING_FILE, "file not found", file=path.name) from None
    except OSError as e:
        raise FlightIdError(Code.UNREADABLE_FILE, f"cannot read: {e.strerror or e}",
                            file=path.name) from None


def atomic_write(path: Path, write: Callable[[Path], object]) -> None:
    """Write through a temporary file in the target directory, then ``os.replace``."""
    path = Path(path)
    tmp: Path | None = None
    try:
        fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        os.close(fd)
        tmp = Path(name)
        write(tmp)
        os.replace(tmp, path)
        tmp = None
    except OSError as e:
        raise FlightIdError(Code.WRITE_FAILED, f"cannot write: {e.strerror or e}",
                            file=path.name) from None
    finally:
        if tmp is not None:
            tmp.unlink(missing_ok=True)


def sniff_format(path: str | os.PathLike[str]) -> str:
    """``"hdf5"`` when the file starts with the HDF5 signature, ``"mat"`` with a MATLAB MAT-file
    header (v5 or v7.3, :mod:`flightid.io.matlab`), else ``"csv"`` (by content, not by name)."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            head = f.read(128)
    except FileNotFoundError:
        raise FlightIdError(Code.MISSING_FILE, "file not found", file=path.name) from None
    except OSError as e:
        raise FlightIdError(Code.UNREADABLE_FILE, f"cannot read: {e.strerror or e}",
                            file=path.name) from None
    if head.startswith(b"MATLAB 5.0 MAT-file") or head.startswith(b"MATLAB 7.3 MAT-file"):
        return "mat"
    return "hdf5" if head[:8] == HDF5_SIGNATURE else "csv"


def read_records(path: str | os.PathLike[str], *, limits: Hdf5Limits | None = None,
                 **kw: Any) -> list[Record]:
    """All records of a CSV, HDF5 or MAT file, told apart by content, not by extension.

    The format is sniffed (:func:`sniff_format`) and the file read by :func:`read_csv`,
    :func:`read_hdf5` or :func:`flightid.io.matlab.read_mat` (docs/formats.md §4-5); every
    channel is converted into engine units. A file named ``.h5``/``.hdf5`` without the HDF5
    signature is ``not_hdf5``.

    Parameters
    ----------
    path : str or os.PathLike
        The record file.
    limits : Hdf5Limits, optional
        Bounds on what an HDF5 file may declare (sizes, depth, links); HDF5 only.
    **kw
        Passed to the reader: ``mapping`` ({file column: channel}), ``units`` ({column or
        channel: unit}), ``name``, ``metadata``, ``max_bytes``.

    Returns
    -------
    list of Record
        One record for a CSV or MAT file, every record for an HDF5 file.

    Examples
    --------
    A recorder CSV with its own column names and units, mapped onto canonical channels:

    >>> import tempfile, pathlib
    >>> import flightid as fid
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "flight.csv").write_text("Time (sec),QB (rps),AZ_CG (g)\\n"
    ...                                    "0.00,0.010,-1.0\\n0.02,0.012,-1.1\\n0.04,0.011,-1.0\\n")
    >>> [rec] = fid.read_records(d / "flight.csv", mapping={"QB": "q", "AZ_CG": "az"})
    >>> sorted(rec.channels), rec.units["q"], rec.units["az"]
    (['az', 'q'], 'deg/s', 'ft/s^2')
    >>> round(float(rec["az"][1]), 3)
    -35.391
    """
    path = Path(path)
    fmt = sniff_format(path)
    if fmt == "hdf5":
        return read_hdf5(path, limits=limits, **kw)
    if fmt == "mat":
        from flightid.io.matlab import read_mat

        return [read_mat(path, **kw)]
    if path.suffix.lower() in (".h5", ".hdf5"):
        _check_size(path, kw.get("max_bytes", DEFAULT_MAX_BYTES))
        raise FlightIdError(Code.NOT_HDF5, "named like HDF5 but has no HDF5 signature",
                            file=path.name)
    return [read_csv(path, **kw)]


def write_record(record: Record, path: str | os.PathLike[str]) -> None:
    """Write one record as ``.csv`` or ``.h5``/``.hdf5``, chosen by the extension."""
    suffix = Path(path).suffix.lower()
    if suffix == ".csv":
        write_csv(record, path)
    elif suffix in (".h5", ".hdf5"):
        write_hdf5([record], path)
    else:
        raise FlightIdError(Code.UNKNOWN_FORMAT, "extension must be .csv, .h5 or .hdf5",
                            file=Path(path).name)


# --- CSV ---------------------------------------------------------------------------------------

_NAME_UNIT = re.compile(r"^(.*?)\s*(?:\[([^\[\]]*)\]|\(([^()]*)\))$")
_SAFE_TEXT = re.compile(r"^[^\r\n]*$")


def _split_name_unit(cell: str) -> tuple[str, str | None]:
    """``"q [deg/s]"`` or ``"q (deg/s)"`` -> ``("q", "deg/s")``; ``"q"`` -> ``("q", None)``."""
    cell = cell.strip()
    m = _NAME_UNIT.match(cell)
    if m and m.group(1):
        return m.group(1), (m.group(2) if m.group(2) is not None else m.group(3)).strip()
    return cell, None


def _is_float(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


@dataclass
class _CsvText:
    """A CSV file split into metadata, header and data lines (with their 1-based line numbers)."""

    meta: dict[str, str]
    header: list[str]
    header_line: int
    delim: str
    lines: list[str]
    linenos: list[int]


def _decode(data: bytes, file: str) -> str:
    if data.startswith(HDF5_SIGNATURE):
        raise FlightIdError(Code.NOT_CSV, "this is an HDF5 file; read it with read_hdf5", file=file)
    if b"\x00" in data:
        raise FlightIdError(Code.NOT_CSV, "binary content (NUL byte)", file=file,
                            row=data[: data.index(b"\x00")].count(b"\n") + 1)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise FlightIdError(Code.NOT_CSV, "not UTF-8 text", file=file,
                            row=data[: e.start].count(b"\n") + 1) from None


def _split_cells(line: str, delim: str) -> list[str]:
    return line.split(delim) if '"' not in line else next(csv.reader([line], delimiter=delim))


def _scan(text: str, file: str) -> _CsvText:
    """Metadata ``# key: value`` lines (anywhere), the header (first other line), data lines."""
    meta: dict[str, str] = {}
    header: list[str] | None = None
    header_line, delim = 0, ","
    lines: list[str] = []
    linenos: list[int] = []
    parts = text.split("\n") if "\r" not in text else re.split(r"\r\n|\r|\n", text)
    fast = True
    try:
        for lineno, line in enumerate(parts, 1):
            if header is not None and fast:
                # the first line after the header: when no later line is blank and none holds
                # a "#" (the usual file) the rest are the data lines as they are, taken
                # without a Python step per line; else the loop goes on line by line
                fast = False
                rest = parts[lineno - 1:]
                while rest and not rest[-1].strip():
                    rest.pop()
                if all(map(str.strip, rest)) and "#" not in "\n".join(rest):
                    lines, linenos = rest, list(range(lineno, lineno + len(rest)))
                    break
            stripped = line.strip()
            if not stripped:
                continue
            if stripped.startswith("#"):
                key, sep, value = stripped[1:].partition(":")
                if sep and key.strip():
                    meta[key.strip()] = value.strip()
            elif header is None:
                if "," not in line:
                    delim = "\t" if "\t" in line else ";" if ";" in line else ","
                header, header_line = _split_cells(line, delim), lineno
            else:
                lines.append(line)
                linenos.append(lineno)
    except csv.Error as e:
        raise FlightIdError(Code.NOT_CSV, f"malformed CSV: {e}", file=file) from None
    if header is None:
        raise FlightIdError(Code.EMPTY_FILE, "no header line and no data", file=file)
    if len(header) > 1 and header[-1].strip() == "":  # trailing delimiter (spreadsheet exports)
        header = header[:-1]
        lines = [ln.rstrip(" ")[:-1] if ln.rstrip(" ").endswith(delim) else ln for ln in lines]
    return _CsvText(meta, header, header_line, delim, lines, linenos)


def _header_units(csvt: _CsvText, names_units: list[tuple[str, str | None]],
                  file: str) -> list[str | None]:
    """Units from the header cells, completed by a second header row of units (popped)."""
    units = [u for _, u in names_units]
    if not csvt.lines:
        return units
    try:
        first = _split_cells(csvt.lines[0], csvt.delim)
    except csv.Error:
        return units
    if not any(c.strip() for c in first) or any(_is_float(c) for c in first):
        return units
    line = csvt.linenos[0]
    del csvt.lines[0], csvt.linenos[0]
    if len(first) != len(units):
        raise FlightIdError(Code.RAGGED_ROW, f"units row has {len(first)} cells, the header has "
                            f"{len(units)}", file=file, row=line)
    for j, cell in enumerate(first):
        cell = cell.strip().strip("[]()").strip()
        col = names_units[j][0]
        unit = units[j]
        if unit is None:
            units[j] = cell
        elif cell and U.normalize_unit(cell, file=file, row=line, column=col) != U.normalize_unit(
                unit, file=file, row=csvt.header_line, column=col):
            raise FlightIdError(Code.UNIT_MISMATCH, f"unit row says {cell!r}, header says "
                                f"{units[j]!r}", file=file, row=line, column=col)
    return units


def _parse_table(csvt: _CsvText, file: str, columns: list[str],
                 channels: list[str]) -> NDArray[np.float64]:
    """Data lines -> float64 table (``numpy.loadtxt``, correctly rounded, so repr-exact).

    On any failure the lines are read again one by one to report the first ragged row or
    unreadable cell with its place.
    """
    ncol = len(columns)
    try:
        table = np.loadtxt(csvt.lines, delimiter=csvt.delim, quotechar='"', dtype=np.float64,
                           ndmin=2, comments=None)
        if table.shape[1] == ncol:
            return table
    except (ValueError, OverflowError, TypeError):
        pass
    rows = []
    for line, lineno in zip(csvt.lines, csvt.linenos):
        try:
            cells = _split_cells(line, csvt.delim)
        except csv.Error as e:
            raise FlightIdError(Code.NOT_CSV, f"malformed CSV: {e}", file=file,
                                row=lineno) from None
        if len(cells) != ncol:
            raise FlightIdError(Code.RAGGED_ROW, f"row has {len(cells)} cells, the header has "
                                f"{ncol}", file=file, row=lineno)
        values = []
        for j, cell in enumerate(cells):
            try:
                values.append(float(cell))
            except ValueError:
                raise FlightIdError(Code.NOT_A_NUMBER, f"cannot read {cell.strip()!r} as a number",
                                    file=file, row=lineno, column=columns[j],
                                    channel=channels[j]) from None
        rows.append(values)
    return np.array(rows, dtype=np.float64)


def _canonical_columns(csvt: _CsvText, names_units: list[tuple[str, str | None]],
                       header_units: list[str | None], mapping: Mapping[str, str],
                       units: Mapping[str, str], file: str) -> tuple[list[str], dict[str, str],
                                                                     dict[str, str | None]]:
    """Canonical channel per column (``mapping``), its file column and its unit (``units`` wins)."""
    order: list[str] = []
    columns: dict[str, str] = {}
    canon_units: dict[str, str | None] = {}
    for cell, (col, _), hunit in zip(csvt.header, names_units, header_units):
        canon = str(mapping.get(cell.strip(), mapping.get(col, col)))
        if canon in columns:
            raise FlightIdError(Code.DUPLICATE_COLUMN, f"columns {columns[canon]!r} and {col!r} "
                                f"both give channel {canon!r}", file=file, row=csvt.header_line,
                                column=col, channel=canon)
        order.append(canon)
        columns[canon] = col
        canon_units[canon] = units.get(canon, units.get(col, hunit))
    return order, columns, canon_units


def read_csv(path: str | os.PathLike[str], mapping: Mapping[str, str] | None = None,
             units: Mapping[str, str] | None = None, *, max_bytes: int = DEFAULT_MAX_BYTES,
             name: str | None = None, metadata: Mapping[str, Any] | None = None) -> Record:
    """Read one CSV record (``docs/formats.md`` §4) and convert it into engine units.

    Header cells ``name [unit]``, ``name (unit)``, or a second header row of units; ``# key:
    value`` lines are metadata, ``metadata`` (manifest, request) wins over them. ``mapping``
    renames file columns to canonical names; ``units`` (keyed by canonical name or file column)
    gives or overrides units. Delimiter ``,`` (``;`` or tab when the header has no comma).
    """
    path = Path(path)
    file = path.name
    csvt = _scan(_decode(_read_bytes(path, max_bytes), file), file)
    names_units = [_split_name_unit(c) for c in csvt.header]
    for cell, (col, _) in zip(csvt.header, names_units):
        if not col:
            raise FlightIdError(Code.BAD_HEADER, f"empty column name in header {cell!r}",
                                file=file, row=csvt.header_line)
    header_units = _header_units(csvt, names_units, file)
    if not csvt.lines:
        raise FlightIdError(Code.EMPTY_FILE, "no data rows after the header", file=file)
    order, columns, canon_units = _canonical_columns(csvt, names_units, header_units,
                                                     mapping or {}, units or {}, file)
    time_name = TIME if TIME in columns else next(
        (c for c in order if c.lower() in ("time", "t") and c not in U.CHANNEL_UNITS), None)
    if time_name is None:
        raise FlightIdError(Code.MISSING_TIME, f"no time column (columns: {', '.join(order)}); "
                            "name it 'time [s]' or map one to 'time'", file=file,
                            row=csvt.header_line)
    table = _parse_table(csvt, file, [c for c, _ in names_units], order)
    where = {"file": file, "row": csvt.header_line}
    time, _ = U.to_engine(TIME, table[:, order.index(time_name)], canon_units[time_name],
                          column=columns[time_name], **where)
    channels: dict[str, NDArray[np.float64]] = {}
    ch_units: dict[str, str] = {}
    for j, canon in enumerate(order):
        if canon != time_name:
            channels[canon], ch_units[canon] = U.to_engine(canon, table[:, j], canon_units[canon],
                                                           column=columns[canon], **where)
    version = csvt.meta.pop("flightid-record", FORMAT_VERSION)
    if version != FORMAT_VERSION:
        raise FlightIdError(Code.BAD_METADATA, f"flightid-record version {version!r} is not "
                            f"{FORMAT_VERSION}", file=file, field="flightid-record")
    rec_name, meta = _merge_metadata(csvt.meta, metadata, name, path.stem)
    return _checked(rec_name, time, channels, ch_units, meta, file,
                    np.asarray(csvt.linenos, dtype=np.int64), {**columns, TIME: columns[time_name]})


def _check_writable_text(text: str, what: str, code: Code, file: str, forbidden: str = "") -> None:
    if not text or text != text.strip() or not _SAFE_TEXT.match(text) or any(
            c in text for c in forbidden):
        raise FlightIdError(code, f"{what} {text!r} cannot be written to CSV (empty, line break, "
                            f"surrounding blanks or one of {forbidden!r})", file=file)


def write_csv(record: Record, path: str | os.PathLike[str]) -> None:
    """Write ``record`` as a flightid CSV (``repr``-exact floats), atomically."""
    path = Path(path)
    file = path.name
    _check_writable_text(record.name, "record name", Code.BAD_METADATA, file)
    out = [f"# flightid-record: {FORMAT_VERSION}", f"# name: {record.name}"]
    for key, value in record.metadata.items():
        if key in ("name", "flightid-record"):
            continue
        _check_writable_text(key, "metadata key", Code.BAD_METADATA, file, ":#")
        if value:
            _check_writable_text(value, f"metadata {key}", Code.BAD_METADATA, file)
        out.append(f"# {key}: {value}".rstrip())
    cols = [f"{TIME} [s]"]
    for ch in record.channels:
        _check_writable_text(ch, "channel name", Code.BAD_HEADER, file, ",;\t[]()\"#")
        cols.append(f"{ch} [{record.units[ch]}]")
    out.append(",".join(cols))
    table = np.column_stack([record.time_s, *record.channels.values()])
    out.extend(",".join(map(repr, row)) for row in table.tolist())
    text = "\n".join(out) + "\n"
    atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


# --- HDF5 --------------------------------------------------------------------------------------

def _attr_str(value: Any) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray) and value.size == 1:
        value = value.reshape(()).item()
    if isinstance(value, np.generic):
        value = value.item()
    return value.decode("utf-8", errors="replace") if isinstance(value, bytes) else str(value)


@dataclass
class _Base:
    """One time base of an HDF5 record group: its time and the channels sampled on it."""

    label: str
    time: NDArray[np.float64]
    channels: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)


def _read_dataset(ds: Any, where: dict[str, Any]) -> NDArray[np.float64]:
    import h5py

    if not isinstance(ds, h5py.Dataset) or ds.ndim != 1 or ds.dtype.kind not in "fiub":
        shape = getattr(ds, "shape", None)
        raise FlightIdError(Code.BAD_DATASET, f"expected a 1-D numeric dataset, got "
                            f"{type(ds).__name__} {shape}", **where)
    return np.asarray(ds[()], dtype=np.float64)


def _read_base(group: Any, label: str, file: str, mapping: Mapping[str, str],
               units: Mapping[str, str]) -> _Base:
    import h5py

    tname = TIME if TIME in group else "t"
    where = {"file": file, "column": _h5path(label, tname), "channel": TIME}
    time = _read_dataset(group[tname], where)
    tunit = group[tname].attrs.get("units", group[tname].attrs.get("unit", "s"))
    time, _ = U.to_engine(TIME, time, _attr_str(tunit), **where)
    base = _Base(label, time)
    _validate("time", time, {}, {}, {}, file=file, columns={TIME: _h5path(label, tname)})
    for key, ds in group.items():
        if key == tname or isinstance(ds, h5py.Group):
            continue
        canon = str(mapping.get(key, key))
        where = {"file": file, "column": _h5path(label, key), "channel": canon}
        values = _read_dataset(ds, where)
        unit = units.get(canon, units.get(key))
        if unit is None and ("units" in ds.attrs or "unit" in ds.attrs):
            unit = _attr_str(ds.attrs.get("units", ds.attrs.get("unit")))
        if values.size != time.size:
            raise FlightIdError(Code.LENGTH_MISMATCH, f"{values.size} samples, its time base has "
                                f"{time.size}", **where)
        base.channels[canon], base.units[canon] = U.to_engine(canon, values, unit, **where)
    return base


def _h5path(label: str, key: str) -> str:
    return f"{label.rstrip('/')}/{key}"


def _has_time(group: Any) -> bool:
    import h5py

    return any(isinstance(group.get(t), h5py.Dataset) for t in (TIME, "t"))


def _read_group(group: Any, rec_name: str, file: str, mapping: Mapping[str, str],
                units: Mapping[str, str], metadata: Mapping[str, Any] | None,
                name: str | None) -> Record:
    """A record from one group: its own time base plus subgroups with their own (multi-rate)."""
    import h5py

    own_time = _has_time(group)
    bases = [_read_base(group, group.name, file, mapping, units)] if own_time else []
    bases += [_read_base(sub, sub.name, file, mapping, units)
              for sub in group.values() if isinstance(sub, h5py.Group) and _has_time(sub)]
    if not bases:
        raise FlightIdError(Code.MISSING_TIME, f"group {group.name!r} has no 'time' dataset",
                            file=file, channel=TIME)
    stray = [] if own_time else [k for k, v in group.items() if isinstance(v, h5py.Dataset)]
    if stray:
        raise FlightIdError(Code.MISSING_TIME, f"datasets {stray} in {group.name!r} have no time "
                            "base", file=file, channel=stray[0])
    seen: dict[str, str] = {}
    for b in bases:
        for ch in b.channels:
            if ch in seen:
                raise FlightIdError(Code.DUPLICATE_COLUMN, f"channel in both {seen[ch]!r} and "
                                    f"{b.label!r}", file=file, channel=ch)
            seen[ch] = b.label
    file_meta = {k: _attr_str(v) for k, v in group.attrs.items() if k != "flightid-record"}
    if len(bases) == 1:
        time, channels, ch_units = bases[0].time, bases[0].channels, bases[0].units
    else:
        time, channels, ch_units, report = _resample(bases, file)
        file_meta["resampled"] = report
    rec_name, meta = _merge_metadata(file_meta, metadata, name, rec_name)
    return _checked(rec_name, time, channels, ch_units, meta, file,
                    columns={ch: _h5path(seen[ch], ch) for ch in channels}
                    | {TIME: _h5path(bases[0].label, TIME)})


def _resample(bases: list[_Base], file: str) -> tuple[NDArray[np.float64],
                                                      dict[str, NDArray[np.float64]],
                                                      dict[str, str], str]:
    """Linear interpolation of every base onto the fastest one, over their common time span.

    ``docs/method.md`` §1, item 1: one uniform time base, linear interpolation (enough when
    logging rates are well above the analysis band); no extrapolation beyond any group's span.
    """
    fast = min(bases, key=lambda b: (b.time[-1] - b.time[0]) / (b.time.size - 1))
    t0 = max(b.time[0] for b in bases)
    t1 = min(b.time[-1] for b in bases)
    time = fast.time[(fast.time >= t0) & (fast.time <= t1)]
    if time.size < 2:
        raise FlightIdError(Code.NO_TIME_OVERLAP, "the time bases of the groups do not overlap",
                            file=file)
    channels: dict[str, NDArray[np.float64]] = {}
    units: dict[str, str] = {}
    moved = []
    for b in bases:
        for ch, values in b.channels.items():
            same = b is fast
            channels[ch] = values[(fast.time >= t0) & (fast.time <= t1)] if same else np.interp(
                time, b.time, values)
            units[ch] = b.units[ch]
        if b is not fast and b.channels:
            rate = (b.time.size - 1) / (b.time[-1] - b.time[0])
            moved.append(f"{', '.join(b.channels)} from {b.label!r} ({rate:.6g} Hz)")
    rate = (fast.time.size - 1) / (fast.time[-1] - fast.time[0])
    report = (f"linear interpolation onto the {rate:.6g} Hz time base of {fast.label!r}, "
              f"common span {time[0]:.6g} to {time[-1]:.6g} s: " + "; ".join(moved))
    return time, channels, units, report


@dataclass(frozen=True, kw_only=True)
class Hdf5Limits:
    """What an HDF5 file may declare; checked on its metadata before any value is read.

    ``values``: numbers in all its datasets together (each becomes a float64, 8 bytes of memory;
    a dataset can declare a shape far beyond the bytes written, its fill value stands for the
    rest); ``attr_bytes``: bytes of one attribute; ``objects``: links, groups, datasets and
    attributes in all; ``records``: members of ``/records``.
    """

    values: int = 64 * 1024**2
    attr_bytes: int = 1024**2
    objects: int = 10_000
    records: int = 1000


VLEN_ATTR_ITEMS = 256
"""Most elements of one variable-length (string) attribute: their sizes are known only once read."""


def _h5_reason(err: BaseException, path: Path) -> str:
    """The HDF5 library's message without the server's path of the file."""
    text = str(err).replace(os.fspath(path), path.name)
    return re.sub(r"name = '[^']*'", f"name = '{path.name}'", text)


def _attr_nbytes(value: Any) -> int:
    if isinstance(value, str):
        return len(value.encode("utf-8", errors="surrogatepass"))
    if isinstance(value, bytes):
        return len(value)
    if isinstance(value, np.ndarray) and value.dtype.kind == "O":
        return sum(_attr_nbytes(v) for v in value.flat)
    return int(getattr(value, "nbytes", 0))


def _check_hdf5(h5: Any, limits: Hdf5Limits, file: str) -> None:
    """Refuse what would make the reader touch other files or memory beyond ``limits``: links
    into other files (``h5py.ExternalLink``), datasets whose values live in other files
    (external storage, virtual datasets), declared sizes beyond the limits."""
    import h5py

    seen = {"objects": 0, "values": 0}

    def count(where: str) -> None:
        seen["objects"] += 1
        if seen["objects"] > limits.objects:
            raise FlightIdError(Code.TOO_MANY_ENTRIES, f"more than {limits.objects} links, groups, "
                                "datasets and attributes", file=file, column=where)

    def check_attrs(obj: Any, where: str) -> None:
        for key in obj.attrs:  # names only: no value is read here
            count(where)
            aid = obj.attrs.get_id(key)
            n = 0 if aid.shape is None else math.prod(aid.shape)
            vlen = aid.dtype.kind == "O" or h5py.check_vlen_dtype(aid.dtype) is not None
            size = n * aid.dtype.itemsize
            if vlen and n > VLEN_ATTR_ITEMS:
                size = limits.attr_bytes + 1
            elif vlen:  # the strings are in the file: bounded by its size
                size = _attr_nbytes(obj.attrs[key])
            if size > limits.attr_bytes:
                raise FlightIdError(Code.FILE_TOO_LARGE, f"attribute {key!r} holds {size} bytes, the "
                                    f"limit is {limits.attr_bytes}", file=file, column=where,
                                    field=str(key))

    def visit(name: str, link: Any) -> None:
        where = "/" + name
        count(where)
        if isinstance(link, h5py.ExternalLink):
            raise FlightIdError(Code.UNSAFE_HDF5, "links into other files are not allowed",
                                file=file, column=where)
        if isinstance(link, h5py.SoftLink):  # a path inside this file, checked where it leads
            return
        if not isinstance(link, h5py.HardLink):
            raise FlightIdError(Code.UNSAFE_HDF5, f"unsupported link type {type(link).__name__}",
                                file=file, column=where)
        obj = h5.get(name)
        if isinstance(obj, h5py.Dataset):
            if obj.is_virtual or obj.external:
                raise FlightIdError(Code.UNSAFE_HDF5, "datasets stored in other files (virtual or "
                                    "external storage) are not allowed", file=file, column=where)
            seen["values"] += int(obj.size or 0)
            if seen["values"] > limits.values:
                raise FlightIdError(Code.FILE_TOO_LARGE, f"dataset of shape {obj.shape} takes the "
                                    f"file beyond {limits.values} values", file=file, column=where)
        check_attrs(obj, where)

    def visit_safely(name: str, link: Any) -> bool | None:
        try:
            visit(name, link)
        except FlightIdError as err:  # raised through h5py's visit it would become a SystemError
            refused.append(err)
            return True  # stops the visit
        return None

    refused: list[FlightIdError] = []
    check_attrs(h5, "/")
    h5.visititems_links(visit_safely)
    if refused:
        raise refused[0]
    records = h5.get("records", getlink=True)
    if isinstance(records, h5py.HardLink) and isinstance(h5["records"], h5py.Group) and \
            len(h5["records"]) > limits.records:
        raise FlightIdError(Code.TOO_MANY_ENTRIES, f"{len(h5['records'])} members of /records, the "
                            f"limit is {limits.records}", file=file, column="/records")


@contextmanager
def open_hdf5(path: str | os.PathLike[str], limits: Hdf5Limits | None = None) -> Iterator[Any]:
    """An HDF5 file opened read-only once :func:`_check_hdf5` accepted it: ``unsafe_hdf5`` for
    links or values in other files, ``file_too_large`` / ``too_many_entries`` beyond ``limits``,
    ``not_hdf5`` when it cannot be opened. Every reader of uploaded HDF5 goes through here."""
    import h5py

    path = Path(path)
    try:
        h5 = h5py.File(path, "r")
    except (OSError, ValueError) as e:
        raise FlightIdError(Code.NOT_HDF5, f"not a readable HDF5 file ({_h5_reason(e, path)})",
                            file=path.name) from None
    with h5:
        try:
            _check_hdf5(h5, limits or Hdf5Limits(), path.name)
        except (OSError, ValueError, KeyError, RuntimeError, TypeError) as e:
            raise FlightIdError(Code.NOT_HDF5, f"unreadable HDF5 content ({_h5_reason(e, path)})",
                                file=path.name) from None
        yield h5


def read_hdf5(path: str | os.PathLike[str], mapping: Mapping[str, str] | None = None,
              units: Mapping[str, str] | None = None, *, max_bytes: int = DEFAULT_MAX_BYTES,
              name: str | None = None, metadata: Mapping[str, Any] | None = None,
              limits: Hdf5Limits | None = None) -> list[Record]:
    """Records of an HDF5 file (``docs/formats.md`` §5), channels in engine units.

    A flightid file holds ``/records/<name>`` groups; a recorder's file without ``/records`` is
    read as one record from the root and its subgroups with their own ``time`` vectors,
    resampled onto the fastest (report in ``metadata["resampled"]``). A time dataset without a
    unit attribute is taken in s. ``name`` selects one ``/records`` member (a recorder's file,
    one record, is given that name); ``metadata`` wins over the file's. The file is opened with
    :func:`open_hdf5` (``limits``).
    """
    path = Path(path)
    _check_size(path, max_bytes)
    try:
        with open_hdf5(path, limits) as h5:
            return _read_hdf5_file(h5, path, dict(mapping or {}), dict(units or {}), name, metadata)
    except FlightIdError:
        raise
    except (OSError, ValueError, KeyError, RuntimeError) as e:  # h5py on damaged content
        raise FlightIdError(Code.NOT_HDF5, f"unreadable HDF5 content ({_h5_reason(e, path)})",
                            file=path.name) from None


def _read_hdf5_file(h5: Any, path: Path, mapping: dict[str, str], units: dict[str, str],
                    name: str | None, metadata: Mapping[str, Any] | None) -> list[Record]:
    import h5py

    file = path.name
    version = h5.attrs.get("flightid-record")
    if version is not None and _attr_str(version) != FORMAT_VERSION:
        raise FlightIdError(Code.BAD_METADATA, f"flightid-record version {_attr_str(version)!r} "
                            f"is not {FORMAT_VERSION}", file=file, field="flightid-record")
    group = h5.get("records")
    if isinstance(group, h5py.Group):
        members = {k: g for k, g in group.items() if isinstance(g, h5py.Group)}
        if not members:
            raise FlightIdError(Code.HDF5_MISSING_GROUP, "group /records holds no record group",
                                file=file)
        if name is not None:
            if name not in members:
                raise FlightIdError(Code.HDF5_MISSING_GROUP, f"no record /records/{name} (has "
                                    f"{', '.join(members)})", file=file, field="name")
            members = {name: members[name]}
        return [_read_group(g, k, file, mapping, units, metadata, None) for k, g in members.items()]
    has_bases = _has_time(h5) or any(isinstance(g, h5py.Group) and _has_time(g)
                                     for g in h5.values())
    if version is not None or not has_bases:
        raise FlightIdError(Code.HDF5_MISSING_GROUP, "no /records group and no group with a "
                            "'time' dataset", file=file)
    return [_read_group(h5, path.stem, file, mapping, units, metadata, name)]


def hdf5_record_names(path: str | os.PathLike[str], limits: Hdf5Limits | None = None) -> list[str]:
    """Names of the ``/records`` members of an HDF5 file (empty for a recorder's file)."""
    import h5py

    path = Path(path)
    try:
        with open_hdf5(path, limits) as h5:
            group = h5.get("records")
            return [k for k, g in group.items() if isinstance(g, h5py.Group)] if isinstance(
                group, h5py.Group) else []
    except (OSError, ValueError, KeyError, RuntimeError) as e:
        raise FlightIdError(Code.NOT_HDF5, f"not a readable HDF5 file ({_h5_reason(e, path)})",
                            file=path.name) from None


@dataclass(frozen=True)
class FileColumns:
    """What a record file holds before any channel mapping (the upload preview): one dict per
    column (``column`` name; ``unit`` from the CSV header or the dataset's ``units`` attribute,
    None when absent; for HDF5 also the dataset ``path`` and its length ``n``), the file's
    metadata (CSV ``# key: value`` lines, HDF5 root attributes) and the first CSV data rows as
    text cells (empty for HDF5)."""

    columns: list[dict[str, Any]]
    metadata: dict[str, str]
    rows: list[list[str]]


def file_columns(path: str | os.PathLike[str], n_rows: int = 5,
                 limits: Hdf5Limits | None = None) -> FileColumns:
    """The columns, metadata and first ``n_rows`` rows of a CSV or HDF5 record file, read as
    they are: units the header declares but the units table rejects are still listed. Raises
    FlightIdError (``not_csv``, ``not_hdf5``, ``empty_file``, ...) when the file cannot be read
    at all; an HDF5 file is opened with :func:`open_hdf5` (``limits``)."""
    path = Path(path)
    if sniff_format(path) == "hdf5":
        import h5py

        cols: list[dict[str, Any]] = []
        try:
            with open_hdf5(path, limits) as h5:
                meta = {k: str(v) for k, v in h5.attrs.items()
                        if isinstance(v, (str, bytes, int, float))}

                def visit(name: str, obj: Any) -> None:
                    if isinstance(obj, h5py.Dataset) and obj.ndim == 1:
                        unit = obj.attrs.get("units", obj.attrs.get("unit"))
                        unit = unit.decode() if isinstance(unit, bytes) else (
                            None if unit is None else str(unit))
                        cols.append({"column": name.rsplit("/", 1)[-1], "path": name,
                                     "unit": unit, "n": int(obj.shape[0])})
                h5.visititems(visit)
        except (OSError, ValueError, KeyError, RuntimeError) as e:
            raise FlightIdError(Code.NOT_HDF5, f"not a readable HDF5 file ({_h5_reason(e, path)})",
                                file=path.name) from None
        return FileColumns(cols, meta, [])
    csvt = _scan(_decode(_read_bytes(path, 1 << 40), path.name), path.name)
    names_units = [_split_name_unit(c) for c in csvt.header]
    try:
        header_units = _header_units(csvt, names_units, path.name)
    except FlightIdError:
        header_units = [u for _, u in names_units]
    return FileColumns([{"column": n, "unit": u} for (n, _), u in zip(names_units, header_units)],
                       dict(csvt.meta), [line.split(csvt.delim) for line in csvt.lines[:n_rows]])


def write_hdf5(records: Sequence[Record], path: str | os.PathLike[str]) -> None:
    """Write records as ``/records/<name>`` groups (``docs/formats.md`` §5), atomically."""
    import h5py

    path = Path(path)
    names = [r.name for r in records]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise FlightIdError(Code.DUPLICATE_RECORD, f"record names repeat: {', '.join(dup)}",
                            file=path.name)
    for r in records:
        bad = [ch for ch in r.channels if "/" in ch or ch in (".", "..")]
        if bad or r.name in (".", ".."):
            raise FlightIdError(Code.BAD_HEADER, f"names unusable in HDF5: {bad or r.name}",
                                file=path.name)

    def write(tmp: Path) -> None:
        with h5py.File(tmp, "w", track_order=True) as h5:
            h5.attrs["flightid-record"] = int(FORMAT_VERSION)
            top = h5.create_group("records", track_order=True)
            for r in records:
                g = top.create_group(r.name, track_order=True)
                for key, value in r.metadata.items():
                    if key not in ("name", "flightid-record"):
                        g.attrs[key] = value
                g.create_dataset(TIME, data=r.time_s).attrs["units"] = "s"
                for ch, values in r.channels.items():
                    g.create_dataset(ch, data=values).attrs["units"] = r.units[ch]

    atomic_write(path, write)
