"""MATLAB ``.mat`` flight data: one record per file (``docs/formats.md``, MATLAB).

Much flight-test data is kept as MAT files: version 5 (read with :func:`scipy.io.loadmat`) and
version 7.3 (HDF5 underneath, read with h5py). Accepted layout, the way such files are usually
written from a data system:

* channels are numeric vectors of one length (``N``, ``1 x N`` or ``N x 1``), either variables at
  the top level or fields of one struct variable (the only struct, or the one named by
  ``struct=``); other variables (matrices, strings) are ignored;
* the time base is the vector ``time`` (or ``t``), or the column a ``mapping`` maps to ``time``;
* units come from a struct variable ``units`` (field = channel, value = unit string) and/or the
  ``units`` argument, which wins; a channel without a unit is ``missing_unit``;
* metadata (``test_point``, ``maneuver``, ...) from a struct variable ``metadata`` of strings;
  the ``metadata`` argument (manifest, request) wins.

Channels are renamed by ``mapping`` and converted into engine units exactly as the CSV reader
does, and a bad file is a :class:`~flightid.errors.FlightIdError` naming the file and channel.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flightid import units as U
from flightid.errors import FlightIdError
from flightid.io.records import (
    DEFAULT_MAX_BYTES,
    TIME,
    Code,
    Record,
    _check_size,
    _checked,
    _merge_metadata,
)

MAT5_MAGIC = b"MATLAB 5.0 MAT-file"
MAT73_MAGIC = b"MATLAB 7.3 MAT-file"
_RESERVED = ("units", "metadata")


def read_mat(path: str | os.PathLike[str], mapping: Mapping[str, str] | None = None,
             units: Mapping[str, str] | None = None, *, max_bytes: int = DEFAULT_MAX_BYTES,
             name: str | None = None, metadata: Mapping[str, Any] | None = None,
             struct: str | None = None) -> Record:
    """Read one record from a MAT file (v5 or v7.3) into engine units.

    Parameters
    ----------
    path : path-like
        The ``.mat`` file.
    mapping : mapping, optional
        ``{variable: canonical channel}``, as for CSV columns.
    units : mapping, optional
        ``{variable or channel: unit}``; wins over the file's ``units`` struct.
    max_bytes : int
        Larger files are ``file_too_large``.
    name, metadata : optional
        Record name (default: the file stem) and metadata that win over the file's.
    struct : str, optional
        The struct variable holding the channels when the file has several.

    Returns
    -------
    Record

    Examples
    --------
    >>> import numpy as np, scipy.io, tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> t = np.arange(0.0, 2.0, 0.02)
    >>> scipy.io.savemat(d / "dblt.mat", {"flight": {"t": t, "QB": np.sin(t)},
    ...                                   "units": {"t": "s", "QB": "rad/s"}})
    >>> rec = read_mat(d / "dblt.mat", mapping={"QB": "q"})
    >>> rec.units["q"], round(float(rec["q"][10]), 4)
    ('deg/s', 11.3829)
    """
    path = Path(path)
    file = path.name
    _check_size(path, max_bytes)
    with path.open("rb") as fh:
        head = fh.read(128)
    if head.startswith(MAT73_MAGIC):
        variables = _load_v73(path, file)
    elif head.startswith(MAT5_MAGIC):
        variables = _load_v5(path, file)
    else:
        raise FlightIdError(Code.UNKNOWN_FORMAT, "not a MAT file (no MATLAB 5.0 or 7.3 header)",
                            file=file)
    file_units = _strings(variables.get("units"))
    file_meta = _strings(variables.get("metadata"))
    vectors = _channel_vectors(variables, struct, file)
    mapping = dict(mapping or {})
    renamed = {mapping.get(k, k): (k, v) for k, v in vectors.items()}
    time_key = TIME if TIME in renamed else ("t" if "t" in renamed else None)
    if time_key is None:
        raise FlightIdError(Code.MISSING_TIME, f"no time vector (variables: "
                            f"{', '.join(vectors)}); name it 'time' or map one to 'time'",
                            file=file)
    unit_of = {**file_units, **dict(units or {})}

    def unit(canon: str, var: str) -> str | None:
        return unit_of.get(canon, unit_of.get(var))

    t_var, t_values = renamed.pop(time_key)
    time_s, _ = U.to_engine(TIME, t_values, unit(TIME, t_var) or unit(time_key, t_var),
                            file=file, column=t_var)
    channels: dict[str, NDArray[np.float64]] = {}
    ch_units: dict[str, str] = {}
    for canon, (var, values) in renamed.items():
        if values.size != time_s.size:
            raise FlightIdError(Code.LENGTH_MISMATCH, f"{values.size} samples, time has "
                                f"{time_s.size}", file=file, column=var, channel=canon)
        channels[canon], ch_units[canon] = U.to_engine(canon, values, unit(canon, var),
                                                       file=file, column=var)
    rec_name, meta = _merge_metadata(file_meta, metadata, name, path.stem)
    return _checked(rec_name, time_s, channels, ch_units, meta, file,
                    columns={canon: var for canon, (var, _) in renamed.items()})


def _load_v5(path: Path, file: str) -> dict[str, Any]:
    import scipy.io

    try:
        raw = scipy.io.loadmat(path, simplify_cells=True)
    except Exception as err:  # scipy's reader raises many types on corrupt input; none may escape
        raise FlightIdError(Code.UNREADABLE_FILE, f"cannot read the MAT file: {err}",
                            file=file) from None
    return {k: v for k, v in raw.items() if not k.startswith("__")}


def _load_v73(path: Path, file: str) -> dict[str, Any]:
    import h5py

    def members(group: Any) -> dict[str, Any]:
        for k in group:
            if not isinstance(group.get(k, getlink=True), (h5py.HardLink, h5py.SoftLink)):
                # an external link would read another file of the server
                raise FlightIdError("unsafe_hdf5", f"{group.name}/{k} is an external link",
                                    file=file)
        return {k: load(group[k]) for k in group if not k.startswith("#")}

    def load(obj: Any) -> Any:
        if isinstance(obj, h5py.Group):
            return members(obj)
        if obj.external or obj.is_virtual:
            raise FlightIdError("unsafe_hdf5", f"{obj.name} stores its data in another file",
                                file=file)
        cls = obj.attrs.get("MATLAB_class", b"")
        cls = cls.decode() if isinstance(cls, bytes) else str(cls)
        if obj.dtype.kind not in "fiub" or obj.size > 10**8:
            return None
        data = obj[()]
        if cls == "char":
            return "".join(map(chr, np.asarray(data).ravel()))
        return np.asarray(data)

    try:
        with h5py.File(path, "r") as h5:
            return members(h5)
    except FlightIdError:
        raise
    except Exception as err:  # as in _load_v5: a corrupt file is a problem, never a crash
        raise FlightIdError(Code.UNREADABLE_FILE, f"cannot read the MAT 7.3 file: {err}",
                            file=file) from None


def _strings(value: Any) -> dict[str, str]:
    """A struct of strings as ``{field: text}`` (other fields dropped)."""
    if not isinstance(value, dict):
        return {}
    return {str(k): str(v) for k, v in value.items() if isinstance(v, str)}


def _vector(value: Any) -> NDArray[np.float64] | None:
    arr = np.asarray(value) if isinstance(value, np.ndarray) else None
    if arr is None or arr.dtype.kind not in "fiu" or arr.size < 2:
        return None
    if arr.ndim == 1 or (arr.ndim == 2 and 1 in arr.shape):
        return arr.astype(np.float64).ravel()
    return None


def _channel_vectors(variables: Mapping[str, Any], struct: str | None,
                     file: str) -> dict[str, NDArray[np.float64]]:
    structs = {k: v for k, v in variables.items() if isinstance(v, dict) and k not in _RESERVED}
    if struct is not None:
        if struct not in structs:
            raise FlightIdError(Code.BAD_DATASET, f"no struct variable {struct!r} (structs: "
                                f"{', '.join(structs) or 'none'})", file=file, field="struct")
        source: Mapping[str, Any] = structs[struct]
    else:
        top = {k: v for k, v in variables.items() if k not in _RESERVED}
        if any(_vector(v) is not None for v in top.values()):
            source = top
        elif len(structs) == 1:
            source = next(iter(structs.values()))
        else:
            raise FlightIdError(Code.BAD_DATASET, "no channel vectors at the top level and "
                                f"{len(structs)} struct variables ({', '.join(structs)}); name "
                                "the one to read", file=file, field="struct")
    vectors = {str(k): v for k, v in ((k, _vector(v)) for k, v in source.items())
               if v is not None}
    if not vectors:
        raise FlightIdError(Code.EMPTY_FILE, "no numeric channel vectors", file=file)
    return vectors
