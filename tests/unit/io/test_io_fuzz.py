"""Readers raise only FlightIdError, whatever the bytes (hypothesis)."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flightid.errors import FlightIdError
from flightid.io.records import read_csv, read_records

SETTINGS = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
TOKENS = ["time", "t", "q", "dlon", "az2", "mach", "nz", "[s]", "[deg/s]", "(in)", "[g]", "[]", "[rad",
          "ms", "kt", "0", "0.01", "-1e308", "1e309", "nan", "inf", "1_0", "0x1", "abc", "", " ",
          ",", ",", ",", ";", "\t", "\n", "\n", "\r\n", "\r", '"', "#", "# maneuver: sweep",
          "# axis: roll", "# flightid-record: 1", ":", "\ufeff", "é", "\x00"]


def _check(data: bytes, suffix: str) -> None:
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / f"fuzz{suffix}"
        p.write_bytes(data)
        for read in (read_records, read_csv):
            try:
                read(p)
            except FlightIdError as err:
                assert err.code and err.problems
                str(err)


@SETTINGS
@given(st.binary(max_size=2000), st.sampled_from([".csv", ".h5", ".dat"]))
def test_random_bytes(data: bytes, suffix: str) -> None:
    _check(data, suffix)


@SETTINGS
@given(st.binary(max_size=1500))
def test_random_bytes_after_hdf5_signature(data: bytes) -> None:
    _check(b"\x89HDF\r\n\x1a\n" + data, ".h5")


@SETTINGS
@given(st.lists(st.sampled_from(TOKENS), max_size=120))
def test_random_csv_like_text(tokens: list[str]) -> None:
    _check("".join(tokens).encode("utf-8"), ".csv")


@SETTINGS
@given(st.lists(st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                                   st.sampled_from(["", "x", "1e5", "-0"])), min_size=1, max_size=4),
                max_size=30),
       st.sampled_from(["time [s],q [deg/s]", "time [s],q [deg/s],az [g],mach []", "t,q\ns,rad/s"]))
def test_random_tables(table: list[list[str]], header: str) -> None:
    text = header + "\n" + "\n".join(",".join(row) for row in table) + "\n"
    _check(text.encode(), ".csv")


_VALUES = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=8),
    st.just([0.0, 0.1, 0.2, 0.3, 0.4]),
    st.just([[0.0, 1.0], [2.0, 3.0]]),
    st.just([b"a", b"b"]),
)
_UNITS = st.one_of(st.none(), st.sampled_from(["s", "deg/s", "rad", "g", "-", "furlong", "", "ft"]),
                   st.just(b"deg"), st.integers(0, 3), st.just([1, 2]))
_DATASET = st.tuples(st.sampled_from(["time", "t", "q", "alpha", "az2", "nz", "x"]), _VALUES,
                     st.sampled_from(["units", "unit", "other"]), _UNITS)
_GROUP = st.lists(_DATASET, max_size=5)


@SETTINGS
@given(st.booleans(), st.one_of(st.none(), st.sampled_from([1, 2, "1", b"1"])),
       st.lists(st.tuples(st.sampled_from(["r1", "r2", "fast", "slow"]), _GROUP,
                          st.dictionaries(st.sampled_from(["maneuver", "axis", "loading"]),
                                          st.sampled_from(["sweep", "pitch", "bad", "heavy"]))),
                max_size=3),
       _GROUP)
def test_random_hdf5_structures(under_records: bool, version: object,
                                groups: list[tuple[str, list, dict]], root: list) -> None:
    import h5py
    import numpy as np

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "fuzz.h5"
        with h5py.File(p, "w") as f:
            if version is not None:
                f.attrs["flightid-record"] = version
            top = f.create_group("records") if under_records else f
            for gname, datasets, attrs in groups:
                g = top.require_group(gname)
                g.attrs.update(attrs)
                for name, values, key, unit in datasets:
                    if name in g:
                        continue
                    ds = g.create_dataset(name, data=np.asarray(values))
                    if unit is not None:
                        ds.attrs[key] = unit
            for name, values, _key, _unit in root:
                if name not in f:
                    f.create_dataset(name, data=np.asarray(values))
        try:
            read_records(p)
        except FlightIdError as err:
            assert err.code and err.problems
