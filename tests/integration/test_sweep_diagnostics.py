"""Adequacy diagnostics of the frequency-response path (issue 19 §2, docs/method.md §T6): every
sweep-path point model carries ``diagnostics`` with the keys of the transient path's (correlated
pairs, condition number, bound correction factors, input band vs modes, the prediction of the
VERIFY doublets) and its "data inadequate for ..." flags; a well-excited model has none, one fitted
over a band that leaves out its modes is flagged for them."""

from __future__ import annotations

import math

import pytest

from flightid.identify.diagnostics import CONDITION_MAX, THEIL_MAX

KEYS = {"method", "correlated_pairs", "condition_number", "correction_factors", "whiteness", "prediction",
        "input_band_radps", "modes_outside_band", "inadequate"}


def test_every_sweep_point_model_has_its_diagnostics(quick_results):
    pms = quick_results["point_models"]
    assert pms and all(p["method"] == "frequency_response" for p in pms)
    for p in pms:
        d = p["diagnostics"]
        assert set(d) == KEYS, p["id"]
        assert d["method"] == "frequency_response"
        assert 1.0 <= d["condition_number"] < CONDITION_MAX, p["id"]  # normalized: >= 1 by construction
        free = [k for k, v in p["parameters"].items() if v["status"] == "free"]
        assert set(d["correction_factors"]) == set(free)
        # the ratio colored / residual-scaled bound, as the parameter table has them
        for k, f in d["correction_factors"].items():
            row = p["parameters"][k]
            assert f == pytest.approx(row["cr_colored_percent"] / row["cr_scaled_percent"], rel=1e-9)
        # the fit band per input spans its responses' bands
        for inp, band in d["input_band_radps"].items():
            mine = [b for name, b in p["bands"].items() if name.endswith(f"/{inp}")]
            assert band == [min(b[0] for b in mine), max(b[1] for b in mine)]
        # the VERIFY doublets (never in a sweep fit) are predicted
        assert set(d["prediction"]) == set(p["verification"]["jrms"]) and d["prediction"]
        for name, pr in d["prediction"].items():
            assert pr["jrms"] == pytest.approx(p["verification"]["jrms"][name], rel=1e-6)
            assert all(0.0 <= t < 1.0 for t in pr["theil"].values())
        assert all(f.startswith("data inadequate for ") for f in d["inadequate"])


def test_the_well_excited_anchor_has_no_flag(quick_results):
    """TP3 (the anchor, sweeps 0.3-18 rad/s) in both axes: nothing inadequate; its rate and angle
    predictions are within Theil's 0.3."""
    tp3 = [p for p in quick_results["point_models"] if p["test_point"] == "TP3"]
    assert {p["axis"] for p in tp3} == {"longitudinal", "lateral"}
    for p in tp3:
        d = p["diagnostics"]
        assert d["inadequate"] == [], (p["id"], d["inadequate"])
        assert d["modes_outside_band"] == [] and d["correlated_pairs"] == []
        for pr in d["prediction"].values():
            assert all(pr["theil"][o] <= THEIL_MAX for o in ("q", "alpha", "p", "r", "beta") if o in pr["theil"])


def test_a_band_that_leaves_out_the_modes_is_flagged(quick_campaign, tmp_path, monkeypatch):
    """Every response fitted over 4-12 rad/s only (above the TP3 Dutch roll at 2.5 rad/s and roll
    mode at 2.2 rad/s): the model still fits, and the diagnostics say which modes the data cannot
    determine."""
    from flightid import pipeline
    from flightid.pipeline import identification

    monkeypatch.setattr(identification, "fit_band", lambda w, g2, *a, **k: (4.0, 12.0))
    out = pipeline.run_verify(quick_campaign, tmp_path, test_points=["TP3"], axes=["lateral"])
    assert out["failures"] == []
    (pm,) = out["point_models"]
    d = pm["diagnostics"]
    assert all(b == [4.0, 12.0] for b in d["input_band_radps"].values())
    modes = {m["name"]: m["frequency_radps"] for m in pm["modes"]}
    low = sorted(n for n, w in modes.items() if n in ("Dutch roll", "roll") and w < 4.0)
    assert low and sorted(d["modes_outside_band"]) == low
    band_flags = [f for f in d["inadequate"] if "outside every input's fit band" in f]
    assert len(band_flags) == len(low)
    assert all(f.startswith(f"data inadequate for the {n}: ") for f, n in zip(band_flags, low))
    assert math.isfinite(d["condition_number"])
