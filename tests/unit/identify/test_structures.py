"""Eq. 7 / Eq. 8 structures, sensors and parameter status (docs/method.md §8.1, 8.3, 1 item 3)."""

from __future__ import annotations

import numpy as np
import pytest

from flightid.conventions import DEG, G_FTPS2
from flightid.errors import FlightIdError
from flightid.identify.structures import (
    R2D,
    TABLE2_LONGITUDINAL,
    TABLE2_TRIM,
    Entry,
    ModelStructure,
    Sensor,
    lateral_structure,
    longitudinal_structure,
    parameter_set,
    parameter_unit,
    structure_from_dict,
)

W = np.geomspace(0.1, 20.0, 25)
LAT = {"Yv": -0.15, "Yp": 0.0, "Yr": 0.0, "Lv": -0.06, "Lp": -2.5, "Lr": 0.5, "Nv": 0.01,
       "Np": -0.02, "Nr": -0.4, "Yda": 0.0, "Lda": -0.49, "Nda": -0.005, "Ydr": 0.12,
       "Ldr": 0.05, "Ndr": -0.06}


def _lon(**kw):
    s = longitudinal_structure(TABLE2_TRIM, **kw)
    vals = {k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names}
    return s, s.build(vals)


def test_eq7_matrices_and_output_rows() -> None:
    s, m = _lon()
    U0, W0, th = TABLE2_TRIM.U0_ftps, TABLE2_TRIM.W0_ftps, TABLE2_TRIM.Theta0_rad
    t2 = TABLE2_LONGITUDINAL
    A, B, C, D = m.to_abcd()
    assert np.allclose(A, [[t2["Xu"], t2["Xw"], t2["Xq"] - W0, -G_FTPS2 * np.cos(th)],
                           [t2["Zu"], t2["Zw"], t2["Zq"] + U0, -G_FTPS2 * np.sin(th)],
                           [t2["Mu"], t2["Mw"], t2["Mq"], 0.0], [0, 0, 1, 0]])
    o = s.outputs.index
    # Eq. 7 output rows: ax, az are the aerodynamic parts, udot/wdot the state derivatives
    assert np.allclose(C[o("ax")], [t2["Xu"], t2["Xw"], t2["Xq"], 0.0], atol=1e-12)
    assert np.allclose(D[o("ax")], [t2["Xde"], t2["Xdf"], t2["Xdt"]])
    assert np.allclose(C[o("az")], [t2["Zu"], t2["Zw"], t2["Zq"], 0.0], atol=1e-12)
    assert np.allclose(D[o("az")], [t2["Zde"], t2["Zdf"], t2["Zdt"]])
    assert np.allclose(C[o("udot")], A[0]) and np.allclose(C[o("wdot")], A[1])
    assert np.allclose(C[o("q")], [0, 0, R2D, 0]) and np.allclose(C[o("theta")], [0, 0, 0, R2D])
    V2 = U0**2 + W0**2
    assert np.allclose(C[o("alpha")], [-R2D * W0 / V2, R2D * U0 / V2, 0, 0])


def test_kinematics_in_frequency_domain() -> None:
    s, m = _lon()
    T = m.frequency_response(W)
    o = s.outputs.index
    jw = 1j * W[:, None]
    assert np.allclose(T[:, o("q")], jw * T[:, o("theta")])  # q = s theta, both deg
    U0, th = TABLE2_TRIM.U0_ftps, TABLE2_TRIM.Theta0_rad
    az_kin = T[:, o("wdot")] - U0 * T[:, o("q")] * DEG + G_FTPS2 * np.sin(th) * T[:, o("theta")] * DEG
    assert np.allclose(T[:, o("az")], az_kin)


def test_duplicate_sensor_lever_arm_and_pade() -> None:
    sensors = {"az2": Sensor("az", x_ft=-10.0), "ax2": Sensor("ax", z_ft=2.0),
               "alpha": Sensor("alpha", x_ft=15.0)}
    s, m = _lon(outputs=("q", "az", "az2", "ax", "ax2", "alpha"), sensors=sensors)
    s0, m0 = _lon(outputs=("alpha",))
    T = m.frequency_response(W)
    o = s.outputs.index
    qdot = 1j * W[:, None] * T[:, o("q")] * DEG  # rad/s^2 per input unit
    assert np.allclose(T[:, o("az2")], T[:, o("az")] + 10.0 * qdot)  # az_s = az - x qdot
    assert np.allclose(T[:, o("ax2")], T[:, o("ax")] + 2.0 * qdot)  # ax_s = ax + z qdot
    U0, W0 = TABLE2_TRIM.U0_ftps, TABLE2_TRIM.W0_ftps
    vane = m0.frequency_response(W)[:, 0] - R2D * U0 * 15.0 / (U0**2 + W0**2) * T[:, o("q")] * DEG
    assert np.allclose(T[:, o("alpha")], vane)
    vals = {k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names}
    delayed = s.build({**vals, "tau_alpha": 0.045})
    ratio = delayed.frequency_response(W, "alpha", "de") / m.frequency_response(W, "alpha", "de")
    a = 2 / 0.045
    assert np.allclose(ratio, (a - 1j * W) / (a + 1j * W))


def test_structures_adapt_to_the_campaign() -> None:
    s, m = _lon(inputs=("de",), outputs=("q", "az"))
    assert s.inputs == ("de",) and "Zdf" not in s.parameter_names and "tau_alpha" not in s.parameter_names
    assert m.G.shape == (4, 1)
    full, mf = _lon()
    sub = full.with_outputs(("az", "q"))
    vals = {k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in sub.parameter_names}
    assert "tau_alpha" not in sub.parameter_names
    assert np.allclose(sub.build(vals).frequency_response(W), mf.frequency_response(W)[:, [3, 0]])
    lat = lateral_structure(TABLE2_TRIM, inputs=("da", "dr"))
    assert {"Lda", "Ndr", "tau_da", "tau_beta"} <= set(lat.parameter_names)
    assert "Ldh" not in lat.parameter_names
    vals = {k: LAT.get(k, 0.0) for k in lat.parameter_names}
    lm = lat.build(vals)
    T = lm.frequency_response(W)
    o = lat.outputs.index
    U0, W0, th = TABLE2_TRIM.U0_ftps, TABLE2_TRIM.W0_ftps, TABLE2_TRIM.Theta0_rad
    ay_kin = (T[:, o("vdot")] - W0 * T[:, o("p")] * DEG + U0 * T[:, o("r")] * DEG
              - G_FTPS2 * np.cos(th) * T[:, o("phi")] * DEG)
    assert np.allclose(T[:, o("ay")], ay_kin)
    A = lm.to_abcd()[0]
    assert np.isclose(A[3, 2], np.tan(th)) and np.isclose(A[0, 3], G_FTPS2 * np.cos(th))
    with pytest.raises(FlightIdError):
        longitudinal_structure(TABLE2_TRIM, outputs=("q", "az2"))  # az2 needs a Sensor
    with pytest.raises(FlightIdError):
        longitudinal_structure({"U0": 600.0}, outputs=("q",))


def test_user_declared_structure() -> None:
    # first-order pitch: M qdot = Mq q + Mde de with an M entry, output q in deg/s
    s = ModelStructure("pitch", ("q",), ("de",), ("q",),
                       {"Mq": (Entry("F", "q", "q"),), "Mde": (Entry("G", "q", "de"),),
                        "m": (Entry("M", "q", "q"),)},
                       fixed=(Entry("H0", "q", "q", R2D),))
    m = s.build({"Mq": -2.0, "Mde": -0.5, "m": 1.0})  # M = 1 + 1 = 2
    assert np.allclose(m.frequency_response([1.0], "q", "de"), R2D * -0.5 / (2j + 2.0))
    same = structure_from_dict({"name": "pitch", "states": ["q"], "inputs": ["de"],
                                "outputs": ["q"], "fixed": [["H0", "q", "q", R2D]],
                                "parameters": {"Mq": [["F", "q", "q"]], "Mde": [["G", "q", "de"]],
                                               "m": [["M", "q", "q", 1.0]]}})
    assert np.allclose(same.build({"Mq": -2.0, "Mde": -0.5, "m": 1.0}).frequency_response([1.0]),
                       m.frequency_response([1.0]))
    with pytest.raises(FlightIdError):
        structure_from_dict({"name": "x", "states": ["q"]})
    with pytest.raises(FlightIdError):
        ModelStructure("bad", ("q",), ("de",), ("q",), {"X": (Entry("F", "q", "w"),)})


def test_parameter_status_from_config() -> None:
    s = longitudinal_structure(TABLE2_TRIM)
    cfg = {"fixed": {"Xu": -0.002277, "Zu": -0.04708}, "eliminated": ["Xq", "Zq", "Mw"],
           "constraints": [{"parameter": "Mu", "equation": {"c0": 1e-5, "Mde": -0.0012908,
                                                            "Mdf": -0.00056088}}]}
    ps = parameter_set(s, TABLE2_LONGITUDINAL, cfg)
    assert ps.status["Xu"] == "fixed" and ps.status["Mw"] == "eliminated"
    assert ps.status["Mu"] == "constrained" and ps.status["Mq"] == "free"
    assert ps.status["tau_de"] == "fixed"  # delays stay fixed unless freed
    vals = ps.expand()
    assert vals["Mu"] == pytest.approx(1e-5 - 0.0012908 * -0.1638 - 0.00056088 * 0.008682, rel=1e-14)
    only = parameter_set(s, TABLE2_LONGITUDINAL, {"free": ["Mq", "tau_de"]})
    assert only.free == ("Mq", "tau_de") and only.status["Zw"] == "fixed"
    for bad in ({"fixed": {"Xu": 0.0}, "eliminated": ["Xu"]}, {"free": ["Nope"]},
                {"constraints": [{"parameter": "Mu"}]}, {"freee": []},
                {"constraints": [{"parameter": "Mu", "equation": {"Zu": 1.0}},
                                 {"parameter": "Zu", "equation": {"Zw": 1.0}}]}):
        with pytest.raises(FlightIdError):
            parameter_set(s, TABLE2_LONGITUDINAL, bad)


def test_structures_from_the_synthetic_airframe_linearization() -> None:
    """Interface check with flightid.flightsim.airframe: its Eq. 7/8 dicts build our structures
    (trim, derivative names, delays defaulting to 0) with identical F, G and output rows."""
    airframe = pytest.importorskip("flightid.flightsim.airframe")
    af = airframe.Airframe()
    lin = af.linearize(af.trim(20000.0, 300.0))
    lon = longitudinal_structure(lin.longitudinal)
    m = lon.build(lin.longitudinal)
    F, G = lin.longitudinal_matrices()
    assert np.allclose(m.F, F, rtol=0, atol=1e-14) and np.allclose(m.G, G, rtol=0, atol=1e-14)
    names, C_ref, D_ref = lin.longitudinal_outputs()
    A, B, C, D = m.to_abcd()
    for k, name in enumerate(names):
        scale = R2D if name in ("q", "theta", "alpha") else 1.0
        j = lon.outputs.index(name)
        if name == "alpha":  # ours (U0 w - W0 u)/V0^2, theirs the paper's w/U0
            U0, W0 = lin.longitudinal["U0"], lin.longitudinal["W0"]
            assert np.isclose(C[j, 1], R2D * C_ref[k, 1], rtol=0.006)
            assert np.isclose(C[j, 0], -R2D * W0 / (U0**2 + W0**2))
            continue
        assert np.allclose(C[j], scale * C_ref[k], rtol=1e-12, atol=1e-12 * scale), name
        assert np.allclose(D[j], scale * D_ref[k], rtol=1e-12, atol=1e-12), name
    lat = lateral_structure(lin.lateral)
    ml = lat.build(lin.lateral)
    F, G = lin.lateral_matrices()
    assert np.allclose(ml.F, F, rtol=0, atol=1e-14) and np.allclose(ml.G, G, rtol=0, atol=1e-14)
    names, C_ref, D_ref = lin.lateral_outputs()
    C, D = ml.to_abcd()[2:]
    for k, name in enumerate(names):
        scale = R2D if name in ("p", "r", "phi", "beta") else 1.0
        j = lat.outputs.index(name)
        assert np.allclose(C[j], scale * C_ref[k], atol=1e-12 * scale), name
        assert np.allclose(D[j], scale * D_ref[k], atol=1e-12), name


def test_a_priori_start_signs_and_scaling() -> None:
    """Generic start values have the textbook signs and scale with dynamic pressure."""
    from flightid.identify.structures import a_priori_start
    args = dict(mass_slug=851.0, inertia_slugft2=(10773.0, 73354.0, 91638.0),
                wing_area_ft2=300.0, span_ft=30.0, chord_ft=11.32)
    lon = a_priori_start("longitudinal", TABLE2_TRIM, 290.0, inputs=("de", "df"), **args)
    lat = a_priori_start("lateral", TABLE2_TRIM, 290.0, inputs=("da", "dr"), **args)
    assert lon["Zw"] < 0 and lon["Mq"] < 0 and lon["Zde"] < 0 and lon["Mde"] < 0
    assert lat["Yv"] < 0 and lat["Lv"] < 0 and lat["Nv"] > 0 and lat["Lp"] < 0 and lat["Nr"] < 0
    assert lat["Lda"] < 0 and lat["Ndr"] < 0 and lat["Ydr"] > 0
    lon2 = a_priori_start("longitudinal", TABLE2_TRIM, 580.0, inputs=("de",), **args)
    assert lon2["Mde"] == pytest.approx(2 * lon["Mde"]) and lon2["Mq"] == pytest.approx(2 * lon["Mq"])
    with pytest.raises(FlightIdError):
        a_priori_start("vertical", TABLE2_TRIM, 290.0, inputs=(), **args)


def test_parameter_units_follow_the_table2_convention() -> None:
    """States u, v, w ft/s, p, q, r rad/s; surfaces deg, thrust lbf (module docstring)."""
    want = {"Xu": "1/s", "Zw": "1/s", "Mq": "1/s", "Lp": "1/s", "Nr": "1/s",
            "Mw": "rad/s^2/(ft/s)", "Lv": "rad/s^2/(ft/s)", "Xq": "ft/s^2/(rad/s)",
            "Yr": "ft/s^2/(rad/s)", "Zde": "ft/s^2/deg", "Mde": "rad/s^2/deg",
            "Ndr": "rad/s^2/deg", "Xdt": "ft/s^2/lbf", "Mdt": "rad/s^2/lbf", "tau_de": "s",
            "tau_alpha": "s", "Kfoo": "", "Mw2": ""}
    assert {n: parameter_unit(n) for n in want} == want
    lon = longitudinal_structure(TABLE2_TRIM, inputs=("de", "df", "dT"))
    lat = lateral_structure(TABLE2_TRIM, inputs=("da", "dh", "dr"))
    assert all(parameter_unit(n) for n in lon.parameter_names + lat.parameter_names)


def test_fixed_parameter_of_an_absent_input_is_kept_not_excited() -> None:
    """Table 2 fixes the throttle derivatives; data without a thrust channel builds a structure
    without dT: the fixed values are kept (not excited), a typo is still an error."""
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de", "df"))
    ps = parameter_set(s, TABLE2_LONGITUDINAL, {"fixed": {"Xdt": 0.1441, "Zdt": 0.01515,
                                                          "tau_dt": 0.0, "Mde": -0.1638}})
    assert dict(ps.not_excited) == {"Xdt": 0.1441, "Zdt": 0.01515, "tau_dt": 0.0}
    assert "Xdt" not in ps.names and ps.status["Mde"] == "fixed"
    with pytest.raises(FlightIdError) as err:
        parameter_set(s, TABLE2_LONGITUDINAL, {"fixed": {"Xdx": 1.0}})
    assert err.value.code == "unknown_parameter"
    with pytest.raises(FlightIdError):  # a lateral name on a longitudinal structure
        parameter_set(s, TABLE2_LONGITUDINAL, {"fixed": {"Lda": 1.0}})
