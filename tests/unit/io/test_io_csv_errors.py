"""One test per bad-input class: the error code and the place (file, row, column, channel)."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from flightid.errors import FlightIdError
from flightid.io.records import Code, read_csv, read_hdf5, read_records, record_warnings

HEAD = "# flightid-record: 1\n# maneuver: other\ntime [s],dlon [in],q [deg/s]\n"  # header: line 3


def rows(n: int = 5, dt: float = 0.01) -> str:
    return "".join(f"{i * dt!r},{0.1 * i!r},{0.2 * i!r}\n" for i in range(n))


def fail(path: Path, **kw: object) -> FlightIdError:
    with pytest.raises(FlightIdError) as exc:
        read_records(path, **kw)
    print(exc.value)
    return exc.value


def write(tmp_path: Path, text: str, name: str = "rec.csv") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_missing_time(tmp_path: Path) -> None:
    err = fail(write(tmp_path, "dlon [in],q [deg/s]\n0.1,0.2\n0.2,0.3\n"))
    assert err.code == Code.MISSING_TIME and err.problem.row == 1
    assert "rec.csv" in str(err) and "row 1" in str(err)


def test_time_not_increasing(tmp_path: Path) -> None:
    err = fail(write(tmp_path, HEAD + "0.0,1,2\n0.01,1,2\n0.02,1,2\n0.02,1,2\n0.04,1,2\n"))
    assert err.code == Code.TIME_NOT_INCREASING
    assert err.problem.row == 7 and err.problem.channel == "time" and err.problem.column == "time"
    assert "rec.csv" in str(err) and "row 7" in str(err)


def test_nonuniform_sampling(tmp_path: Path) -> None:
    # 0.5 % jitter is accepted, 5 % is not (at line 4 + 3 = 7)
    ok = read_csv(write(tmp_path, HEAD + "0.0,1,2\n0.01005,1,2\n0.02,1,2\n0.03,1,2\n", "ok.csv"))
    assert ok.n_samples == 4
    err = fail(write(tmp_path, HEAD + "0.0,1,2\n0.01,1,2\n0.02,1,2\n0.0305,1,2\n0.04,1,2\n"))
    assert err.code == Code.NONUNIFORM_SAMPLING and err.problem.row == 7
    assert "rec.csv" in str(err) and "row 7" in str(err) and "'time'" in str(err)


@pytest.mark.parametrize("cell", ["nan", "inf", "-inf", "NaN"])
def test_non_finite(tmp_path: Path, cell: str) -> None:
    err = fail(write(tmp_path, HEAD + f"0.0,1,2\n0.01,1,2\n0.02,1,{cell}\n0.03,1,2\n"))
    assert err.code == Code.NON_FINITE and err.problem.row == 6
    assert err.problem.column == "q" and err.problem.channel == "q"
    assert "rec.csv" in str(err) and "row 6" in str(err) and "'q'" in str(err)


def test_unknown_unit(tmp_path: Path) -> None:
    err = fail(write(tmp_path, "time [s],q [furlong]\n0,1\n0.1,2\n"))
    assert err.code == Code.UNKNOWN_UNIT and err.problem.channel == "q" and err.problem.row == 1
    assert "rec.csv" in str(err) and "'q'" in str(err) and "furlong" in str(err)


def test_missing_unit(tmp_path: Path) -> None:
    err = fail(write(tmp_path, "time [s],q\n0,1\n0.1,2\n"))
    assert err.code == Code.MISSING_UNIT and err.problem.channel == "q" and err.problem.row == 1
    assert "rec.csv" in str(err) and "'q'" in str(err)
    # the units argument supplies it (keyed by file column or canonical name)
    assert read_csv(tmp_path / "rec.csv", units={"q": "rad/s"}).units["q"] == "deg/s"


def test_unit_mismatch(tmp_path: Path) -> None:
    err = fail(write(tmp_path, "time [s],Pitch rate [ft]\n0,1\n0.1,2\n"), mapping={"Pitch rate": "q"})
    assert err.code == Code.UNIT_MISMATCH and err.problem.row == 1
    assert err.problem.channel == "q" and err.problem.column == "Pitch rate"
    assert "rec.csv" in str(err) and "'q'" in str(err) and "'Pitch rate'" in str(err)


def test_duplicate_column(tmp_path: Path) -> None:
    err = fail(write(tmp_path, "time [s],q_a [deg/s],q_b [deg/s]\n0,1,1\n0.1,2,2\n"),
               mapping={"q_a": "q", "q_b": "q"})
    assert err.code == Code.DUPLICATE_COLUMN and err.problem.channel == "q"
    assert err.problem.column == "q_b" and err.problem.row == 1
    assert "rec.csv" in str(err) and "'q_a'" in str(err) and "'q_b'" in str(err)


@pytest.mark.parametrize("text", ["", "\n\n", "# name: x\n", "time [s],q [deg/s]\n"])
def test_empty_file(tmp_path: Path, text: str) -> None:
    err = fail(write(tmp_path, text))
    assert err.code == Code.EMPTY_FILE and "rec.csv" in str(err)


def test_not_csv(tmp_path: Path) -> None:
    p = tmp_path / "rec.csv"
    p.write_bytes(b"time [s],q [deg/s]\n0,1\n\xff\xfe\x80,2\n")
    err = fail(p)
    assert err.code == Code.NOT_CSV and err.problem.row == 3 and "rec.csv" in str(err)
    p.write_bytes(b"\x00\x01\x02binary")
    assert fail(p).code == Code.NOT_CSV


def test_not_hdf5(tmp_path: Path) -> None:
    err = fail(write(tmp_path, "time [s],q [deg/s]\n0,1\n", "rec.h5"))
    assert err.code == Code.NOT_HDF5 and "rec.h5" in str(err)
    p = tmp_path / "broken.csv"  # the signature decides, whatever the name
    p.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\x00" * 200)
    err = fail(p)
    assert err.code == Code.NOT_HDF5 and "broken.csv" in str(err)


def test_hdf5_missing_group(tmp_path: Path) -> None:
    p = tmp_path / "rec.h5"
    with h5py.File(p, "w") as f:
        f.attrs["flightid-record"] = 1
        f.create_group("other")
    err = fail(p)
    assert err.code == Code.HDF5_MISSING_GROUP and "rec.h5" in str(err)
    with h5py.File(p, "w") as f:
        g = f.create_group("records/a")
        g["time"] = np.arange(5) * 0.1
    with pytest.raises(FlightIdError) as exc:
        read_hdf5(p, name="b")
    assert exc.value.code == Code.HDF5_MISSING_GROUP and "records/b" in str(exc.value)


@pytest.mark.parametrize("maneuver,duration_s,short", [
    ("sweep", 8.0, True), ("sweep", 19.9, True), ("sweep", 20.0, False), ("multisine", 12.0, True),
    ("doublet", 2.0, True), ("3211", 4.0, True), ("multistep", 8.0, False), ("pulse", 1.0, True),
    ("lss", 9.0, True), ("shss", 4.0, True), ("trim", 0.5, True), ("trim", 1.0, False),
    ("other", 0.1, False)])
def test_short_record_reads_with_a_warning(tmp_path: Path, maneuver: str, duration_s: float,
                                           short: bool) -> None:
    """No maneuver has a minimum length: a record short for its method reads, with a warning."""
    n = int(round(duration_s / 0.1)) + 1
    p = write(tmp_path, f"# maneuver: {maneuver}\ntime [s],q [deg/s]\n"
              + "".join(f"{i * 0.1!r},0\n" for i in range(n)))
    rec = read_csv(p)
    assert rec.duration_s == pytest.approx(duration_s)
    warnings = record_warnings(rec)
    assert bool(warnings) == short
    if short:
        assert maneuver in warnings[0] and "short" in warnings[0]


def test_one_sample_determines_nothing(tmp_path: Path) -> None:
    p = write(tmp_path, "# maneuver: doublet\ntime [s],q [deg/s]\n0.0,1.0\n")
    err = fail(p)
    assert err.code == Code.RECORD_TOO_SHORT and "rec.csv" in str(err)


def test_file_too_large(tmp_path: Path) -> None:
    p = write(tmp_path, HEAD + rows(50))
    err = fail(p, max_bytes=100)
    assert err.code == Code.FILE_TOO_LARGE and "rec.csv" in str(err) and "100" in str(err)
    assert read_csv(p, max_bytes=10_000).n_samples == 50


@pytest.mark.parametrize("line,field", [("# maneuver: loop", "maneuver"), ("# axis: sideways", "axis"),
                                        ("# flightid-record: 7", "flightid-record")])
def test_bad_metadata(tmp_path: Path, line: str, field: str) -> None:
    err = fail(write(tmp_path, line + "\ntime [s],q [deg/s]\n0,1\n0.1,2\n"))
    assert err.code == Code.BAD_METADATA and err.problem.field == field
    assert "rec.csv" in str(err) and f"'{field}'" in str(err)


def test_bad_metadata_from_request(tmp_path: Path) -> None:
    p = write(tmp_path, "time [s],q [deg/s]\n0,1\n0.1,2\n")
    with pytest.raises(FlightIdError) as exc:
        read_csv(p, metadata={"maneuver": "barrel roll"})
    assert exc.value.code == Code.BAD_METADATA and "rec.csv" in str(exc.value)


def test_ragged_row(tmp_path: Path) -> None:
    err = fail(write(tmp_path, HEAD + "0.0,1,2\n0.01,1\n"))
    assert err.code == Code.RAGGED_ROW and err.problem.row == 5
    assert "rec.csv" in str(err) and "row 5" in str(err)


@pytest.mark.parametrize("cell", ["abc", "", "1,5e"])
def test_not_a_number(tmp_path: Path, cell: str) -> None:
    text = HEAD + f'0.0,1,2\n0.01,"{cell}",2\n' if "," in cell else HEAD + f"0.0,1,2\n0.01,{cell},2\n"
    err = fail(write(tmp_path, text))
    assert err.code == Code.NOT_A_NUMBER and err.problem.row == 5
    assert err.problem.column == "dlon" and err.problem.channel == "dlon"
    assert "rec.csv" in str(err) and "row 5" in str(err) and "'dlon'" in str(err)


def test_missing_file(tmp_path: Path) -> None:
    err = fail(tmp_path / "nope.csv")
    assert err.code == Code.MISSING_FILE and "nope.csv" in str(err)


def test_codes_are_distinct() -> None:
    values = [c.value for c in Code]
    assert len(values) == len(set(values))


def test_problem_serializes_for_the_api(tmp_path: Path) -> None:
    import json

    err = fail(write(tmp_path, HEAD + "0.0,1,2\n0.01,abc,2\n"))
    doc = json.loads(json.dumps(err.problem.as_dict()))
    assert doc == {"code": "not_a_number", "message": "cannot read 'abc' as a number",
                   "file": "rec.csv", "row": 5, "column": "dlon", "channel": "dlon"}
