"""Nondimensional derivatives: round trip and the Cm_de magnitude of the paper."""

from __future__ import annotations

import numpy as np

from flightid.aircraft import F16_GEOMETRY, HEAVY
from flightid.conventions import KT_TO_FTPS
from flightid.identify.structures import TABLE2_LONGITUDINAL
from flightid.linear.nondim import FlightCondition, dimensional, nondimensional

QBAR_300KCAS = 0.5 * 0.0023769 * (300 * KT_TO_FTPS) ** 2  # lbf/ft^2, EAS ~ CAS at M 0.6
COND = FlightCondition(QBAR_300KCAS, 673.6, HEAVY, F16_GEOMETRY)
LATERAL = {"Yv": -0.15, "Yp": 0.01, "Yr": 0.2, "Lv": -0.06, "Lp": -2.5, "Lr": 0.5, "Nv": 0.01,
           "Np": -0.02, "Nr": -0.4, "Lda": -0.49, "Nda": -0.005, "Ydr": 0.12, "Ldr": 0.05,
           "Ndr": -0.06}


def test_round_trip() -> None:
    lon = {k: v for k, v in TABLE2_LONGITUDINAL.items() if not k.startswith("tau")}
    for d in (lon, LATERAL):
        c = nondimensional(d, COND)
        back = dimensional(c, COND)
        converted = {k for k in d if not k.endswith("dt")}
        assert set(back) >= converted
        for k in converted:
            assert np.isclose(back[k], d[k], rtol=1e-12, atol=1e-15), k


def test_paper_magnitudes() -> None:
    c = nondimensional(TABLE2_LONGITUDINAL, COND)
    print({k: round(v, 4) for k, v in c.items()})
    assert -0.8 < c["Cm_de"] < -0.55  # the paper's Table 2: Cm_de about -0.7 per rad
    assert c["Cm_alpha"] == 0.0  # Mw = 0: no static margin
    assert c["Cm_q"] < 0 and c["Cz_alpha"] < 0
    lat = nondimensional(LATERAL, COND)
    assert lat["Cl_beta"] < 0 < lat["Cn_beta"] and lat["Cl_p"] < 0 and lat["Cn_r"] < 0
    # unpriming with Ixz: Cl_beta differs from the primed scaling by the Ixz/Ixx N' term
    ixx, ixz = HEAVY.ixx_slugft2, HEAVY.ixz_slugft2
    lv = LATERAL["Lv"] - ixz / ixx * LATERAL["Nv"]
    expect = lv * ixx * COND.U0_ftps / (COND.qbar_psf * 300.0 * 30.0)
    assert np.isclose(lat["Cl_beta"], expect, rtol=1e-12)
