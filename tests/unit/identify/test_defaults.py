"""Default parameter status (docs/method.md §8) and a manifest table on top."""

from __future__ import annotations

from flightid.conventions import G_FTPS2
from flightid.identify.defaults import DEFAULT_VANE_LAG_S, default_parameters
from flightid.identify.structures import TABLE2_TRIM, lateral_structure, longitudinal_structure
from flightid.io.campaign import IdentificationSpec

TRIM = {"U0": TABLE2_TRIM.U0_ftps}
LSS = {"constraints": [{"parameter": "Mu", "equation": {"c0": 1e-4, "Mw": 0.5, "Mde": 0.1,
                                                        "Mxx": 9.0}}]}


def test_longitudinal_without_lss() -> None:
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de", "df"), outputs=("q", "az", "alpha"))
    start: dict[str, float] = {}
    d = default_parameters(s, start, trim=TRIM, lss=None, vane_lag_s=None)
    st = d.parameters.status
    assert st["tau_de"] == st["tau_df"] == "fixed" and st["tau_alpha"] == "free"
    assert start["tau_alpha"] == DEFAULT_VANE_LAG_S and start["tau_de"] == 0.0
    assert st["Xu"] == st["Zu"] == st["Mu"] == "fixed"
    assert d.parameters.values["Zu"] == -2.0 * G_FTPS2 / TRIM["U0"]
    assert all(st[k] == "free" for k in ("Xw", "Zw", "Mq", "Mde", "Zdf"))
    assert d.fix_instead == {"tau_alpha": DEFAULT_VANE_LAG_S} and d.keep == []


def test_longitudinal_with_lss_constraint_keeps_mw() -> None:
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q", "az"))
    d = default_parameters(s, {}, trim=TRIM, lss=LSS, vane_lag_s=0.05)
    assert d.parameters.status["Mu"] == "constrained"
    assert set(d.parameters.constraints["Mu"].coefficients) == {"Mw", "Mde"}  # names it has
    assert d.keep == ["Mw"]


def test_manifest_table_wins() -> None:
    s = lateral_structure(TABLE2_TRIM, inputs=("da", "dr"), outputs=("p", "r", "ay", "beta"))
    spec = IdentificationSpec("TP3", "lateral", fixed={"tau_beta": 0.02, "Yp": 0.0},
                              eliminated=("Yr",))
    d = default_parameters(s, {}, trim=TRIM, lss=None, vane_lag_s=0.05, spec=spec)
    st = d.parameters.status
    assert st["tau_beta"] == "fixed" and d.parameters.values["tau_beta"] == 0.02
    assert st["Yp"] == "fixed" and st["Yr"] == "eliminated" and st["tau_da"] == "fixed"
    assert d.fix_instead == {}
