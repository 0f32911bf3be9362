"""Every class of bad record upload: a 4xx problem document with its code and place, and nothing
stored (no row, no file under DATA_DIR/files, no temporary file)."""

from __future__ import annotations

import pytest
from apihelpers import MAX_UPLOAD, assert_problem


def rows(n: int = 50, dt: float = 0.02, t=None) -> list[str]:
    times = t if t is not None else [i * dt for i in range(n)]
    return [f"{x!r},{0.1 * i!r}" for i, x in enumerate(times)]


def csv(header: str, body: list[str]) -> bytes:
    return ("\n".join([header, *body]) + "\n").encode()


def hdf5_without_records() -> bytes:
    """A valid HDF5 file whose groups are not the record format's (/records or a group with a
    time dataset)."""
    import io

    import h5py
    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        f.create_group("junk").create_dataset("x", data=[1.0, 2.0])
    return buf.getvalue()


GOOD_T = [i * 0.02 for i in range(50)]
CASES = {
    # name: (filename, content, status, code, expected place)
    "missing_time": ("a.csv", csv("de [deg],q [deg/s]", rows()), 422, "missing_time", {"file": "a.csv"}),
    "time_not_increasing": ("b.csv", csv("time [s],q [deg/s]", rows(t=GOOD_T[:20] + [GOOD_T[18]] + GOOD_T[21:])),
                            422, "time_not_increasing", {"file": "b.csv", "row": 22}),
    "nonuniform_sampling": ("c.csv", csv("time [s],q [deg/s]", rows(t=GOOD_T[:30] + [x + 0.005 for x in GOOD_T[30:]])),
                            422, "nonuniform_sampling", {"file": "c.csv", "row": 32}),
    "non_finite": ("d.csv", csv("time [s],q [deg/s]", rows()[:10] + ["0.2,nan"] + rows()[11:]),
                   422, "non_finite", {"file": "d.csv", "channel": "q", "row": 12}),
    "non_finite_inf": ("d2.csv", csv("time [s],q [deg/s]", rows()[:7] + ["0.14,-inf"] + rows()[8:]),
                       422, "non_finite", {"file": "d2.csv", "channel": "q", "row": 9}),
    "unknown_unit": ("e.csv", csv("time [s],q [furlong/s]", rows()), 422, "unknown_unit", {"file": "e.csv", "column": "q"}),
    "missing_unit": ("f.csv", csv("time [s],q", rows()), 422, "missing_unit", {"file": "f.csv"}),
    "duplicate_column": ("g.csv", csv("time [s],q [deg/s],q [deg/s]", [r + ",1.0" for r in rows()]), 422,
                         "duplicate_column", {"file": "g.csv"}),
    "empty_file": ("h.csv", b"", 422, "empty_file", {"file": "h.csv"}),
    "not_csv": ("i.csv", b"\x00\x01\x02binary\x00garbage", 422, "not_csv", {"file": "i.csv"}),
    "not_hdf5": ("j.h5", csv("time [s],q [deg/s]", rows()), 422, "not_hdf5", {"file": "j.h5"}),
    "hdf5_missing_group": ("m.h5", hdf5_without_records(), 422, "hdf5_missing_group", {"file": "m.h5"}),
    "record_too_short": ("n.csv", csv("# maneuver: sweep\ntime [s],q [deg/s]", ["0.0,1.0"]), 422,
                         "record_too_short", {"file": "n.csv", "row": 3}),
    "file_too_large": ("k.csv", b"time [s],q [deg/s]\n" + b"0.0,1.0\n" * (MAX_UPLOAD // 8 + 10), 413, "file_too_large", {}),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_upload_is_a_problem_and_leaves_nothing(service, case):
    filename, content, status, code, place = CASES[case]
    r = service.client.post("/api/records", files={"file": (filename, content, "text/csv")})
    body = assert_problem(r, status, code)
    print(case, "->", body)
    for key, value in place.items():
        assert body.get(key) == value, (key, body)
    assert service.count("record") == 0 and service.count("file") == 0
    assert service.stored_files() == [] and service.tmp_leftovers() == []


def test_too_large_without_content_length_is_stopped_while_streaming(service, tmp_path):
    """The size check of the stream itself (not only the Content-Length guard)."""
    import io

    from flightid.api.services.uploads import receive
    from flightid.errors import FlightIdError
    with pytest.raises(FlightIdError) as err:
        receive(io.BytesIO(b"x" * 1000), tmp_path / "big.csv", max_bytes=999)
    assert err.value.code == "file_too_large" and not (tmp_path / "big.csv").stat().st_size > 999


def test_bad_request_fields_are_422_problems(service):
    assert_problem(service.client.post("/api/records"), 422, "invalid_request")
    assert_problem(service.client.post("/api/records", files={"file": ("a.csv", b"x")}, data={"campaign_id": "abc"}),
                   422, "invalid_request")
    r = service.client.post("/api/records", files={"file": ("a.csv", csv("time [s],q [deg/s]", rows()))},
                            data={"campaign_id": "99"})
    assert_problem(r, 404, "not_found")
    assert service.stored_files() == [] and service.tmp_leftovers() == []
