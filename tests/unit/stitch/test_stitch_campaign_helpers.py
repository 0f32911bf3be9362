"""Campaign-level helpers of the stitch: trim points from records, Eq. 12 grouping, JSON-strict
results, errors that name the place."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from flightid.aircraft import HEAVY, LIGHT
from flightid.conventions import DEG
from flightid.errors import FlightIdError
from flightid.io.records import Record
from flightid.jsonutil import jsonable as json_ready
from flightid.stitch.baseline import StitchPointModel
from flightid.stitch.campaign import inertia_ratios, steady_point


def _record(gamma_deg: float, alpha_deg: float, n: int = 641) -> Record:
    t = np.arange(n) / 64.0
    v = 700.0
    h = 20000.0 + v * math.sin(gamma_deg * DEG) * t
    ch = {"vtas": np.full(n, v), "h": h, "theta": np.full(n, alpha_deg + gamma_deg),
          "alpha": np.full(n, 1.02 * alpha_deg + 0.15), "de": np.full(n, -1.0),
          "df": np.zeros(n), "dT": np.full(n, 3000.0)}
    units = {"vtas": "ft/s", "h": "ft", "theta": "deg", "alpha": "deg", "de": "deg", "df": "deg",
             "dT": "lbf"}
    return Record.create("climb", t, ch, units, {"maneuver": "trim", "axis": "none"})


def test_steady_point_alpha_from_attitude_and_flight_path() -> None:
    rec = _record(gamma_deg=1.5, alpha_deg=4.0)
    pt = steady_point(rec)
    print(f"\ngamma {pt['gamma_deg']:.6f} deg, alpha {pt['alpha_deg']:.6f} deg (vane mean "
          f"{pt['alpha_vane_deg']:.3f} deg)")
    assert pt["gamma_deg"] == pytest.approx(1.5, abs=1e-9)
    assert pt["alpha_deg"] == pytest.approx(4.0, abs=1e-9)
    assert pt["thrust_lbf"] == 3000.0 and pt["de_deg"] == -1.0 and pt["dr_deg"] == 0.0
    win = steady_point(rec, 2.0, 6.0)
    assert win["t0_s"] == pytest.approx(2.0) and win["t1_s"] == pytest.approx(6.0)
    with pytest.raises(FlightIdError) as e:
        steady_point(rec, 2.0, 2.05)
    assert e.value.problem.field == "lss_windows_s"


def _pm(tp: str, loading, Lda: float) -> StitchPointModel:
    return StitchPointModel(test_point=tp, alt_ft=20000.0, kias=300.0, vtas_ftps=675.0,
                      loading=loading, trim={}, longitudinal={}, lateral={"Lda": Lda})


def test_inertia_ratio_groups_by_condition_not_name() -> None:
    ratio = HEAVY.ixx_slugft2 / LIGHT.ixx_slugft2
    out = inertia_ratios([_pm("TP3", HEAVY, -0.5), _pm("TP3L", LIGHT, -0.5 * ratio * 1.01)])
    assert len(out) == 1 and out[0]["light"] == "TP3L" and out[0]["heavy"] == "TP3"
    assert out[0]["error_percent"] == pytest.approx(1.0, rel=1e-9)
    assert inertia_ratios([_pm("TP3", HEAVY, -0.5)]) == []


def test_json_ready_is_json_strict() -> None:
    d = json_ready({"a": [1.0, math.nan, -math.inf], "b": np.float64(2.5), "c": np.arange(2),
                    "d": None, "e": (True, "x")})
    assert json.loads(json.dumps(d, allow_nan=False)) == {"a": [1.0, None, None], "b": 2.5,
                                                          "c": [0, 1], "d": None,
                                                          "e": [True, "x"]}
