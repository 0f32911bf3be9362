"""Stitching that is correct or refuses (issue 20): a rejected axis of a point model is bridged
from the accepted anchors of that axis, never read as zeros; no anchor on an axis, or anchors
that cannot trim, refuse the build with the point models named.

The bug this reproduces: with TP2 lateral rejected the exported tables held zero lateral
derivatives at TP2's airspeed; with TP5 longitudinal rejected the build failed with
``stitch.trim_singular`` and nothing named the rejection.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from stitchtruth import ALT_FT

from flightid.aircraft import HEAVY
from flightid.errors import FlightIdError
from flightid.stitch.baseline import StitchPointModel, baseline
from flightid.stitch.campaign import regression_check
from flightid.stitch.export import export_stitched, load_stitched
from flightid.stitch.model import StitchedModel
from flightid.stitch.tables import (
    AXIS_COLUMNS,
    TABLE_NAMES,
    anchor_row,
    build_tables,
    column_axis,
    coverage_refusal,
)


def without(pm: StitchPointModel, axis: str) -> StitchPointModel:
    """``pm`` with one axis rejected: what the pipeline gets when only accepted models go in."""
    return dataclasses.replace(pm, axes=tuple(a for a in pm.axes if a != axis),
                               **{axis: {}})


def _cols(axis: str) -> list[int]:
    return [TABLE_NAMES.index(n) for n in AXIS_COLUMNS[axis]]


def test_column_axes() -> None:
    assert column_axis("L_p") == "lateral" and column_axis("M_w") == "longitudinal"
    assert column_axis("tau_de") == "longitudinal" and column_axis("tau_dr") == "lateral"
    assert column_axis("X_v") is None and column_axis("L_de") is None
    assert not set(AXIS_COLUMNS["longitudinal"]) & set(AXIS_COLUMNS["lateral"])


@pytest.mark.parametrize("fmt", ["stitched.json", "stitched_csv", "stitched.h5"])
def test_rejected_lateral_is_interpolated_not_zero(heavy_points: list[StitchPointModel],
                                                   trim_shots: list[dict], tmp_path: Path,
                                                   fmt: str) -> None:
    pts = [without(p, "lateral") if p.test_point == "TP2" else p for p in heavy_points]
    model = StitchedModel(build_tables(pts, HEAVY, trim_shots=trim_shots))
    back = load_stitched(export_stitched(model, tmp_path / fmt)).tables
    t = model.tables
    np.testing.assert_array_equal(back.derivatives, t.derivatives)
    i = list(t.anchor_names).index("TP2")
    lat = _cols("lateral")
    v = t.anchor_vtas_ftps
    frac = (v[i] - v[i - 1]) / (v[i + 1] - v[i - 1])
    lo, hi = t.derivatives[i - 1, lat], t.derivatives[i + 1, lat]
    want = lo + frac * (hi - lo)
    np.testing.assert_allclose(back.derivatives[i, lat], want, rtol=1e-12, atol=0.0)
    for n in ("L_p", "N_r", "L_da", "Y_v", "N_v"):
        j = TABLE_NAMES.index(n)
        assert back.derivatives[i, j] != 0.0 and np.sign(back.derivatives[i, j]) == np.sign(
            back.derivatives[i - 1, j])
    # the longitudinal cells at TP2 are TP2's own, exactly
    lon = _cols("longitudinal")
    np.testing.assert_array_equal(back.derivatives[i, lon],
                                  anchor_row(baseline(heavy_points[1], HEAVY, ALT_FT))[lon])
    cells = back.provenance["cells"][i]
    assert cells["lateral"] == {"status": "interpolated", "between": ["TP1", "TP3"]}
    assert cells["longitudinal"]["status"] == "anchor"
    assert cells["longitudinal"]["point_model"] == "TP2/heavy/longitudinal"
    assert back.provenance["bridged"] == ["TP2/lateral: interpolated"]


def test_rejected_longitudinal_end_anchor_is_held(heavy_points: list[StitchPointModel],
                                                  trim_shots: list[dict]) -> None:
    """TP5 longitudinal rejected: its cells hold TP4's; the trim table comes from the other
    longitudinal anchors and the trim shots (no ``stitch.trim_singular``)."""
    pts = [without(p, "longitudinal") if p.test_point == "TP5" else p for p in heavy_points]
    t = build_tables(pts, HEAVY, trim_shots=trim_shots)
    lon = _cols("longitudinal")
    np.testing.assert_array_equal(t.derivatives[4, lon], t.derivatives[3, lon])
    assert t.provenance["cells"][4]["longitudinal"] == {"status": "extrapolated-held",
                                                        "held_from": "TP4"}
    model = StitchedModel(t)
    full = StitchedModel(build_tables(heavy_points, HEAVY, trim_shots=trim_shots))
    got = model.trim(kias=420.0, alt_ft=ALT_FT)
    want = full.trim(kias=420.0, alt_ft=ALT_FT)
    print(f"\n420 KIAS trim, TP5 lon rejected vs all anchors: alpha {got.alpha_deg:.3f} vs "
          f"{want.alpha_deg:.3f} deg, de {got.de_deg:.3f} vs {want.de_deg:.3f} deg")
    assert abs(got.alpha_deg - want.alpha_deg) < 0.2 and abs(got.de_deg - want.de_deg) < 0.2


def test_lateral_from_the_other_loading(heavy_points: list[StitchPointModel],
                                        light_tp3: StitchPointModel) -> None:
    """TP3 heavy lateral rejected, TP3 light accepted: the light model anchors the lateral
    cells at 300 KIAS (baselined to heavy), the heavy one the longitudinal cells."""
    pts = [without(p, "lateral") if p.test_point == "TP3" else p for p in heavy_points]
    light = dataclasses.replace(light_tp3, test_point="TP3L")
    t = build_tables([*pts, light], HEAVY)
    i = list(t.anchor_names).index("TP3")
    lat = _cols("lateral")
    np.testing.assert_array_equal(t.derivatives[i, lat],
                                  anchor_row(baseline(light, HEAVY, ALT_FT))[lat])
    assert t.provenance["cells"][i]["lateral"]["point_model"] == "TP3L/light/lateral"


def test_refusals_name_the_point_models(heavy_points: list[StitchPointModel]) -> None:
    with pytest.raises(FlightIdError) as err:
        build_tables([without(p, "lateral") for p in heavy_points], HEAVY,
                     expected_points=["TP1/heavy", "TP6/heavy"])
    assert err.value.code == "stitch_refused"
    msg = err.value.problem.message
    assert "no accepted lateral point model" in msg
    assert "TP1/heavy/lateral" in msg and "TP5/heavy/lateral" in msg and "TP6/heavy/lateral" in msg
    assert "longitudinal point model" not in msg
    # an accepted longitudinal model that cannot trim (all derivatives zero: singular)
    dead = dataclasses.replace(heavy_points[1],
                               longitudinal={k: 0.0 for k in heavy_points[1].longitudinal})
    with pytest.raises(FlightIdError) as err:
        build_tables([heavy_points[0], dead, *heavy_points[2:]], HEAVY)
    assert err.value.code == "stitch_refused"
    assert "TP2/heavy/longitudinal does not trim" in err.value.problem.message
    assert coverage_refusal(["TP1/heavy/longitudinal", "TP1/heavy/lateral"]) is None
    assert "TP2/heavy/longitudinal" in coverage_refusal(["TP1/heavy/lateral"], ["TP2/heavy"])


def test_regression_flags() -> None:
    val = {"roll": {"jrms": 1.45}, "yaw": {"jrms": 0.60}, "pitch": {"jrms": 0.50}}
    r = regression_check(val, {"roll": 0.55, "yaw": 0.52}, "pipeline job 3")
    assert r["available"] and r["flagged"] == ["roll"]
    assert r["records"]["roll"]["rise_percent"] == pytest.approx(100 * (1.45 / 0.55 - 1))
    assert not r["records"]["yaw"]["flag"] and r["records"]["pitch"]["baseline_jrms"] is None
    assert "no baseline for pitch" in r["note"] and "roll" in r["note"]
    none = regression_check(val, None, "no pipeline run stitched every point model")
    assert not none["available"] and none["flagged"] == []
    assert "not available (no pipeline run stitched every point model)" in none["note"]
