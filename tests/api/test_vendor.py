"""The third-party files under frontend/vendor are the published npm packages, unchanged:
every file listed in frontend/vendor/manifest.json has the sha512 recorded there when it was
extracted from the tarball whose published integrity (npm ``dist.integrity``) the manifest
names. With ``FLIGHTID_VENDOR_TARBALLS`` set to a folder holding the ``npm pack`` tarballs, the
tarballs are checked against that published integrity and the files against their members too."""

from __future__ import annotations

import base64
import hashlib
import json
import os
import tarfile
from pathlib import Path

import pytest

from flightid.api.settings import REPO_FRONTEND

VENDOR = REPO_FRONTEND / "vendor"
MANIFEST = json.loads((VENDOR / "manifest.json").read_text(encoding="utf-8"))


def sri512(data: bytes) -> str:
    return "sha512-" + base64.b64encode(hashlib.sha512(data).digest()).decode()


@pytest.mark.parametrize("pkg", MANIFEST["packages"], ids=lambda p: p["name"])
def test_vendored_files_match_the_manifest(pkg):
    assert pkg["integrity"].startswith("sha512-") and pkg["version"] in pkg["tarball"]
    for rel, entry in pkg["files"].items():
        assert sri512((VENDOR / rel).read_bytes()) == entry["sha512"], rel
    assert any(rel.endswith("LICENSE") for rel in pkg["files"]), "the licence is vendored with the code"


def test_every_vendored_file_is_listed():
    listed = {rel for pkg in MANIFEST["packages"] for rel in pkg["files"]}
    own = {"manifest.json", "plotly/plotly-cartesian-4.1.1.css"}
    present = {p.relative_to(VENDOR).as_posix() for p in VENDOR.rglob("*") if p.is_file()}
    assert present - own == listed


@pytest.mark.skipif(not os.environ.get("FLIGHTID_VENDOR_TARBALLS"), reason="FLIGHTID_VENDOR_TARBALLS not set")
@pytest.mark.parametrize("pkg", MANIFEST["packages"], ids=lambda p: p["name"])
def test_tarball_has_the_published_integrity_and_the_files(pkg):
    tgz = Path(os.environ["FLIGHTID_VENDOR_TARBALLS"]) / pkg["tarball"].rsplit("/", 1)[1]
    assert sri512(tgz.read_bytes()) == pkg["integrity"]
    with tarfile.open(tgz) as tf:
        for rel, entry in pkg["files"].items():
            assert sri512(tf.extractfile(entry["from"]).read()) == entry["sha512"], rel
