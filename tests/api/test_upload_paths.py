"""Issue 17, "files only where they belong": every name a client gives (manifest ``file``,
multipart filename, zip member, the names in an HDF5-embedded manifest) stays inside the upload's
own scratch folder or the upload is refused (422 ``unsafe_path``), and a refused upload leaves no
file anywhere; the store never moves or deletes a file it did not create; HDF5 uploads cannot
reach other files (``unsafe_hdf5``) nor declare sizes beyond the limits; zips are judged from
their directory before a byte is unpacked. Each test of a critical finding fails on the code
before the fix (the `..`/absolute link stayed, the server file was moved, the blob was deleted,
the external link was followed, the bomb was unpacked)."""

from __future__ import annotations

import io
import json
import os
import struct
import subprocess
import sys
import zipfile
import zlib
from pathlib import Path

import h5py
import numpy as np
import pytest
from apihelpers import (
    MANIFEST,
    Service,
    assert_problem,
    bearer,
    campaign_files,
    campaign_zip,
    csv_text,
    manifest_text,
    upload_campaign,
)
from fastapi.testclient import TestClient

from flightid.api.app import create_app
from flightid.api.settings import Settings

SCRATCH_DEPTH = 4
"""Folders from an upload's inbox (DATA_DIR/tmp/<id>/in) up to the test's tmp_path."""


def up(levels: int = SCRATCH_DEPTH) -> str:
    return "../" * levels


def assert_nothing_left(service: Service) -> None:
    assert service.count("campaign") == 0 and service.count("record") == 0 and service.count("file") == 0
    assert service.stored_files() == [] and service.tmp_leftovers() == []


def upload_manifest(service: Service, files: list[str], parts: dict[str, bytes]):
    """The manifest naming ``files`` plus ``parts`` (base name -> content) as multipart."""
    body = [("manifest", ("campaign.toml", manifest_text(files).encode()))]
    body += [("files", (name, content)) for name, content in parts.items()]
    return service.client.post("/api/campaigns/upload", files=body)


@pytest.fixture
def small_service(tmp_path: Path):
    """A service with small zip and HDF5 limits, for the count limits."""
    def make(**limits) -> Service:
        settings = Settings(data_dir=tmp_path / "small", workers=0, max_upload_bytes=2_000_000, **limits)
        app = create_app(settings)
        clients.append((app, TestClient(app, headers=bearer(app.state.flightid.initial_admin_token)).__enter__()))
        return Service(app, clients[-1][1], settings.data_dir)
    clients: list = []
    yield make
    for app, client in clients:
        client.__exit__(None, None, None)
        app.state.flightid.engine.dispose()


# --- manifest file names -------------------------------------------------------------------------

@pytest.mark.parametrize("form", ["absolute", "dotdot"])
def test_manifest_path_outside_the_folder_is_refused_and_not_created(service, tmp_path, form):
    """The reported hole: a manifest ``file`` outside the upload was hard-linked to the uploaded
    bytes before validation, and the link stayed although the upload was refused."""
    target = tmp_path / "outside" / "planted.csv"
    name = str(target) if form == "absolute" else up() + "outside/planted.csv"
    r = upload_manifest(service, [name], {"planted.csv": csv_text(400, name="planted").encode()})
    body = assert_problem(r, 422, "unsafe_path")
    assert body["field"] == "record[1].file" and body["file"] == "campaign.toml", body
    assert not target.exists() and not target.parent.exists()
    assert str(service.data_dir) not in r.text and str(tmp_path) not in body["detail"].replace(name, "")
    assert_nothing_left(service)


@pytest.mark.parametrize("form", ["absolute", "dotdot"])
def test_a_pth_file_cannot_be_planted_in_a_python_environment(service, tmp_path, form):
    """Dropping ``x.pth`` into a site-packages runs its line at the next interpreter start: a
    throwaway venv stands for the server's."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    site = venv / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"
    assert site.is_dir()
    marker = tmp_path / "pwned"
    payload = f"import pathlib; pathlib.Path({str(marker)!r}).write_text('ran')\n".encode()
    name = str(site / "x.pth") if form == "absolute" else up() + site.relative_to(tmp_path).as_posix() + "/x.pth"
    r = upload_manifest(service, [name], {"x.pth": payload})
    assert_problem(r, 422, "unsafe_path")
    assert not (site / "x.pth").exists()
    subprocess.run([str(venv / "bin" / "python"), "-c", "pass"], check=True)
    assert not marker.exists()
    assert_nothing_left(service)


def test_a_manifest_cannot_read_or_move_a_server_file(service, tmp_path):
    """A manifest naming an absolute server path read it into the attacker's campaign and moved
    it into the blob store (``/etc/passwd`` came back in a message, and was gone)."""
    secret = tmp_path / "secret.csv"
    secret.write_text(csv_text(400, name="secret"))  # a valid record: the old code stored it
    before = secret.read_bytes()
    passwd = tmp_path / "passwd"
    passwd.write_text("root:x:0:0:root:/root:/bin/bash\n")
    for victim in (secret, passwd):
        for name in (str(victim), up() + victim.name):
            r = upload_manifest(service, [name], {})
            body = assert_problem(r, 422, "unsafe_path")
            assert "root:x" not in r.text and str(service.data_dir) not in r.text, body
    assert secret.read_bytes() == before and passwd.read_text().startswith("root:x:0:0")
    assert_nothing_left(service)


def test_a_manifest_cannot_name_another_campaigns_blob(service):
    """Naming ``DATA_DIR/files/ab/cdef...`` deleted that blob (the store unlinked the 'temporary'
    file it was given because an identical blob existed: itself)."""
    first = upload_campaign(service.client)
    blobs = service.stored_files()
    sha = first["files"]["records/tp3_doublet_1.csv"]
    blob = service.data_dir / "files" / sha[:2] / sha[2:]
    assert blob in blobs
    content = blob.read_bytes()
    for name in (str(blob), up(3) + f"files/{sha[:2]}/{sha[2:]}"):
        r = upload_manifest(service, [name], {})
        assert_problem(r, 422, "unsafe_path")
    assert blob.read_bytes() == content and service.stored_files() == blobs
    assert service.count("campaign") == 1 and service.tmp_leftovers() == []
    rec = service.client.get("/api/records", params={"campaign_id": first["id"]}).json()[0]
    ch = service.client.get(f"/api/records/{rec['id']}/channels", params={"names": "q"})
    assert ch.status_code == 200 and ch.json()["n_samples"] == 1000


@pytest.mark.parametrize("name", ["records/../../x.csv", "/tmp/x.csv", "C:\\x.csv", "..\\..\\x.csv",
                                  "a\x00.csv", "a\nb.csv", "a\x1b.csv", ".", "x" * 300 + ".csv"])
def test_unsafe_manifest_names_in_a_zip(service, name):
    files = campaign_files(1)
    files["campaign.toml"] = manifest_text([json.dumps(name)[1:-1]])  # TOML basic-string escapes
    r = service.client.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(files))})
    body = assert_problem(r, 422, "unsafe_path")
    assert body["field"] == "record[1].file", body
    assert_nothing_left(service)


def test_browser_base_names_are_still_placed_without_links(service):
    """Browsers send base names: the manifest's ``records/x.csv`` is found as the upload
    ``x.csv``, read from where it was received (no link made), stored under the manifest's name."""
    files = campaign_files()
    parts = {name.rsplit("/", 1)[-1]: text.encode() for name, text in files.items() if name != "campaign.toml"}
    r = upload_manifest(service, list(files)[1:], parts)
    assert r.status_code == 201, r.text
    assert set(r.json()["files"]) == {"campaign.toml", "records/tp3_doublet_1.csv", "records/tp3_doublet_2.csv"}
    assert all(os.stat(p).st_nlink == 1 for p in service.stored_files()) and service.tmp_leftovers() == []


# --- multipart and zip member names --------------------------------------------------------------

def raw_multipart(field: str, filename: bytes, content: bytes) -> tuple[bytes, dict[str, str]]:
    """A multipart body with the filename bytes as sent (httpx would percent-escape controls)."""
    boundary = b"flightidboundary"
    body = (b"--" + boundary + b"\r\nContent-Disposition: form-data; name=\"" + field.encode() +
            b"\"; filename=\"" + filename + b"\"\r\nContent-Type: text/csv\r\n\r\n" + content +
            b"\r\n--" + boundary + b"--\r\n")
    return body, {"content-type": f"multipart/form-data; boundary={boundary.decode()}"}


UNSAFE_FILENAMES = [b"../x.csv", b"../../../../evil.csv", b"/etc/evil.csv", b"a\x00.csv", b"a\x01b.csv",
                    b"sub/../../x.csv", b"..\\..\\x.csv"]


@pytest.mark.parametrize("filename", UNSAFE_FILENAMES)
@pytest.mark.parametrize("url,field", [("/api/records", "file"), ("/api/campaigns/upload", "files"),
                                       ("/api/dashboard/records/preview", "file")])
def test_unsafe_multipart_filenames_are_refused(service, tmp_path, url, field, filename):
    body, headers = raw_multipart(field, filename, csv_text(400).encode())
    r = service.client.post(url, content=body, headers=headers)
    assert_problem(r, 422, "unsafe_path")
    assert not (tmp_path / "evil.csv").exists() and not (service.data_dir / "x.csv").exists()
    assert_nothing_left(service)


def test_record_upload_keeps_a_safe_base_name(service):
    r = service.client.post("/api/records", files={"file": ("flights/day1/tp3_doublet_1.csv", csv_text(400).encode())})
    assert r.status_code == 201, r.text
    assert r.json()["file"]["original_name"] == "tp3_doublet_1.csv"


def test_zip_member_names_are_checked_before_unpacking(service, tmp_path):
    files = campaign_files(1)
    for bad in ["/abs/evil.txt", "demo/../../evil.txt", "demo\\..\\..\\evil.txt"]:  # (zipfile cuts names at NUL)
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as zf:
            for rel, text in files.items():
                zf.writestr(f"demo/{rel}", text)
            zf.writestr(bad, "x")
        r = service.client.post("/api/campaigns/upload", files={"files": ("c.zip", buf.getvalue())})
        assert_problem(r, 422, "unsafe_path")
    assert not (service.data_dir.parent / "evil.txt").exists() and not Path("/abs").exists()
    assert_nothing_left(service)


@pytest.mark.filterwarnings("ignore:Duplicate name")
def test_duplicate_names_are_refused_not_overwritten(service):
    files = campaign_files(1)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for rel, text in files.items():
            zf.writestr(rel, text)
        zf.writestr("records/tp3_doublet_1.csv", "other content")
    assert_problem(service.client.post("/api/campaigns/upload", files={"files": ("c.zip", buf.getvalue())}),
                   422, "duplicate_file")
    parts = [("files", ("a.csv", b"1")), ("files", ("a.csv", b"2"))]
    assert_problem(service.client.post("/api/campaigns/upload", files=parts), 422, "duplicate_file")
    assert_nothing_left(service)


# --- zips ----------------------------------------------------------------------------------------

def zip_bomb(name: str, n_mib: int, members: int = 1) -> bytes:
    """A zip of ``members`` members (``name`` formatted with the index) of ``n_mib`` MiB of
    zeros each, about 1/1000 of that packed (deflate's best): the same full-flush deflate block
    repeated, so it is built in well under a second."""
    block = b"\0" * (1 << 20)
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    data = (c.compress(block) + c.flush(zlib.Z_FULL_FLUSH)) * n_mib + c.flush()
    crc = 0
    for _ in range(n_mib):
        crc = zlib.crc32(block, crc)
    size = n_mib << 20
    body, directory = b"", b""
    for i in range(members):
        fn = name.format(i).encode()
        offset = len(body)
        body += struct.pack("<4s5H3L2H", b"PK\x03\x04", 20, 0, 8, 0, 0, crc, len(data), size, len(fn), 0) + fn + data
        directory += struct.pack("<4s6H3L5H2L", b"PK\x01\x02", 20, 20, 0, 8, 0, 0, crc, len(data), size, len(fn),
                                 0, 0, 0, 0, 0, offset) + fn
    end = struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, members, members, len(directory), len(body), 0)
    return body + directory + end


def count_written(monkeypatch) -> list[int]:
    """Bytes each ``receive`` call wrote (the upload itself and every unpacked member)."""
    from flightid.api.services import uploads
    written: list[int] = []
    real = uploads.receive

    def spy(stream, dest, *a, **kw):
        try:
            return real(stream, dest, *a, **kw)
        finally:
            written.append(dest.stat().st_size if dest.exists() else 0)
    monkeypatch.setattr(uploads, "receive", spy)
    return written


def test_a_zip_bomb_is_refused_before_it_is_unpacked(service, monkeypatch):
    """0.6 MB that unpack to 600 MiB: refused from the zip's directory, nothing unpacked."""
    bomb = zip_bomb("demo/records/zeros.csv", 600)
    assert len(bomb) < 700_000
    written = count_written(monkeypatch)
    r = service.client.post("/api/campaigns/upload", files={"files": ("bomb.zip", bomb)})
    body = assert_problem(r, 413, "file_too_large")
    assert body["file"] == "records/zeros.csv", body
    assert sum(written) <= len(bomb), written
    assert_nothing_left(service)


def test_the_ratio_limit_holds_under_the_size_limits(tmp_path, monkeypatch):
    """With the default 200 MB per file, 150 MiB of zeros pass the size limits; the compression
    ratio refuses them unpacked."""
    settings = Settings(data_dir=tmp_path / "data", workers=0)
    assert settings.max_upload_bytes > 150 << 20
    app = create_app(settings)
    written = count_written(monkeypatch)
    with TestClient(app, headers=bearer(app.state.flightid.initial_admin_token)) as client:
        bomb = zip_bomb("zeros.csv", 150)
        body = assert_problem(client.post("/api/campaigns/upload", files={"files": ("b.zip", bomb)}), 413,
                              "file_too_large")
        assert "zip bomb" in body["detail"] and sum(written) <= len(bomb)
    app.state.flightid.engine.dispose()


def test_many_small_bomb_members_are_refused_by_the_whole_zip_ratio(service, monkeypatch):
    """600 members of 1 MiB (each under the per-member ratio floor and the 2 MB file limit):
    the whole zip's ratio refuses them, nothing unpacked."""
    bomb = zip_bomb("demo/r{}.csv", 1, members=600)
    written = count_written(monkeypatch)
    body = assert_problem(service.client.post("/api/campaigns/upload", files={"files": ("b.zip", bomb)}), 413,
                          "file_too_large")
    assert "zip bomb" in body["detail"] and body["file"] == "b.zip" and sum(written) <= len(bomb), body
    assert_nothing_left(service)


def test_too_many_zip_members(small_service):
    service = small_service(max_zip_members=20)
    files = {f"records/r{i}.csv": "x" for i in range(25)} | {"campaign.toml": "x"}
    body = assert_problem(service.client.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(files))}),
                          413, "too_many_entries")
    assert "26" in body["detail"] or "27" in body["detail"], body
    assert_nothing_left(service)


def corrupt_zip() -> bytes:
    """A zip whose directory is fine and whose member data is damaged (CRC fails on reading)."""
    files = campaign_files(1)
    data = bytearray(campaign_zip(files))
    start = data.index(b"time [s]")
    data[start:start + 8] = b"XXXXXXXX"
    return bytes(data)


def encrypted_flag_zip() -> bytes:
    data = bytearray(campaign_zip(campaign_files(1)))
    for sig, flag_at in ((b"PK\x03\x04", 6), (b"PK\x01\x02", 8)):
        i = data.find(sig)
        while i >= 0:
            data[i + flag_at] |= 1
            i = data.find(sig, i + 4)
    return bytes(data)


@pytest.mark.parametrize("case", ["empty", "corrupt", "encrypted", "truncated_directory"])
def test_broken_zips_are_named_problems(service, case):
    empty = io.BytesIO()
    zipfile.ZipFile(empty, "w").close()
    good = campaign_zip(campaign_files(1))
    body = {"empty": empty.getvalue(), "corrupt": corrupt_zip(), "encrypted": encrypted_flag_zip(),
            "truncated_directory": good[:good.index(b"PK\x01\x02") + 10] + good[-22:]}[case]
    r = service.client.post("/api/campaigns/upload", files={"files": ("c.zip", body)})
    assert 400 <= r.status_code < 500, r.text
    assert_problem(r, r.status_code, r.json()["code"])
    assert r.json()["code"] in ("bad_archive", "missing_manifest"), r.json()
    assert_nothing_left(service)


# --- HDF5 ----------------------------------------------------------------------------------------

def record_h5(path: Path, n: int = 400) -> Path:
    from flightid.io.records import read_csv, write_hdf5
    csv_path = path.with_suffix(".csv")
    csv_path.write_text(csv_text(n, name=path.stem))
    write_hdf5([read_csv(csv_path)], path)
    return path


def hostile_h5(tmp_path: Path, kind: str) -> bytes:
    """An HDF5 upload reaching another file of the server (``target.h5``, a valid record file
    outside the data directory) or declaring more than it holds."""
    target = record_h5(tmp_path / "target.h5")
    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        if kind == "external_link":
            f["records"] = h5py.ExternalLink(str(target), "/records")
        elif kind == "external_link_deep":
            g = f.create_group("records/r1")
            g.create_dataset("time", data=np.arange(400) * 0.02).attrs["units"] = "s"
            g["q"] = h5py.ExternalLink(str(target), "/records/target/q")
        elif kind == "external_storage":
            raw = tmp_path / "raw.bin"
            raw.write_bytes(np.arange(400, dtype="<f8").tobytes())
            g = f.create_group("records/r1")
            g.create_dataset("time", data=np.arange(400) * 0.02).attrs["units"] = "s"
            g.create_dataset("q", shape=(400,), dtype="<f8", external=[(str(raw), 0, 3200)])
        elif kind == "virtual":
            layout = h5py.VirtualLayout(shape=(400,), dtype="f8")
            layout[:] = h5py.VirtualSource(str(target), "/records/target/q", shape=(400,))
            g = f.create_group("records/r1")
            g.create_dataset("time", data=np.arange(400) * 0.02).attrs["units"] = "s"
            g.create_virtual_dataset("q", layout)
    return buf.getvalue()


@pytest.mark.parametrize("kind", ["external_link", "external_link_deep", "external_storage", "virtual"])
def test_hdf5_cannot_reach_other_files(service, tmp_path, kind):
    content = hostile_h5(tmp_path, kind)
    r = service.client.post("/api/records", files={"file": ("x.h5", content)})
    body = assert_problem(r, 422, "unsafe_hdf5")
    assert body["file"] == "x.h5" and str(tmp_path) not in r.text, body
    assert_nothing_left(service)


def test_hdf5_campaign_with_an_external_link_is_refused(service, tmp_path):
    content = io.BytesIO(hostile_h5(tmp_path, "external_link"))
    with h5py.File(content, "a") as f:
        f.attrs["campaign.toml"] = MANIFEST + '\n[[record]]\nfile = "all.h5"\nname = "target"\nmaneuver = "doublet"\n'
    r = service.client.post("/api/campaigns/upload", files={"files": ("all.h5", content.getvalue())})
    assert_problem(r, 422, "unsafe_hdf5")
    assert_nothing_left(service)


def test_hdf5_embedded_manifest_names_obey_the_path_rule(service, tmp_path):
    h5 = record_h5(tmp_path / "all.h5")
    with h5py.File(h5, "a") as f:
        f.attrs["campaign.toml"] = MANIFEST + f'\n[[record]]\nfile = "{up()}all.h5"\nmaneuver = "doublet"\n'
    r = service.client.post("/api/campaigns/upload", files={"files": ("all.h5", h5.read_bytes())})
    assert assert_problem(r, 422, "unsafe_path")["field"] == "record[1].file"
    assert_nothing_left(service)


def test_hdf5_huge_declared_shape_is_refused_before_reading(service):
    """32 GB declared in a few kB (chunked, nothing written: the fill value stands for it)."""
    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        g = f.create_group("records/r1")
        g.create_dataset("time", shape=(4_000_000_000,), dtype="f8", chunks=(4096,))
        g.create_dataset("q", shape=(4_000_000_000,), dtype="f8", chunks=(4096,))
    assert len(buf.getvalue()) < 100_000
    r = service.client.post("/api/records", files={"file": ("huge.h5", buf.getvalue())})
    body = assert_problem(r, 413, "file_too_large")
    assert body["column"] in ("/records/r1/time", "/records/r1/q"), body
    r = service.client.post("/api/dashboard/records/preview", files={"file": ("huge.h5", buf.getvalue())})
    assert r.status_code == 200 and r.json()["problems"][0]["code"] == "file_too_large", r.text
    assert_nothing_left(service)


def test_hdf5_large_attribute_is_refused(service, tmp_path):
    h5 = record_h5(tmp_path / "r.h5")
    with h5py.File(h5, "a") as f:
        f["records/r"].attrs["notes"] = "x" * 1_500_000
    body = assert_problem(service.client.post("/api/records", files={"file": ("r.h5", h5.read_bytes())}),
                          413, "file_too_large")
    assert body["field"] == "notes" and body["column"] == "/records/r", body
    assert_nothing_left(service)


def test_hdf5_record_count_limit(small_service, tmp_path):
    service = small_service(max_hdf5_records=3)
    from flightid.io.records import read_csv, write_hdf5
    recs = []
    for i in range(4):
        p = tmp_path / f"r{i}.csv"
        p.write_text(csv_text(200, name=p.stem))
        recs.append(read_csv(p))
    write_hdf5(recs, tmp_path / "many.h5")
    body = assert_problem(service.client.post("/api/records", files={"file": ("many.h5", (tmp_path / "many.h5").read_bytes())}),
                          413, "too_many_entries")
    assert body["column"] == "/records", body
    assert_nothing_left(service)


# --- the store -----------------------------------------------------------------------------------

def test_the_store_moves_only_its_own_temporary_files(tmp_path):
    from flightid.db.store import BlobStore
    store = BlobStore(tmp_path / "data")
    outside = tmp_path / "outside.csv"
    outside.write_bytes(b"abc")
    sha, size, created = store.put(outside)
    assert created and size == 3 and outside.read_bytes() == b"abc" and store.path(sha).read_bytes() == b"abc"
    assert store.put(store.path(sha)) == (sha, 3, False)  # the blob itself: neither moved nor deleted
    assert store.path(sha).read_bytes() == b"abc"
    store.tmp_dir.mkdir(parents=True, exist_ok=True)
    own = store.tmp_dir / "t"
    own.write_bytes(b"abc")
    assert store.put(own)[2] is False and not own.exists()  # stored already: the temporary file goes
    own.write_bytes(b"new")
    assert store.put(own)[2] is True and not own.exists()
    linked = tmp_path / "linked"  # a hard link in tmp to a file elsewhere: copied, both names kept
    linked.write_bytes(b"linked")
    os.link(linked, store.tmp_dir / "l")
    (store.tmp_dir / "s").symlink_to(tmp_path / "outside.csv")
    for name in ("l", "s"):
        sha = store.put(store.tmp_dir / name)[0]
        assert os.stat(store.path(sha)).st_nlink == 1 and (store.tmp_dir / name).exists()
    assert linked.read_bytes() == b"linked" and outside.read_bytes() == b"abc"


def test_a_failed_upload_removes_only_the_blobs_it_created(service, monkeypatch):
    files = campaign_files()
    r = service.client.post("/api/records", files={"file": ("r.csv", files["records/tp3_doublet_1.csv"].encode())})
    assert r.status_code == 201, r.text
    before = service.stored_files()
    from flightid.api.services import campaigns

    def fail(*a, **kw):
        raise RuntimeError("injected failure after the files were stored")
    monkeypatch.setattr(campaigns, "record_row", fail)
    with pytest.raises(RuntimeError):
        service.client.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(files))})
    assert service.stored_files() == before and service.count("campaign") == 0 and service.tmp_leftovers() == []


# --- messages --------------------------------------------------------------------------------------

def bad_uploads(tmp_path: Path) -> dict[str, tuple[str, dict]]:
    files = campaign_files(1)
    broken_h5 = b"\x89HDF\r\n\x1a\n" + b"junk" * 100
    return {
        "missing_file": ("/api/campaigns/upload", {"manifest": ("campaign.toml", manifest_text(["records/x.csv"]).encode())}),
        "bad_record": ("/api/campaigns/upload", {"files": ("c.zip", campaign_zip(dict(files, **{
            "records/tp3_doublet_1.csv": "time [s],q [deg/s]\n0.0,1.0\n0.0,2.0\n"})))}),
        "broken_hdf5": ("/api/records", {"file": ("b.h5", broken_h5)}),
        "broken_hdf5_campaign": ("/api/campaigns/upload", {"files": ("b.h5", broken_h5)}),
        "corrupt_zip": ("/api/campaigns/upload", {"files": ("c.zip", corrupt_zip())}),
        "external_link": ("/api/records", {"file": ("x.h5", hostile_h5(tmp_path, "external_link"))}),
        "unsafe_name": ("/api/campaigns/upload", {"manifest": ("campaign.toml", manifest_text([up() + "x.csv"]).encode())}),
    }


def test_problem_documents_name_no_server_path(service, tmp_path):
    """The 422 for a missing record file used to name the server's scratch folder."""
    for case, (url, files) in bad_uploads(tmp_path).items():
        r = service.client.post(url, files=files)
        assert 400 <= r.status_code < 500, (case, r.text)
        for secret in (str(service.data_dir), str(service.data_dir.resolve()), str(tmp_path), "/tmp/"):
            assert secret not in r.text, (case, r.text)
    assert_nothing_left(service)


def test_scratch_cuts_server_paths_out_of_any_message(service):
    from flightid.api.services.uploads import scratch
    from flightid.errors import FlightIdError
    store = service.app.state.flightid.store
    with pytest.raises(FlightIdError) as err:
        with scratch(store) as tmp:
            raise FlightIdError("x", f"cannot read '{tmp / 'in' / 'records' / 'a.csv'}' under {store.data_dir}",
                                file=str(tmp / "in" / "a.csv"))
    assert str(store.data_dir) not in str(err.value) and err.value.problem.file == "a.csv"
    assert "'a.csv'" in err.value.problem.message, err.value
