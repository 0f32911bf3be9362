"""Campaigns that cannot give a stitched model (issue 19 §3): one test point, one axis. The
pipeline gives their point models and says plainly why it does not stitch (``stitch_status``
``not_stitched`` with the reason), never a failure that reads like a bug ("linear trim is
singular"); a campaign that stitches (the quick one, one loading of it) says ``built``."""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

import tomli_w

from flightid.pipeline import run_pipeline, summary


def trimmed(quick_campaign: Path, dest: Path, *, test_points: set[str] | None = None,
            axes: set[str] | None = None) -> Path:
    """A copy of the quick campaign with only ``test_points`` (their records, and the validation
    and trim records) and only the identification records of ``axes`` (trim and LSS kept)."""
    m = tomllib.loads(quick_campaign.read_text(encoding="utf-8"))
    if test_points:
        m["test_point"] = [t for t in m["test_point"] if t["id"] in test_points]
    keep = []
    for r in m["record"]:
        shared = r.get("validation") or r["maneuver"] == "trim"
        if test_points and r.get("test_point") not in test_points and not shared:
            continue
        if axes and r.get("axis") not in axes and r["maneuver"] not in ("trim", "lss", "shss"):
            continue
        keep.append(r)
    m["record"] = keep
    dest.mkdir(parents=True)
    for r in keep:
        shutil.copy(quick_campaign.parent / r["file"], dest / r["file"])
    (dest / "campaign.toml").write_text(tomli_w.dumps(m), encoding="utf-8")
    return dest / "campaign.toml"


def test_the_quick_campaign_stitches(quick_results):
    assert quick_results["stitch_status"] == {"status": "built", "reason": None}
    assert quick_results["stitched"]


def test_one_test_point_gives_its_point_models_and_says_why_it_does_not_stitch(quick_campaign, tmp_path):
    manifest = trimmed(quick_campaign, tmp_path / "tp3", test_points={"TP3"})
    r = run_pipeline(manifest, tmp_path / "out").to_json()
    assert r["failures"] == []
    assert sorted(p["id"] for p in r["point_models"]) == ["TP3/heavy/lateral", "TP3/heavy/longitudinal"]
    assert r["stitched"] is None and "stitch_error" not in r
    st = r["stitch_status"]
    assert st["status"] == "not_stitched"
    assert st["reason"].startswith("one test point: the stitched model needs at least two anchors per axis")
    assert "TP3" in st["reason"]
    assert f"stitched: not stitched: {st['reason']}" in summary(r)
    assert any(m == f"stitch: not stitched: {st['reason']}" for m in r["messages"])


def test_a_lateral_only_campaign_is_not_a_singular_trim(quick_campaign, tmp_path):
    manifest = trimmed(quick_campaign, tmp_path / "lat", axes={"roll", "yaw"})
    r = run_pipeline(manifest, tmp_path / "out").to_json()
    assert r["failures"] == []
    assert sorted(p["id"] for p in r["point_models"]) == [
        "TP1/heavy/lateral", "TP3/heavy/lateral", "TP3L/light/lateral"]
    st = r["stitch_status"]
    assert st["status"] == "not_stitched" and st["reason"].startswith("one axis: the campaign flies lateral maneuvers only")
    assert "singular" not in repr(r.get("stitch_error")) + st["reason"] and "stitch_refused" not in r
    assert all("singular" not in m for m in r["messages"])


def test_one_loading_stitches(quick_campaign, tmp_path):
    """One loading (TP1 and TP3, heavy): two anchors per axis, so it stitches; only the heavy vs
    light checks have nothing to compare."""
    manifest = trimmed(quick_campaign, tmp_path / "heavy", test_points={"TP1", "TP3"})
    r = run_pipeline(manifest, tmp_path / "out").to_json()
    assert r["failures"] == [] and len(r["point_models"]) == 4
    assert r["stitch_status"] == {"status": "built", "reason": None}
    assert r["stitched"]["anchors"] == ["TP1", "TP3"]
