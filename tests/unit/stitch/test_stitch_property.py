"""Property test of issue 20: for random accept/reject patterns over a campaign's point models,
the stitched tables (as exported in CSV, JSON and HDF5 and read back) hold only finite values,
reproduce every accepted anchor exactly at its breakpoint, and no derivative crosses zero
between two anchors of the same sign; or the build refuses (``stitch_refused``) naming the
point models.

The pipeline is not rerun per example: the point models stored by the pipeline on the quick
and on the full synthetic campaign (``quick_results``, ``full_campaign_results``) are masked
and stitched as :func:`flightid.stitch.campaign.stitch_campaign` does (same trim shots,
reference loading and altitude), without the validation flights and trends.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flightid.errors import FlightIdError
from flightid.io.campaign import load_campaign
from flightid.pipeline.stitching import airframe_only
from flightid.stitch.baseline import AXES, baseline, point_models_from_results
from flightid.stitch.campaign import campaign_points, campaign_trim_data
from flightid.stitch.export import export_stitched, load_stitched
from flightid.stitch.model import StitchedModel
from flightid.stitch.tables import AXIS_COLUMNS, TABLE_NAMES, anchor_row, build_tables

FORMATS = ("stitched.json", "stitched_csv", "stitched.h5")
SETTINGS = settings(max_examples=25, deadline=None, database=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


class Campaign:
    """One campaign's stored point models, trim shots and reference, loaded once."""

    def __init__(self, results: dict, toml: Path) -> None:
        self.campaign = load_campaign(toml)
        self.entries = [airframe_only(p) for p in results["point_models"]]
        self.reference = self.campaign.loadings["heavy"]
        self.shots = [d.shot() for d in campaign_trim_data(self.campaign)]
        alts = sorted({p.trim.alt_ft for p in self.entries})
        self.h_ref = alts[len(alts) // 2]


@pytest.fixture(scope="module")
def quick(quick_results: dict, quick_campaign: Path) -> Campaign:
    return Campaign(quick_results, quick_campaign)


@pytest.fixture(scope="module")
def full(full_campaign_results: tuple[dict, dict], full_campaign: Path) -> Campaign:
    return Campaign(full_campaign_results[0], full_campaign)


def check_pattern(c: Campaign, accepted: list[bool]) -> str:
    """Stitch the accepted entries and check the properties; returns what happened."""
    given_ = [e for e, ok in zip(c.entries, accepted) if ok]
    rejected = [e.id for e, ok in zip(c.entries, accepted) if not ok]
    pms = point_models_from_results({"point_models": given_}, c.campaign.loadings)
    try:
        tables = build_tables(pms, c.reference, ref_alt_ft=c.h_ref, trim_shots=c.shots,
                              expected_points=campaign_points(c.campaign))
    except FlightIdError as err:
        assert err.code == "stitch_refused", err
        msg = err.problem.message
        missing = [a for a in AXES if not any(e.axis == a for e in given_)]
        # a refusal names the axis and the point models it lacks
        assert missing or "does not trim" in msg or "cannot be fitted" in msg, msg
        for axis in missing:
            assert f"no accepted {axis} point model" in msg
            assert all(r in msg for r in rejected if r.endswith(axis)), (msg, rejected)
        return "refused"
    model = StitchedModel(tables)
    by_id = {pm.axis_id(a): pm for pm in pms for a in pm.axes}
    with tempfile.TemporaryDirectory() as tmp:
        for fmt in FORMATS:
            back = load_stitched(export_stitched(model, Path(tmp) / fmt)).tables
            assert np.all(np.isfinite(back.derivatives)) and np.all(np.isfinite(back.trim))
            np.testing.assert_array_equal(back.derivatives, tables.derivatives)
            np.testing.assert_array_equal(back.trim, tables.trim)
    v = tables.anchor_vtas_ftps
    for axis in AXES:
        cols = [TABLE_NAMES.index(n) for n in AXIS_COLUMNS[axis]]
        anchors = []
        for i, cell in enumerate(tables.provenance["cells"]):
            if cell[axis]["status"] != "anchor":
                continue
            pm = by_id[cell[axis]["point_model"]]
            want = anchor_row(baseline(pm, c.reference, c.h_ref))[cols]
            np.testing.assert_array_equal(tables.derivatives[i, cols], want,
                                          err_msg=f"{pm.axis_id(axis)} not reproduced")
            anchors.append(i)
        assert anchors, axis
        for i, j in zip(anchors[:-1], anchors[1:]):
            grid = np.linspace(v[i], v[j], 25)
            between = tables.derivatives_at(grid)[:, cols]
            a, b = tables.derivatives[i, cols], tables.derivatives[j, cols]
            same = np.sign(a) * np.sign(b) > 0
            crossed = (np.sign(between) != np.sign(a)) & same
            assert not crossed.any(), [AXIS_COLUMNS[axis][k] for k in np.where(crossed.any(0))[0]]
    return "built"


def _run(c: Campaign, data: st.DataObject) -> None:
    n = len(c.entries)
    accepted = data.draw(st.lists(st.booleans(), min_size=n, max_size=n).filter(any),
                         label="accepted")
    outcome = check_pattern(c, accepted)
    print(outcome, "".join("a" if ok else "r" for ok in accepted))


@SETTINGS
@given(data=st.data())
def test_random_rejections_quick(quick: Campaign, data: st.DataObject) -> None:
    _run(quick, data)


@pytest.mark.slow
@SETTINGS
@given(data=st.data())
def test_random_rejections_full(full: Campaign, data: st.DataObject) -> None:
    _run(full, data)


@pytest.mark.parametrize("drop", ["TP2/heavy/lateral", "TP5/heavy/longitudinal"])
@pytest.mark.slow
def test_issue_patterns_full(full: Campaign, drop: str) -> None:
    """The two patterns of the issue (full campaign) build, bridged, not refused."""
    assert any(e.id == drop for e in full.entries)
    assert check_pattern(full, [e.id != drop for e in full.entries]) == "built"
