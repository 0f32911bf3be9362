"""The path rule for names from outside (``flightid.io.paths``), the manifest's record files under
it (also for the library and the command line), and the HDF5 reader's refusals and limits."""

from __future__ import annotations

import os
from pathlib import Path

import h5py
import numpy as np
import pytest

from flightid.errors import FlightIdError
from flightid.io.campaign import RecordEntry, load_campaign, validate_campaign, write_campaign
from flightid.io.paths import inside, safe_name
from flightid.io.records import Code, Hdf5Limits, Record, file_columns, read_hdf5, read_records, write_hdf5
from manifests import AIRCRAFT, record_table
from manifests import manifest as manifest_text

SAFE = {"a.csv": "a.csv", "records/a.csv": "records/a.csv", "./records//a.csv": "records/a.csv",
        "records\\a.csv": "records/a.csv", "a..b.csv": "a..b.csv", "..a.csv": "..a.csv",
        "Flug 3 (ä).csv": "Flug 3 (ä).csv"}
UNSAFE = ["/etc/passwd", "\\\\server\\share\\a.csv", "C:\\data\\a.csv", "c:a.csv", "../a.csv",
          "records/../../a.csv", "records\\..\\a.csv", "a/..", "a\x00.csv", "a\nb.csv", "a\rb",
          "a\x7f.csv", "a\x85.csv", "", ".", "./", "x" * 256, "a/" * 600 + "b", "\udcff.csv", 3, None]


@pytest.mark.parametrize("name", sorted(SAFE))
def test_safe_names_are_kept(name):
    assert safe_name(name) == SAFE[name]


@pytest.mark.parametrize("name", UNSAFE, ids=repr)
def test_unsafe_names_are_refused_not_rewritten(name):
    with pytest.raises(FlightIdError) as err:
        safe_name(name, field="f")
    assert err.value.code == Code.UNSAFE_PATH == "unsafe_path" and err.value.problem.field == "f"


def test_inside_resolves_symlinks(tmp_path):
    root = tmp_path / "root"
    (root / "sub").mkdir(parents=True)
    (tmp_path / "secret").write_text("s")
    (root / "out").symlink_to(tmp_path)
    (root / "in").symlink_to(root / "sub")
    assert inside(root, "sub/a.csv") == (root / "sub" / "a.csv").resolve()
    assert inside(root, "in/a.csv") == (root / "sub" / "a.csv").resolve()  # a link that stays inside
    with pytest.raises(FlightIdError) as err:
        inside(root, "out/secret")
    assert err.value.code == "unsafe_path" and "symbolic link" in err.value.problem.message
    (root / "loop").symlink_to(root / "loop")
    with pytest.raises(FlightIdError):
        inside(root, "loop/x")


# --- the manifest ------------------------------------------------------------------------------

def manifest(root: Path, *files: str) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    text = manifest_text(*(record_table(f, maneuver="other") for f in files), head=AIRCRAFT)
    (root / "campaign.toml").write_text(text)
    return root / "campaign.toml"


def record(name: str = "r") -> Record:
    t = np.arange(100) * 0.02
    return Record(name, t, {"q": np.sin(t)}, {"q": "deg/s"}, {})


def test_a_manifest_cannot_name_files_outside_its_folder(tmp_path):
    """Also for the library and the command line: a manifest cannot read /etc/passwd."""
    outside = tmp_path / "secret.csv"
    outside.write_text("time [s],q [rad/s]\n0,1\n0.02,2\n")
    for name in ("/etc/passwd", str(outside), "../secret.csv", "sub/../../secret.csv"):
        path = manifest(tmp_path / "c", name)
        for check in (lambda p=path: load_campaign(p), lambda p=path: load_campaign(p, check_files=False)):
            with pytest.raises(FlightIdError) as err:
                check()
            assert err.value.code == "unsafe_path", err.value
            assert err.value.problem.field == "record[1].file" and err.value.problem.file == "campaign.toml"
        assert [p.code for p in validate_campaign(path)] == ["unsafe_path"]


def test_a_symlink_out_of_the_campaign_folder_is_refused(tmp_path):
    root = tmp_path / "c"
    path = manifest(root, "data/r.csv")
    (tmp_path / "elsewhere").mkdir()
    from flightid.io.records import write_csv
    write_csv(record(), tmp_path / "elsewhere" / "r.csv")
    (root / "data").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(FlightIdError) as err:
        load_campaign(path)
    assert err.value.code == "unsafe_path" and err.value.problem.field == "record[1].file"


def test_missing_file_message_names_no_server_path(tmp_path):
    path = manifest(tmp_path / "c", "records/absent.csv")
    with pytest.raises(FlightIdError) as err:
        load_campaign(path)
    assert err.value.code == "missing_file" and err.value.problem.file == "records/absent.csv"
    assert str(tmp_path) not in str(err.value)


def test_write_campaign_refuses_unsafe_record_files(tmp_path):
    from flightid.aircraft import Geometry
    geo = Geometry(name="x", wing_area_ft2=300.0, span_ft=30.0, chord_ft=11.32)
    with pytest.raises(FlightIdError) as err:
        write_campaign(tmp_path / "campaign.toml", aircraft=geo, records=[RecordEntry(file="../x.csv")])
    assert err.value.code == "unsafe_path" and not (tmp_path / "campaign.toml").exists()


# --- HDF5 --------------------------------------------------------------------------------------

def h5_with(tmp_path: Path, build) -> Path:
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / "x.h5"
    write_hdf5([record("a"), record("b")], path)
    with h5py.File(path, "a") as f:
        build(f)
    return path


def refused(path: Path, code: str, limits: Hdf5Limits | None = None) -> FlightIdError:
    for read in (lambda: read_hdf5(path, limits=limits), lambda: read_records(path, limits=limits),
                 lambda: file_columns(path, limits=limits)):
        with pytest.raises(FlightIdError) as err:
            read()
        assert err.value.code == code, err.value
    return err.value


def test_hdf5_external_links_and_storage_are_refused(tmp_path):
    other = tmp_path / "other.h5"
    write_hdf5([record("secret")], other)
    raw = tmp_path / "raw.bin"
    raw.write_bytes(np.zeros(100).tobytes())
    builds = {
        "link": lambda f: f["records/a"].__setitem__("p", h5py.ExternalLink(str(other), "/records/secret/q")),
        "group": lambda f: f.__setitem__("more", h5py.ExternalLink(str(other), "/records")),
        "storage": lambda f: f["records/a"].create_dataset("p", shape=(100,), dtype="<f8",
                                                           external=[(str(raw), 0, 800)]),
    }
    for name, build in builds.items():
        err = refused(h5_with(tmp_path / name, build), "unsafe_hdf5")
        assert err.problem.file == "x.h5" and err.problem.column.startswith(("/records/a/p", "/more"))
        assert str(tmp_path) not in str(err)


def test_hdf5_soft_links_inside_the_file_are_fine(tmp_path):
    path = h5_with(tmp_path, lambda f: f.__setitem__("alias", h5py.SoftLink("/records/a")))
    assert [r.name for r in read_hdf5(path)] == ["a", "b"]


def test_hdf5_declared_sizes_are_checked_before_reading(tmp_path):
    huge = h5_with(tmp_path / "huge", lambda f: f["records/a"].create_dataset(
        "p", shape=(4_000_000_000,), dtype="f8", chunks=(4096,)))
    assert huge.stat().st_size < 100_000
    err = refused(huge, "file_too_large")
    assert err.problem.column == "/records/a/p"
    small = Hdf5Limits(values=350)  # two records of 100 samples and one channel: 400 values
    refused(h5_with(tmp_path / "values", lambda f: None), "file_too_large", small)
    assert len(read_hdf5(h5_with(tmp_path / "ok", lambda f: None), limits=Hdf5Limits(values=400))) == 2


def test_hdf5_attribute_sizes(tmp_path):
    limits = Hdf5Limits(attr_bytes=1000)
    err = refused(h5_with(tmp_path / "str", lambda f: f["records/a"].attrs.__setitem__("note", "x" * 1001)),
                  "file_too_large", limits)
    assert err.problem.field == "note" and err.problem.column == "/records/a"
    refused(h5_with(tmp_path / "arr", lambda f: f.attrs.__setitem__("big", np.zeros(200))), "file_too_large", limits)
    refused(h5_with(tmp_path / "vlen", lambda f: f.attrs.__setitem__("many", ["a"] * 300)), "file_too_large", limits)
    ok = h5_with(tmp_path / "ok", lambda f: f["records/a"].attrs.__setitem__("note", "x" * 999))
    assert read_hdf5(ok, limits=limits)[0].metadata["note"] == "x" * 999


def test_hdf5_object_and_record_counts(tmp_path):
    path = h5_with(tmp_path, lambda f: None)  # 1 + 2 * (1 + 2) links, 1 root attribute
    assert len(read_hdf5(path, limits=Hdf5Limits(objects=20, records=2))) == 2
    err = refused(path, "too_many_entries", Hdf5Limits(records=1))
    assert err.problem.column == "/records"
    refused(path, "too_many_entries", Hdf5Limits(objects=5))


def test_hdf5_open_errors_name_no_server_path(tmp_path):
    bad = tmp_path / "deep" / "bad.h5"
    bad.parent.mkdir()
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + b"junk" * 100)
    with pytest.raises(FlightIdError) as err:
        read_hdf5(bad)
    assert err.value.code == "not_hdf5" and str(tmp_path) not in str(err.value)
    assert os.fspath(bad) not in str(err.value)
