"""Hostile inputs for every way into the service: record files, form fields, filenames,
archives, manifests, JSON bodies, ids, queries and headers. Each :class:`Case` is one request and
the named 4xx problem document it must get.

Bodies are built when a case runs (:meth:`Case.request`), never at import, and nothing is kept
on disk. ``ctx`` holds the ids of the fixture's campaign, record, point model, stitched model
and job, so that the cases reach past the "does it exist" check.
"""

from __future__ import annotations

import io
import json
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from apihelpers import MAX_UPLOAD, campaign_files, csv_text, manifest_text

Build = Callable[[dict[str, int]], dict[str, Any]]
BIG = 2**70


@dataclass(frozen=True)
class Case:
    id: str
    method: str
    path: str  # may name {cid} {rid} {pm} {sm} {job} of the context
    status: int
    code: str
    build: Build = field(default=lambda ctx: {})
    owner: str | None = None  # the work that closed the case, where it was not the reader's own

    def request(self, ctx: dict[str, int]) -> tuple[str, str, dict[str, Any]]:
        return self.method, self.path.format(**ctx), self.build(ctx)


# --- files ---------------------------------------------------------------------------------------

HEAD = "time [s],q [deg/s]"


def rows(n: int = 50, dt: float = 0.02, t: list[float] | None = None) -> list[str]:
    times = t if t is not None else [i * dt for i in range(n)]
    return [f"{x!r},{0.1 * i!r}" for i, x in enumerate(times)]


def csv(header: str, body: list[str]) -> bytes:
    return ("\n".join([header, *body]) + "\n").encode()


GOOD_T = [i * 0.02 for i in range(50)]


def h5(build: Callable[[Any], None], libver: str | None = None) -> bytes:
    import h5py
    buf = io.BytesIO()
    with h5py.File(buf, "w", libver=libver) as f:
        build(f)
    return buf.getvalue()


def _h5_huge_shape(f: Any) -> None:
    """A 32 GB dataset declared (chunked, nothing written): its shape alone must refuse it."""
    g = f.create_group("records/a")
    g.create_dataset("time", shape=(4 * 1024**3,), dtype="f8", chunks=(1024,))
    g.create_dataset("q", shape=(4 * 1024**3,), dtype="f8", chunks=(1024,))


def _h5_big_attribute(f: Any) -> None:
    g = f.create_group("records/a")
    g["time"] = [i * 0.02 for i in range(50)]
    g["q"] = [0.0] * 50
    g["q"].attrs["unit"] = "deg/s"
    # 1.5 MB of attribute (dense attribute storage, libver latest): over the 1 MiB limit and
    # under the test's 2 MB upload limit, so that the attribute check is what refuses it
    g.attrs.create("note", data=[1.0] * (3 * 1024 * 1024 // 16))


def _h5_many_records(f: Any) -> None:
    for i in range(1001):  # one over the default limit of records in one file
        g = f.create_group(f"records/r{i}")
        g["time"] = [0.0, 0.02, 0.04]
        g["q"] = [0.0, 0.0, 0.0]


def _h5_external_link(f: Any) -> None:
    import h5py
    f["records/a"] = h5py.ExternalLink("/etc/secret.h5", "/records/a")


def _h5_length_mismatch(f: Any) -> None:
    g = f.create_group("records/a")
    g["time"] = [i * 0.02 for i in range(50)]
    g["q"] = [0.0] * 10


def _h5_junk(f: Any) -> None:
    f.create_group("junk").create_dataset("x", data=[1.0, 2.0])


def _h5_strings(f: Any) -> None:
    g = f.create_group("records/a")
    g["time"] = [b"a", b"b", b"c"]
    g["q"] = [0.0, 0.0, 0.0]


def record_files() -> list[tuple[str, str, bytes | Callable[[], bytes], int, str, str | None]]:
    """(id, filename, content, status, code, owner): the classic bad records and worse."""
    T = GOOD_T
    return [
        ("empty", "a.csv", b"", 422, "empty_file", None),
        ("only_newlines", "a.csv", b"\n\n\n", 422, "empty_file", None),
        ("only_comments", "a.csv", b"# name: x\n# axis: pitch\n", 422, "empty_file", None),
        ("header_without_rows", "a.csv", b"time [s],q [deg/s]\n", 422, "empty_file", None),
        ("no_header", "a.csv", csv("0.0,1.0", rows()), 422, "missing_time", None),
        ("no_time_column", "a.csv", csv("de [deg],q [deg/s]", rows()), 422, "missing_time", None),
        ("time_not_increasing", "a.csv", csv(HEAD, rows(t=T[:20] + [T[18]] + T[21:])), 422, "time_not_increasing", None),
        ("time_repeated", "a.csv", csv(HEAD, rows(t=T[:10] + [T[9]] + T[11:])), 422, "time_not_increasing", None),
        ("time_backwards", "a.csv", csv(HEAD, rows(t=list(reversed(T)))), 422, "time_not_increasing", None),
        ("nonuniform_sampling", "a.csv", csv(HEAD, rows(t=T[:30] + [x + 0.005 for x in T[30:]])), 422,
         "nonuniform_sampling", None),
        ("nan_value", "a.csv", csv(HEAD, rows()[:10] + ["0.2,nan"] + rows()[11:]), 422, "non_finite", None),
        ("inf_value", "a.csv", csv(HEAD, rows()[:7] + ["0.14,inf"] + rows()[8:]), 422, "non_finite", None),
        ("minus_inf_value", "a.csv", csv(HEAD, rows()[:7] + ["0.14,-inf"] + rows()[8:]), 422, "non_finite", None),
        ("overflow_to_inf", "a.csv", csv(HEAD, rows()[:7] + ["0.14,1e400"] + rows()[8:]), 422, "non_finite", None),
        ("nan_time", "a.csv", csv(HEAD, rows()[:5] + ["nan,0.5"] + rows()[6:]), 422, "non_finite", None),
        ("duplicate_columns", "a.csv", csv("time [s],q [deg/s],q [deg/s]", [r + ",1.0" for r in rows()]), 422,
         "duplicate_column", None),
        ("duplicate_time_columns", "a.csv", csv("time [s],time [s],q [deg/s]", [f"{t!r},{r}" for t, r in zip(T, rows())]),
         422, "duplicate_column", None),
        ("unknown_unit", "a.csv", csv("time [s],q [furlong/s]", rows()), 422, "unknown_unit", None),
        ("wrong_unit_for_channel", "a.csv", csv("time [s],q [ft]", rows()), 422, "unit_mismatch", None),
        ("time_in_degrees", "a.csv", csv("time [deg],q [deg/s]", rows()), 422, "unit_mismatch", None),
        ("missing_unit", "a.csv", csv("time [s],q", rows()), 422, "missing_unit", None),
        ("binary_junk", "a.csv", b"\x00\x01\x02binary\x00garbage" * 10, 422, "not_csv", None),
        ("invalid_utf8", "a.csv", b"time [s],q [deg/s]\n0,1\n\xff\xfe\x80,2\n", 422, "not_csv", None),
        ("utf16_with_bom", "a.csv", "time [s],q [deg/s]\n0,1\n0.02,2\n".encode("utf-16"), 422, "not_csv", None),
        ("nul_in_middle", "a.csv", csv(HEAD, rows()[:5] + ["0.1,\x00"] + rows()[6:]), 422, "not_csv", None),
        ("huge_line", "a.csv", csv(HEAD, rows()[:5] + ["0.1," + "1" * 1_500_000] + rows()[6:]), 422, "non_finite", None),
        ("huge_header", "a.csv", ("time [s]," + ",".join(f"c{i} [deg]" for i in range(60_000)) + "\n0\n").encode(),
         422, "ragged_row", None),
        ("ragged_row", "a.csv", csv("time [s],q [deg/s],r [deg/s]", rows()), 422, "ragged_row", None),
        ("not_a_number", "a.csv", csv(HEAD, rows()[:5] + ["0.1,abc"] + rows()[6:]), 422, "not_a_number", None),
        ("empty_cell", "a.csv", csv(HEAD, rows()[:5] + ["0.1,"] + rows()[6:]), 422, "not_a_number", None),
        ("single_row", "a.csv", csv(HEAD, rows(1)), 422, "record_too_short", None),
        ("one_sample", "a.csv", csv("# maneuver: sweep\n" + HEAD, rows()[:1]), 422, "record_too_short", None),
        ("bad_maneuver", "a.csv", csv("# maneuver: loop\n" + HEAD, rows()), 422, "bad_metadata", None),
        ("bad_axis", "a.csv", csv("# axis: sideways\n" + HEAD, rows()), 422, "bad_metadata", None),
        ("bad_format_version", "a.csv", csv("# flightid-record: 7\n" + HEAD, rows()), 422, "bad_metadata", None),
        ("csv_named_h5", "a.h5", csv(HEAD, rows()), 422, "not_hdf5", None),
        ("hdf5_signature_only", "a.h5", b"\x89HDF\r\n\x1a\n" + b"\x00" * 200, 422, "not_hdf5", None),
        ("hdf5_signature_named_csv", "a.csv", b"\x89HDF\r\n\x1a\n" + b"\xff" * 500, 422, "not_hdf5", None),
        ("hdf5_without_records", "a.h5", lambda: h5(_h5_junk), 422, "hdf5_missing_group", None),
        ("hdf5_length_mismatch", "a.h5", lambda: h5(_h5_length_mismatch), 422, "length_mismatch", None),
        ("hdf5_string_time", "a.h5", lambda: h5(_h5_strings), 422, "bad_dataset", None),
        ("too_large", "a.csv", lambda: b"time [s],q [deg/s]\n" + b"0.0,1.0\n" * (MAX_UPLOAD // 8 + 10), 413,
         "file_too_large", None),
        # owned by the file-system branch: HDF5 limits before reading
        ("hdf5_32GB_declared_shape", "a.h5", lambda: h5(_h5_huge_shape), 413, "file_too_large", None),
        ("hdf5_1_5MB_attribute", "a.h5", lambda: h5(_h5_big_attribute, "latest"), 413, "file_too_large",
         None),
        ("hdf5_1001_records", "a.h5", lambda: h5(_h5_many_records), 413, "too_many_entries", None),
        ("hdf5_external_link", "a.h5", lambda: h5(_h5_external_link), 422, "unsafe_hdf5", None),
    ]


def _content(c: bytes | Callable[[], bytes]) -> bytes:
    return c() if callable(c) else c


def multipart(fields: list[tuple[str, str | None, bytes]], boundary: str = "hostileboundary") -> dict[str, Any]:
    """A multipart body written by hand, so that a filename goes out exactly as given (NUL,
    control characters, quotes), which HTTP clients would escape."""
    out = b""
    for name, filename, data in fields:
        disp = f'form-data; name="{name}"'.encode()
        if filename is not None:
            disp += b'; filename="' + filename.encode("utf-8", "surrogateescape") + b'"'
        out += b"--" + boundary.encode() + b"\r\nContent-Disposition: " + disp + b"\r\n"
        out += b"Content-Type: application/octet-stream\r\n\r\n" if filename is not None else b"\r\n"
        out += data + b"\r\n"
    out += b"--" + boundary.encode() + b"--\r\n"
    return {"content": out, "headers": {"Content-Type": f"multipart/form-data; boundary={boundary}"}}


GOOD_CSV = csv_text(200).encode()


def record_upload(filename: str, content: bytes | Callable[[], bytes], data: dict[str, str] | None = None) -> Build:
    return lambda ctx: {"files": {"file": (filename, _content(content), "text/csv")}, "data": data or {}}


def raw_multipart(fields: list[tuple[str, str | None, bytes]]) -> Build:
    return lambda ctx: multipart(fields)


def zipped(members: dict[str, bytes | str], *, compression: int = zipfile.ZIP_STORED) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return buf.getvalue()


def _zip_symlink() -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for rel, text in campaign_files(1, 200).items():
            zf.writestr(f"demo/{rel}", text)
        info = zipfile.ZipInfo("demo/records/link.csv")
        info.external_attr = 0o120777 << 16  # a symbolic link to a server file
        zf.writestr(info, "/etc/passwd")
    return buf.getvalue()


def _zip_bomb() -> bytes:
    return zipped({"demo/campaign.toml": manifest_text(["records/a.csv"]),
                   "demo/records/a.csv": b"0" * (60 * 1024 * 1024)}, compression=zipfile.ZIP_DEFLATED)


def _zip_many() -> bytes:
    return zipped({f"demo/x{i}.txt": b"" for i in range(10_001)})


def campaign_upload(content: bytes | Callable[[], bytes], filename: str = "c.zip") -> Build:
    return lambda ctx: {"files": {"files": (filename, _content(content), "application/zip")}}


def campaign_parts(files: dict[str, bytes | str]) -> Build:
    return lambda ctx: {"files": [("files", (name, data.encode() if isinstance(data, str) else data,
                                             "application/octet-stream")) for name, data in files.items()]}


def manifest_with(extra: str, files: list[str] | None = None) -> dict[str, str]:
    """The small campaign (one record) with ``extra`` appended to its manifest."""
    base = campaign_files(1, 200)
    files = files or []
    return {"campaign.toml": base["campaign.toml"] + extra} | {k: v for k, v in base.items() if k != "campaign.toml"} \
        | {f: csv_text(200) for f in files}


def record_entry(file: str) -> str:
    return (f'\n[[record]]\nfile = "{file}"\ntest_point = "TP3"\nmaneuver = "doublet"\naxis = "pitch"\n'
            'excited_input = "de"\n')


def js(body: Any, **headers: str) -> Build:
    return lambda ctx: {"json": body, "headers": headers} if headers else {"json": body}


def raw(content: bytes | str, content_type: str = "application/json", **headers: str) -> Build:
    data = content.encode() if isinstance(content, str) else content
    return lambda ctx: {"content": data, "headers": {"Content-Type": content_type, **headers}}


# --- the corpus --------------------------------------------------------------------------------------

ID_ROUTES = [("GET", "/api/campaigns/{id}"), ("GET", "/api/records/{id}"), ("GET", "/api/records/{id}/channels"),
             ("DELETE", "/api/records/{id}"), ("GET", "/api/jobs/{id}"), ("DELETE", "/api/jobs/{id}"),
             ("GET", "/api/jobs/{id}/log"), ("GET", "/api/jobs/{id}/result"), ("GET", "/api/point-models/{id}"),
             ("GET", "/api/point-models/{id}/reviews"), ("POST", "/api/point-models/{id}/review"),
             ("GET", "/api/stitched-models/{id}"), ("GET", "/api/stitched-models/{id}/export"),
             ("GET", "/api/dashboard/campaigns/{id}/overview"), ("GET", "/api/dashboard/campaigns/{id}/checks"),
             ("GET", "/api/dashboard/campaigns/{id}/frequency-responses"),
             ("GET", "/api/dashboard/campaigns/{id}/trends"), ("GET", "/api/dashboard/campaigns/{id}/stitched"),
             ("GET", "/api/dashboard/point-models/{id}/plots")]
BAD_IDS = {"2^70": str(BIG), "2^63": str(2**63), "2^53+1": str(2**53 + 1), "zero": "0", "negative": "-1",
           "text": "abc", "fraction": "1.5", "exponent": "1e3", "hex": "0x10"}
REVIEW = {"decision": "accept", "note": ""}


def _slug(path: str) -> str:
    return path.replace("/api/", "").replace("/{id}", "").replace("/", "_").replace("-", "_")


def cases() -> list[Case]:
    out: list[Case] = []
    add = out.append

    # record files
    for cid, filename, content, status, code, owner in record_files():
        add(Case(f"file-{cid}", "POST", "/api/records", status, code,
                 record_upload(filename, content), owner))

    # filenames (a valid record under a hostile name)
    for cid, name, owner in [("dotdot", "../../x.csv", None), ("absolute", "/etc/x.csv", None),
                             ("backslash_dotdot", "..\\..\\x.csv", None),
                             ("nul", "a\x00b.csv", None), ("newline", "a\nb.csv", None),
                             ("control", "a\x1bb.csv", None), ("dot", ".", None), ("dotdot_only", "..", None)]:
        add(Case(f"filename-{cid}", "POST", "/api/records", 422, "unsafe_path",
                 raw_multipart([("file", name, GOOD_CSV)]), owner))
    add(Case("filename-300_chars", "POST", "/api/records", 422, "unsafe_path",
             raw_multipart([("file", "a" * 300 + ".csv", GOOD_CSV)]), None))

    # form fields of a record upload
    good = ("r.csv", GOOD_CSV, "text/csv")
    for cid, data, status, code in [
            ("mapping_not_json", {"mapping": "{not json"}, 422, "invalid_request"),
            ("mapping_array", {"mapping": "[1, 2]"}, 422, "invalid_request"),
            ("mapping_nested", {"mapping": json.dumps({"a": {"b": {"c": {"d": {"e": 1}}}}})}, 422, "invalid_request"),
            ("units_not_json", {"units": "deg"}, 422, "invalid_request"),
            ("metadata_string", {"metadata": '"x"'}, 422, "invalid_request"),
            ("metadata_nan", {"metadata": '{"weight": NaN}'}, 422, "invalid_request"),
            ("metadata_deep_arrays", {"metadata": '{"a": ' + "[" * 50_000 + "]" * 50_000 + "}"}, 422, "invalid_request"),
            ("metadata_100kB", {"metadata": json.dumps({"note": "x" * 100_000})}, 422, "invalid_request"),
            ("metadata_1MB_nested", {"metadata": json.dumps({"a": [[["x" * 1000] * 10] * 10] * 10})}, 422,
             "invalid_request"),
            ("campaign_id_text", {"campaign_id": "abc"}, 422, "invalid_request"),
            ("campaign_id_2^70", {"campaign_id": str(BIG)}, 422, "invalid_request"),
            ("campaign_id_zero", {"campaign_id": "0"}, 422, "invalid_request"),
            ("campaign_id_negative", {"campaign_id": "-5"}, 422, "invalid_request"),
            ("campaign_id_missing_campaign", {"campaign_id": "999999"}, 404, "not_found")]:
        add(Case(f"form-{cid}", "POST", "/api/records", status, code,
                 record_upload(*good[:2], data)))
    add(Case("form-no_file", "POST", "/api/records", 415, "unsupported_media_type",
             lambda ctx: {"data": {"units": "{}"}}))
    add(Case("form-file_as_text_field", "POST", "/api/records", 422, "invalid_request",
             lambda ctx: multipart([("file", None, GOOD_CSV)])))
    add(Case("form-metadata_over_part_limit", "POST", "/api/records", 400, "bad_request",
             lambda ctx: {"files": {"file": good}, "data": {"metadata": json.dumps({"a": "x" * (1100 * 1024)})}}))
    add(Case("form-multipart_without_boundary", "POST", "/api/records", 400, "bad_request",
             raw(b"--x\r\n\r\n", "multipart/form-data")))
    add(Case("form-multipart_truncated", "POST", "/api/records", 422, "invalid_request",
             lambda ctx: {"content": multipart([("file", "a.csv", GOOD_CSV)])["content"][:300],
                          "headers": multipart([])["headers"]}))
    add(Case("form-preview_no_file", "POST", "/api/dashboard/records/preview", 415, "unsupported_media_type",
             lambda ctx: {"data": {"mapping": "{}"}}))
    add(Case("form-preview_mapping_not_json", "POST", "/api/dashboard/records/preview", 422, "invalid_request",
             lambda ctx: {"files": {"file": good}, "data": {"mapping": "nope"}}))
    add(Case("form-preview_too_large", "POST", "/api/dashboard/records/preview", 413, "file_too_large",
             lambda ctx: {"files": {"file": ("a.csv", b"0" * (MAX_UPLOAD + 100_000), "text/csv")}}))
    add(Case("form-campaign_name_too_long", "POST", "/api/campaigns/upload", 422, "invalid_request",
             lambda ctx: {"files": {"files": ("c.zip", zipped({"a": "b"}), "application/zip")},
                          "data": {"name": "n" * 201}}))

    # archives
    small = campaign_files(1, 200)
    for cid, content, status, code, owner in [
            ("empty_zip", zipped({}), 422, "bad_archive", None),
            ("zip_end_record_only", b"PK\x05\x06" + b"\x00" * 18, 422, "bad_archive", None),
            # a zip without its central directory is no zip: a lone file, and no manifest in it
            ("corrupt_zip", b"PK\x03\x04" + b"\xff" * 200, 422, "missing_manifest", None),
            ("truncated_zip", lambda: zipped({"demo/campaign.toml": small["campaign.toml"]})[:-30], 422,
             "missing_manifest", None),
            ("zip_without_manifest", zipped({"demo/records/a.csv": GOOD_CSV}), 422, "missing_manifest", None),
            ("zip_manifest_only", zipped({"demo/campaign.toml": small["campaign.toml"]}), 422, "missing_file", None),
            ("zip_member_dotdot", zipped({"demo/campaign.toml": small["campaign.toml"], "../../evil.csv": "x"}), 422,
             "unsafe_path", None),
            ("zip_member_absolute", zipped({"demo/campaign.toml": small["campaign.toml"], "/tmp/evil.csv": "x"}), 422,
             "unsafe_path", None),
            ("zip_symlink_member", _zip_symlink, 422, "unsafe_path", None),
            ("zip_bomb_ratio", _zip_bomb, 413, "file_too_large", None),
            ("zip_10001_members", _zip_many, 413, "too_many_entries", None),
            ("zip_in_zip", lambda: zipped({"inner.zip": zipped({"demo/campaign.toml": small["campaign.toml"]})}), 422,
             "missing_manifest", None)]:
        add(Case(f"archive-{cid}", "POST", "/api/campaigns/upload", status, code, campaign_upload(content), owner))
    add(Case("archive-no_files", "POST", "/api/campaigns/upload", 415, "unsupported_media_type",
             lambda ctx: {"data": {"name": "x"}}))
    add(Case("archive-too_large", "POST", "/api/campaigns/upload", 413, "file_too_large",
             campaign_upload(lambda: b"0" * (MAX_UPLOAD + 100_000), "a.csv")))

    # manifests (sent as loose files: campaign.toml and its records)
    for cid, files, status, code, owner in [
            ("not_toml", {"campaign.toml": "this is = = not toml"}, 422, "bad_manifest", None),
            ("empty_manifest", {"campaign.toml": ""}, 422, "missing_field", None),
            ("binary_manifest", {"campaign.toml": b"\xff\xfe\x00\x01"}, 422, "unreadable_file", None),
            ("nested_arrays", {"campaign.toml": "a = " + "[" * 5000 + "]" * 5000}, 422, "bad_manifest", None),
            ("nested_tables", {"campaign.toml": "a = " + "{b = " * 3000 + "1" + "}" * 3000}, 422, "bad_manifest", None),
            ("record_file_missing", {"campaign.toml": manifest_text(["records/nope.csv"])}, 422, "missing_file", None),
            ("unknown_aircraft_key", {**small, "campaign.toml": small["campaign.toml"].replace(
                "wing_area_ft2", 'colour = "red"\nwing_area_ft2')}, 422, "unknown_field", None),
            ("unknown_test_point", manifest_with(record_entry("records/tp3_doublet_1.csv").replace("TP3", "TP9")),
             422, "unknown_test_point", None),
            ("bad_value_type", {"campaign.toml": small["campaign.toml"].replace("alt_ft = 20000", 'alt_ft = "high"'),
                                "records/tp3_doublet_1.csv": small["records/tp3_doublet_1.csv"]}, 422, "bad_value", None),
            ("duplicate_test_point", manifest_with('\n[[test_point]]\nid = "TP3"\nalt_ft = 1\nkias = 1\nloading = "heavy"\n'),
             422, "duplicate_id", None),
            ("bad_record_inside", {"campaign.toml": small["campaign.toml"], "records/tp3_doublet_1.csv": "time [s],q\n0,1\n"},
             422, "missing_unit", None),
            ("file_absolute", manifest_with(record_entry("/etc/passwd")), 422, "unsafe_path", None),
            ("file_dotdot", manifest_with(record_entry("../../../etc/passwd")), 422, "unsafe_path", None),
            ("file_into_blob_store", manifest_with(record_entry("../../files/ab/cdef")), 422, "unsafe_path", None),
            ("file_nul", manifest_with(record_entry("records/a\\u0000.csv")), 422, "unsafe_path", None)]:
        add(Case(f"manifest-{cid}", "POST", "/api/campaigns/upload", status, code, campaign_parts(files), owner))

    # JSON bodies
    for cid, build, status, code in [
            ("campaign_empty_object", js({}), 422, "invalid_request"),
            ("campaign_empty_name", js({"name": ""}), 422, "invalid_request"),
            ("campaign_long_name", js({"name": "n" * 201}), 422, "invalid_request"),
            ("campaign_name_number", js({"name": 5}), 422, "invalid_request"),
            ("campaign_unknown_key", js({"name": "a", "owner": "root"}), 422, "invalid_request"),
            ("campaign_array", js(["a"]), 422, "invalid_request"),
            ("campaign_null", raw("null"), 422, "invalid_request"),
            ("campaign_invalid_json", raw('{"name": '), 422, "invalid_request"),
            ("campaign_text_plain", raw('{"name": "a"}', "text/plain"), 415, "unsupported_media_type"),
            ("campaign_form_encoded", raw("name=a", "application/x-www-form-urlencoded"), 415,
             "unsupported_media_type"),
            ("campaign_deep_nesting", raw("[" * 200_000 + "]" * 200_000), 400, "bad_request"),
            ("campaign_50MB_body", lambda ctx: {"content": b'{"name": "' + b"a" * (50 * 1024 * 1024) + b'"}',
                                                "headers": {"Content-Type": "application/json"}}, 413, "body_too_large"),
            ("campaign_2MB_body", lambda ctx: {"json": {"name": "a" * (2 * 1024 * 1024)}}, 413, "body_too_large"),
            ("campaign_utf8_garbage", raw(b'{"name": "\xff\xfe"}'), 400, "bad_request")]:
        add(Case(f"json-{cid}", "POST", "/api/campaigns", status, code, build))
    for cid, body, status, code in [
            ("job_no_kind", {}, 422, "invalid_request"),
            ("job_empty_kind", {"kind": ""}, 422, "invalid_request"),
            ("job_long_kind", {"kind": "k" * 51}, 422, "invalid_request"),
            ("job_unknown_kind", {"kind": "rm -rf"}, 422, "unknown_job_kind"),
            ("job_campaign_id_true", {"kind": "validate", "campaign_id": True}, 422, "invalid_request"),
            ("job_campaign_id_string", {"kind": "validate", "campaign_id": "1"}, 422, "invalid_request"),
            ("job_campaign_id_float", {"kind": "validate", "campaign_id": 1.5}, 422, "invalid_request"),
            ("job_campaign_id_2^70", {"kind": "validate", "campaign_id": BIG}, 422, "invalid_request"),
            ("job_campaign_id_2^63", {"kind": "validate", "campaign_id": 2**63}, 422, "invalid_request"),
            ("job_campaign_id_negative", {"kind": "validate", "campaign_id": -1}, 422, "invalid_request"),
            ("job_campaign_id_zero", {"kind": "validate", "campaign_id": 0}, 422, "invalid_request"),
            ("job_missing_campaign", {"kind": "validate", "campaign_id": 999_999}, 404, "not_found"),
            ("job_needs_campaign", {"kind": "pipeline"}, 422, "missing_campaign"),
            ("job_params_list", {"kind": "count", "params": [1]}, 422, "invalid_request"),
            ("job_params_unknown_key", {"kind": "count", "params": {"n": 1, "rm": True}}, 422, "unknown_param"),
            ("job_pipeline_unknown_key", {"kind": "pipeline", "params": {"reviewer": "me"}}, 422, "unknown_param"),
            ("job_validate_any_param", {"kind": "validate", "params": {"strict": True}}, 422, "unknown_param"),
            ("job_params_deep", {"kind": "count", "params": {"n": json.loads("[" * 40 + "]" * 40)}}, 422,
             "invalid_request"),
            ("job_unknown_top_key", {"kind": "count", "priority": 9}, 422, "invalid_request"),
            ("job_identification_not_list", {"kind": "pipeline", "campaign_id": 1, "params": {"identification": 5}},
             422, "bad_value")]:
        add(Case(f"json-{cid}", "POST", "/api/jobs", status, code, js(body)))
    for cid, text in [("nan", '{"kind": "count", "params": {"n": NaN}}'),
                      ("infinity", '{"kind": "count", "params": {"n": Infinity}}'),
                      ("minus_infinity", '{"kind": "count", "params": {"n": -Infinity}}'),
                      ("nested_nan", '{"kind": "pipeline", "params": {"identification": [{"band": [NaN, 1]}]}}')]:
        add(Case(f"json-job_params_{cid}", "POST", "/api/jobs", 422, "invalid_request", raw(text)))
    for cid, body, status, code in [
            ("review_bad_decision", {**REVIEW, "decision": "maybe"}, 422, "invalid_request"),
            ("review_reviewer_in_body", {**REVIEW, "reviewer": "someone else"}, 422, "invalid_request"),
            ("review_long_note", {**REVIEW, "note": "x" * 10_001}, 422, "invalid_request"),
            ("review_unknown_key", {**REVIEW, "status": "accepted"}, 422, "invalid_request")]:
        add(Case(f"json-{cid}", "POST", "/api/point-models/{pm}/review", status, code, js(body)))
    add(Case("json-review_without_if_match", "POST", "/api/point-models/{pm}/review", 428, "precondition_required",
             js(REVIEW)))
    add(Case("json-review_stale_if_match", "POST", "/api/point-models/{pm}/review", 412, "etag_mismatch",
             js(REVIEW, **{"If-Match": '"0000"'})))
    for cid, body, status, code in [
            ("stitch_campaign_id_true", {"campaign_id": True}, 422, "invalid_request"),
            ("stitch_campaign_id_string", {"campaign_id": "1"}, 422, "invalid_request"),
            ("stitch_campaign_id_2^70", {"campaign_id": BIG}, 422, "invalid_request"),
            ("stitch_missing_field", {}, 422, "invalid_request"),
            ("stitch_unknown_key", {"campaign_id": 1, "point_model_ids": [1]}, 422, "invalid_request"),
            ("stitch_missing_campaign", {"campaign_id": 999_999}, 404, "not_found")]:
        add(Case(f"json-{cid}", "POST", "/api/stitched-models", status, code, js(body)))
    add(Case("json-stitch_nothing_accepted", "POST", "/api/stitched-models", 409, "no_accepted_point_models",
             lambda ctx: {"json": {"campaign_id": ctx["cid"]}}))

    # ids in paths: 2^70 on every route, the other bad ids on three
    for method, path in ID_ROUTES:
        extra = js(REVIEW, **{"If-Match": '"x"'}) if path.endswith("review") else (lambda ctx: {})
        add(Case(f"id-{method.lower()}_{_slug(path)}-2^70", method, path.replace("{id}", str(BIG)), 422,
                 "invalid_request", extra))
        add(Case(f"id-{method.lower()}_{_slug(path)}-missing", method, path.replace("{id}", "999999"), 404,
                 "not_found", extra))
    for method, path in ID_ROUTES[:1] + ID_ROUTES[4:5] + ID_ROUTES[8:9]:
        for name, value in BAD_IDS.items():
            # /api/campaigns/{id} takes digits only (so that /api/campaigns/upload is no id): 404 for others
            status, code = (404, "not_found") if "campaigns" in path and not value.isdigit() else (422, "invalid_request")
            if name != "2^70":
                add(Case(f"id-{_slug(path)}-{name}", method, path.replace("{id}", value), status, code))

    # queries
    for cid, path, status, code in [
            ("jobs_limit_zero", "/api/jobs?limit=0", 422, "invalid_request"),
            ("jobs_limit_huge", "/api/jobs?limit=1000000", 422, "invalid_request"),
            ("jobs_limit_text", "/api/jobs?limit=ten", 422, "invalid_request"),
            ("jobs_offset_negative", "/api/jobs?offset=-1", 422, "invalid_request"),
            ("jobs_offset_2^70", f"/api/jobs?offset={BIG}", 422, "invalid_request"),
            ("jobs_campaign_2^70", f"/api/jobs?campaign_id={BIG}", 422, "invalid_request"),
            ("jobs_status_bogus", "/api/jobs?status=exploded", 422, "invalid_request"),
            ("jobs_kind_long", "/api/jobs?kind=" + "k" * 201, 422, "invalid_request"),
            ("records_offset_2^70", f"/api/records?offset={BIG}", 422, "invalid_request"),
            ("records_campaign_2^70", f"/api/records?campaign_id={BIG}", 422, "invalid_request"),
            ("records_campaign_2^63", f"/api/records?campaign_id={2**63}", 422, "invalid_request"),
            ("point_models_campaign_2^70", f"/api/point-models?campaign_id={BIG}", 422, "invalid_request"),
            ("point_models_status_bogus", "/api/point-models?status=approved", 422, "invalid_request"),
            ("point_models_latest_bogus", "/api/point-models?latest=maybe", 422, "invalid_request"),
            ("point_models_test_point_long", "/api/point-models?test_point=" + "t" * 5000, 422, "invalid_request"),
            ("stitched_campaign_2^70", f"/api/stitched-models?campaign_id={BIG}", 422, "invalid_request"),
            ("channels_max_points_one", "/api/records/{rid}/channels?max_points=1", 422, "invalid_request"),
            ("channels_max_points_huge", "/api/records/{rid}/channels?max_points=1000000000", 422, "invalid_request"),
            ("channels_method_bogus", "/api/records/{rid}/channels?method=fft", 422, "invalid_request"),
            ("channels_unknown_name", "/api/records/{rid}/channels?names=secret", 404, "unknown_channel"),
            ("channels_names_long", "/api/records/{rid}/channels?names=" + "q," * 3000, 422, "invalid_request"),
            ("point_model_include_bogus", "/api/point-models/{pm}?include=everything", 422, "invalid_request"),
            ("stitched_include_bogus", "/api/stitched-models/{sm}?include=secrets", 422, "invalid_request"),
            ("export_format_bogus", "/api/stitched-models/{sm}/export?format=exe", 422, "invalid_request"),
            ("trends_unknown_derivative", "/api/dashboard/campaigns/{cid}/trends?derivatives=Mq,Bogus", 422,
             "unknown_derivative"),
            ("trends_derivatives_long", "/api/dashboard/campaigns/{cid}/trends?derivatives=" + "M" * 5000, 422,
             "invalid_request"),
            ("checks_test_point_long", "/api/dashboard/campaigns/{cid}/checks?test_point=" + "t" * 300, 422,
             "invalid_request"),
            ("frequency_responses_axis_long", "/api/dashboard/campaigns/{cid}/frequency-responses?axis=" + "a" * 300,
             422, "invalid_request")]:
        add(Case(f"query-{cid}", "GET", path, status, code))

    # headers
    add(Case("header-idempotency_key_201_chars", "POST", "/api/jobs", 422, "invalid_request",
             js({"kind": "count", "params": {"n": 1}}, **{"Idempotency-Key": "k" * 201})))
    add(Case("header-idempotency_key_empty", "POST", "/api/jobs", 422, "invalid_request",
             js({"kind": "count", "params": {"n": 1}}, **{"Idempotency-Key": ""})))
    add(Case("header-idempotency_key_other_body", "POST", "/api/jobs", 422, "idempotency_mismatch",
             js({"kind": "count", "params": {"n": 2}}, **{"Idempotency-Key": "corpus-key"})))
    add(Case("header-idempotency_key_other_path", "POST", "/api/stitched-models", 422, "idempotency_key_reused",
             lambda ctx: {"json": {"campaign_id": ctx["cid"]}, "headers": {"Idempotency-Key": "corpus-key"}}))
    add(Case("header-idempotency_key_upload_other_file", "POST", "/api/records", 422, "idempotency_mismatch",
             lambda ctx: {"files": {"file": ("r.csv", csv_text(300).encode(), "text/csv")},
                          "headers": {"Idempotency-Key": "corpus-upload-key"}}))
    add(Case("header-if_match_long", "POST", "/api/point-models/{pm}/review", 422, "invalid_request",
             js(REVIEW, **{"If-Match": '"' + "e" * 300 + '"'})))
    add(Case("header-content_length_huge", "POST", "/api/campaigns", 413, "body_too_large",
             raw('{"name": "a"}', **{"Content-Length": str(10**12)})))
    add(Case("header-content_length_huge_upload", "POST", "/api/records", 413, "file_too_large",
             lambda ctx: {**multipart([("file", "a.csv", GOOD_CSV)]),
                          "headers": {**multipart([])["headers"], "Content-Length": str(10**12)}}))
    add(Case("header-json_body_as_multipart", "POST", "/api/records", 400, "bad_request",
             raw('{"file": "x"}', "multipart/form-data; boundary=zzz")))
    add(Case("header-method_not_allowed", "PUT", "/api/campaigns", 405, "method_not_allowed"))
    add(Case("header-unknown_api_path", "GET", "/api/../../etc/passwd", 404, "not_found"))
    add(Case("header-static_traversal", "GET", "/js/..%2f..%2fpyproject.toml", 404, "not_found"))
    return out


def setup_keys(client: Any) -> None:
    """Requests the ``header-idempotency_key_*`` cases reuse keys of."""
    r = client.post("/api/jobs", json={"kind": "count", "params": {"n": 1}}, headers={"Idempotency-Key": "corpus-key"})
    assert r.status_code in (200, 202), r.text
    r = client.post("/api/records", files={"file": ("r.csv", csv_text(200, name="idem").encode(), "text/csv")},
                    headers={"Idempotency-Key": "corpus-upload-key"})
    assert r.status_code in (200, 201), r.text
