"""Truth airframe (flightsim/airframe.py): trims, exact linearization, calibration to the paper.

Truth here is analytic (kinematic and engine entries of the Jacobian, moment transfer) or the
paper's Table 2/3 numbers the airframe is calibrated to (targets of issue #3).
"""

from __future__ import annotations

import json
from functools import cache

import numpy as np
import pytest

from flightid.aircraft import HEAVY, LIGHT, Loading, loading_for_weight
from flightid.conventions import DEG, G_FTPS2
from flightid.errors import FlightIdError
from flightid.flightsim import CONTROL_NAMES, STATE_NAMES, Airframe, AirframeTrim, LinearAirframe
from flightid.flightsim.aero import AeroParams, aero_coefficients
from flightid.linear.modes import name_modes
from flightid.physics.rigidbody import rk4_step

ALT_FT = 20000.0
CAMPAIGN = [("heavy", 200.0), ("heavy", 250.0), ("heavy", 300.0), ("heavy", 360.0),
            ("heavy", 420.0), ("light", 300.0)]
LOADINGS = {"heavy": HEAVY, "light": LIGHT}
IX = {n: i for i, n in enumerate(STATE_NAMES)}
IU = {n: i for i, n in enumerate(CONTROL_NAMES)}

# Table 2 of the paper (300 KIAS, 20 kft, heavy); units u, w ft/s, q rad/s, surfaces deg.
PAPER_TABLE2 = {"Xw": 0.04917, "Zw": -0.6184, "Mq": -0.5354, "Zde": -1.746, "Zdf": -1.413,
                "Mde": -0.1638, "Mdf": 0.008682}


@cache
def airframe(loading: str) -> Airframe:
    return Airframe(LOADINGS[loading])


@cache
def trim_at(loading: str, kias: float, alt_ft: float = ALT_FT) -> AirframeTrim:
    return airframe(loading).trim(alt_ft, kias)


@cache
def linear(loading: str, kias: float, method: str = "complex") -> LinearAirframe:
    return airframe(loading).linearize(trim_at(loading, kias), method=method)


def modes_by_name(lin: LinearAirframe) -> dict[str, tuple[complex, float, float]]:
    return {m.name: (m.roots[0], m.zeta, m.omega_radps) for m in lin.modes()}


def short_period_roots(lin: LinearAirframe) -> list[complex]:
    f, _ = lin.longitudinal_matrices()
    return sorted(np.linalg.eigvals(f), key=abs)[2:]


# --- trim --------------------------------------------------------------------------------------
@pytest.mark.parametrize("loading,kias", CAMPAIGN)
def test_trim_campaign_points(loading: str, kias: float) -> None:
    tr = trim_at(loading, kias)
    af = airframe(loading)
    xdot = af.state_derivative(tr.x0, tr.controls0)
    acc = np.delete(xdot, [IX["phi"], IX["psi"], IX["north"], IX["east"], IX["h"]])
    print(f"{loading} {kias:.0f} KIAS: alpha {tr.alpha_deg:.3f} deg, theta {tr.theta_deg:.3f}, "
          f"de {tr.de_deg:.3f}, throttle {tr.throttle_deg:.2f} deg, thrust {tr.thrust_lbf:.0f} "
          f"lbf, Mach {tr.mach:.3f}, residual {np.max(np.abs(acc)):.1e}")
    assert np.max(np.abs(acc)) < 1e-6 and tr.residual_max < 1e-6
    assert tr.kias == pytest.approx(kias, rel=1e-10)
    assert tr.gamma_deg == pytest.approx(0.0, abs=1e-12)
    assert tr.vtas_ftps == pytest.approx(np.hypot(tr.u0_ftps, tr.w0_ftps), rel=1e-12)
    assert 0.5 < tr.alpha_deg < 15.0 and abs(tr.de_deg) < 25.0 and 0.0 < tr.throttle_deg < 100.0
    out = af.outputs(tr.x0, tr.controls0)
    # level unaccelerated flight: specific force = -gravity in body axes
    assert out["az"] == pytest.approx(-G_FTPS2 * np.cos(tr.theta_deg * DEG), rel=1e-9)
    assert out["ax"] == pytest.approx(G_FTPS2 * np.sin(tr.theta_deg * DEG), rel=1e-9)
    assert out["alpha"] == pytest.approx(tr.alpha_deg, rel=1e-12)
    assert out["dT"] == pytest.approx(tr.thrust_lbf)


@pytest.mark.parametrize("loading", ["heavy", "light"])
def test_trim_envelope(loading: str) -> None:
    af = airframe(loading)
    rows = []
    for alt in (10000.0, 20000.0, 30000.0):
        for kias in np.arange(180.0, 441.0, 20.0):
            if alt == 30000.0 and kias > 340.0:
                continue  # beyond Mach 0.9 at 30 kft (VSS envelope Mach 0.9 / 440 KCAS)
            tr = af.trim(alt, float(kias))
            rows.append((alt, kias, tr.alpha_deg, tr.de_deg, tr.throttle_deg, tr.mach,
                         tr.residual_max))
            assert tr.residual_max < 1e-6
            assert 0.5 < tr.alpha_deg < 16.0 and abs(tr.de_deg) < 25.0
            assert 0.0 < tr.throttle_deg < 100.0
    print(f"{loading}: alt, KIAS, alpha, de, throttle, Mach, residual")
    for r in rows:
        print("  {:6.0f} {:4.0f} {:6.2f} {:6.2f} {:6.1f} {:5.3f} {:.1e}".format(*r))


def test_fixed_throttle_trims_climb_and_descend() -> None:
    af = airframe("heavy")
    ref = trim_at("heavy", 300.0)
    rows = []
    for kias in (270.0, 280.0, 290.0, 300.0, 310.0, 320.0, 330.0):
        tr = af.trim(ALT_FT, kias, throttle_deg=ref.throttle_deg)
        rows.append((kias, tr.gamma_deg, tr.theta_deg, tr.alpha_deg, tr.de_deg))
        assert tr.residual_max < 1e-6
        assert tr.throttle_deg == ref.throttle_deg
        assert tr.theta_deg == pytest.approx(tr.alpha_deg + tr.gamma_deg, abs=1e-9)
    print("LSS stabilized points (KIAS, gamma, theta, alpha, de):")
    for r in rows:
        print("  {:4.0f} {:7.3f} {:7.3f} {:7.3f} {:7.3f}".format(*r))
    gam = np.array([r[1] for r in rows])
    assert abs(gam[3]) < 1e-8                      # the reference point is level
    assert np.all(np.diff(gam) < 0)                # slower -> climbs, faster -> descends
    de = np.array([r[4] for r in rows])
    assert np.all(np.diff(de) > 0)                 # speed-stable tail gradient (Fig. 15 sign)


def test_trim_with_vtas_and_gamma() -> None:
    af = airframe("heavy")
    tr = af.trim(ALT_FT, vtas_ftps=675.0, gamma_deg=3.0)
    assert tr.residual_max < 1e-6
    assert tr.gamma_deg == pytest.approx(3.0, abs=1e-10)
    assert tr.vtas_ftps == 675.0
    xdot = af.state_derivative(tr.x0, tr.controls0)
    assert xdot[IX["h"]] == pytest.approx(675.0 * np.sin(3.0 * DEG), rel=1e-9)


def test_bad_trim_requests() -> None:
    af = airframe("heavy")
    for kwargs in ({}, {"kias": 300.0, "vtas_ftps": 600.0}):
        with pytest.raises(FlightIdError) as err:
            af.trim(ALT_FT, **kwargs)
        assert err.value.problems[0].code == "bad_trim_request"
    with pytest.raises(FlightIdError) as err:
        af.trim(30000.0, 440.0)  # Mach 1.1
    assert err.value.problems[0].code == "trim_failed"
    with pytest.raises(FlightIdError):
        af.trim(60000.0, 300.0)
    with pytest.raises(FlightIdError):
        af.linearize(trim_at("heavy", 300.0), method="forward")
    with pytest.raises(FlightIdError) as err:
        af.state_derivative(np.zeros(12), np.zeros(6))
    assert err.value.problems[0].code == "bad_shape"


# --- linearization -------------------------------------------------------------------------------
@pytest.mark.parametrize("loading,kias", [("heavy", 200.0), ("heavy", 300.0), ("heavy", 420.0),
                                          ("light", 300.0)])
def test_central_differences_match_complex_step(loading: str, kias: float) -> None:
    cd, cs = linear(loading, kias, "central"), linear(loading, kias, "complex")
    for name, a, b in (("A", cd.A, cs.A), ("B", cd.B, cs.B)):
        big = np.abs(b) > 1e-6
        rel = np.max(np.abs(a - b)[big] / np.abs(b)[big])
        small = np.max(np.abs(a - b)[~big]) if np.any(~big) else 0.0
        print(f"{loading} {kias:.0f} {name}: max rel diff {rel:.2e} on |entry| > 1e-6, "
              f"max abs diff {small:.2e} below")
        assert rel < 1e-6
        assert small < 1e-7


def test_kinematic_gravity_and_engine_entries_are_exact() -> None:
    lin = linear("heavy", 300.0)
    tr = lin.trim
    a, b = lin.A, lin.B
    th = tr.theta_deg * DEG
    af = airframe("heavy")
    exact = {
        ("u", "theta"): -G_FTPS2 * np.cos(th),
        ("w", "theta"): -G_FTPS2 * np.sin(th),
        ("v", "phi"): G_FTPS2 * np.cos(th),
        ("theta", "q"): 1.0, ("phi", "p"): 1.0, ("phi", "r"): np.tan(th),
        ("psi", "r"): 1.0 / np.cos(th),
        ("u", "thrust"): 1.0 / HEAVY.mass_slug,
        ("h", "u"): np.sin(th), ("h", "w"): -np.cos(th),
        ("h", "theta"): tr.u0_ftps * np.cos(th) + tr.w0_ftps * np.sin(th),
        ("north", "u"): np.cos(th), ("east", "v"): 1.0,
        ("thrust", "thrust_dot"): 1.0,
        ("thrust_dot", "thrust"): -af.aero.omega_T_radps**2,
        ("thrust_dot", "thrust_dot"): -2.0 * af.aero.zeta_T * af.aero.omega_T_radps,
    }
    for (row, col), value in exact.items():
        got = a[IX[row], IX[col]]
        assert got == pytest.approx(value, rel=1e-13, abs=1e-15), (row, col)
    # engine: steady-state thrust per throttle degree
    k_t = af.thrust_command_lbf(1.0, tr.vtas_ftps, tr.alt_ft)
    assert b[IX["thrust_dot"], IU["dthrt"]] == pytest.approx(af.aero.omega_T_radps**2 * k_t,
                                                             rel=1e-13)
    assert tr.thrust_lbf == pytest.approx(k_t * tr.throttle_deg, rel=1e-13)
    # Eq. 7 / Eq. 8 matrices are exactly the corresponding blocks of the full Jacobian
    lon = [IX[s] for s in ("u", "w", "q", "theta")]
    lat = [IX[s] for s in ("v", "p", "r", "phi")]
    f, g = lin.longitudinal_matrices()
    np.testing.assert_allclose(f, a[np.ix_(lon, lon)], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(g[:, :2], b[np.ix_(lon, [IU["de"], IU["df"]])], rtol=1e-13)
    np.testing.assert_allclose(g[:, 2], a[lon, IX["thrust"]], rtol=1e-13, atol=1e-18)
    f, g = lin.lateral_matrices()
    np.testing.assert_allclose(f, a[np.ix_(lat, lat)], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(g, b[np.ix_(lat, [IU["da"], IU["dh"], IU["dr"]])], rtol=1e-13)
    assert lin.longitudinal["Xdt"] == pytest.approx(1.0 / HEAVY.mass_slug, rel=1e-13)
    # ax = X/m: its Jacobian row is the aerodynamic part of udot (Eq. 7 output rows)
    names, c, d = lin.longitudinal_outputs()
    assert names.index("alpha") == 1 and c[1, 1] == pytest.approx(1.0 / tr.u0_ftps)


def test_engine_is_the_second_order_lag_of_eq9() -> None:
    lin = linear("heavy", 300.0)
    ie = [IX["thrust"], IX["thrust_dot"]]
    eig = np.linalg.eigvals(lin.A[np.ix_(ie, ie)])
    wn = np.sqrt(np.prod(eig)).real
    zeta = -np.sum(eig).real / (2 * wn)
    print(f"engine: omega_T {wn:.6f} rad/s, zeta_T {zeta:.6f}")
    assert wn == pytest.approx(4.0, rel=1e-12) and zeta == pytest.approx(0.8, rel=1e-12)


def test_moment_transfer_to_cg() -> None:
    """The aerodynamics belong to the airframe: evaluated with the velocity of the reference point
    (v + omega x r_ref), moved to the cg with M_cg = M_ref + r_ref x F (+ thrust moment)."""
    heavy, light = airframe("heavy"), airframe("light")  # heavy cg = reference point
    tr = trim_at("heavy", 300.0)
    x, u = tr.x0.copy(), tr.controls0.copy()
    x[[1, 3, 4, 5]] = [15.0, 0.2, 0.05, -0.1]
    u[[2, 4]] = [3.0, -2.0]
    f_l, m_l = light.forces_moments(x, u)
    x_ref = x.copy()
    x_ref[0:3] += np.cross(x[3:6], light.r_ref_ft)  # the reference point's velocity
    f_ref, m_ref = heavy.forces_moments(x_ref, u)
    thrust = np.array([x[IX["thrust"]], 0.0, 0.0])
    m_ref = m_ref - np.cross(heavy.r_thrust_ft, thrust)
    np.testing.assert_allclose(f_l, f_ref, rtol=1e-14)
    expected = m_ref + np.cross(light.r_ref_ft, f_ref - thrust) + np.cross(light.r_thrust_ft,
                                                                          thrust)
    np.testing.assert_allclose(m_l, expected, rtol=1e-12)
    # the light cg is 2.5 in forward and 1.8 in lower than the heavy one (the reference point)
    np.testing.assert_allclose(light.r_ref_ft, [-2.5 / 12, 0.0, -1.8 / 12], rtol=1e-12)
    np.testing.assert_allclose(heavy.r_ref_ft, 0.0, atol=1e-15)


def test_cg_shift_moves_the_rate_derivatives_of_the_force() -> None:
    """Same state, two loadings: the force Jacobians agree in the velocity columns, and the rate
    columns differ by the reference point's velocity:
    dF/domega_cg = dF/domega_ref + dF/dv (e x r)."""
    tr = trim_at("heavy", 300.0)
    jac = {}
    for name in ("heavy", "light"):
        af = airframe(name)
        x = np.array([tr.x0 + 1e-20j * e for e in np.eye(14)])
        f, _ = af.forces_moments(x, np.broadcast_to(tr.controls0, (14, 6)))
        jac[name] = f.imag / 1e-20  # row k: dF/dx_k
    fh, fl, r = jac["heavy"], jac["light"], airframe("light").r_ref_ft
    np.testing.assert_allclose(fl[:3], fh[:3], rtol=1e-12)
    for k, e in enumerate(np.eye(3)):
        np.testing.assert_allclose(fl[3 + k], fh[3 + k] + np.cross(e, r) @ fh[:3], rtol=1e-9,
                                   atol=1e-9)


# --- calibration to the paper -----------------------------------------------------------------
def test_calibration_table_300_kias_heavy() -> None:
    lin = linear("heavy", 300.0)
    d = lin.longitudinal
    print("param      truth       paper      ratio")
    for name, paper in PAPER_TABLE2.items():
        print(f"{name:5s} {d[name]: 11.5g} {paper: 11.5g} {d[name] / paper: 9.3f}")
    for name in ("Xu", "Zu", "Mu", "Mw", "Xq", "Zq", "Xde", "Xdf", "Xdt", "Zdt", "Mdt"):
        print(f"{name:5s} {d[name]: 11.5g}")
    for name, paper in PAPER_TABLE2.items():
        assert 0.75 < d[name] / paper < 1.25, name
    assert abs(d["Mw"]) < 0.002
    assert d["Mu"] > 0.0  # the slightly unstable phugoid needs it (paper 0.0002066)
    tr = lin.trim
    print(f"Theta0 {tr.theta_deg:.3f} deg (paper 4.12), U0 {tr.u0_ftps:.2f} (673.6), "
          f"W0 {tr.w0_ftps:.2f} (48.6), V0 {tr.vtas_ftps:.2f} (675)")
    assert 3.5 < tr.theta_deg < 4.7
    assert tr.u0_ftps == pytest.approx(673.6, abs=3.0)
    assert tr.w0_ftps == pytest.approx(48.6, abs=3.0)


def test_modes_300_kias_heavy_near_table3() -> None:
    lin = linear("heavy", 300.0)
    modes = modes_by_name(lin)
    paper = {"short period": (0.9863, 0.5962), "phugoid": (-0.0745, 0.1081),
             "Dutch roll": (0.1606, 2.384), "roll": (1.0, 2.192), "spiral": (1.0, 0.02441)}
    print("mode           zeta    omega    (paper zeta, omega)")
    for name, (_, zeta, omega) in modes.items():
        print(f"{name:13s} {zeta: 7.4f} {omega: 8.4f}    {paper.get(name)}")
    _, zeta, omega = modes["short period"]
    assert 0.5 < omega < 0.7 and zeta > 0.8
    ev, zeta, omega = modes["phugoid"]
    assert zeta < 0.0 and 0.07 < omega < 0.15
    _, zeta, omega = modes["Dutch roll"]
    assert 0.1 < zeta < 0.25 and 2.0 < omega < 3.0
    ev, _, omega = modes["roll"]
    assert ev.real < 0 and 1.5 < omega < 3.0
    ev, _, omega = modes["spiral"]
    assert ev.real < 0 and omega < 0.1


def test_lateral_derivatives_are_f16_like() -> None:
    d = linear("heavy", 300.0).lateral
    print({k: round(v, 5) for k, v in d.items()})
    assert -0.2 < d["Yv"] < -0.1
    assert d["Lv"] < 0 and d["Nv"] > 0
    assert -3.0 < d["Lp"] < -2.0
    assert -0.5 < d["Nr"] < -0.3
    assert d["Ldr"] > 0 and d["Ndr"] < 0 and d["Ydr"] > 0
    assert abs(d["Nda"]) < 0.1 * abs(d["Lda"])
    assert d["Lda"] == pytest.approx(-0.49, rel=0.25)
    assert 0.3 < d["Ldh"] / d["Lda"] < 0.7


def test_short_period_trend_200_and_420_kias() -> None:
    low = short_period_roots(linear("heavy", 200.0))
    high = short_period_roots(linear("heavy", 420.0))
    print(f"200 KIAS short period roots {np.round(low, 4)} (paper about -0.15, -0.59)")
    print(f"420 KIAS short period roots {np.round(high, 4)} (paper about +1.2, -4.1)")
    assert all(abs(r.imag) < 1e-9 and r.real < 0 for r in low)
    real = sorted(r.real for r in high)
    assert all(abs(r.imag) < 1e-9 for r in high)
    assert real[0] < -2.0 and 0.6 < real[1] < 1.8


def _cm_alpha_nondim(lin: LinearAirframe, loading: Loading) -> float:
    tr = lin.trim
    return (lin.longitudinal["Mw"] * loading.iyy_slugft2 * tr.vtas_ftps
            / (tr.qbar_psf * 300.0 * 11.32))


def test_cm_alpha_rises_with_mach_above_06() -> None:
    p = AeroParams()
    alpha = 3.0 * DEG
    machs = np.array([0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9])
    h = 1e-20

    def cm(m: np.ndarray) -> np.ndarray:
        z = np.zeros_like(m)
        return aero_coefficients(alpha + 1j * h + z, z, m, z, z, z, z, z, z, z, z, p).Cm

    cma = cm(machs).imag / h
    print("Mach, Cm_alpha about the reference point (1/rad):", np.round(cma, 4))
    assert np.ptp(cma[machs <= 0.5]) < 0.002          # nearly constant below Mach 0.5
    assert np.all(np.diff(cma[machs >= 0.6]) > 0.01)   # Mach tuck: destabilizing above 0.6
    trims = [_cm_alpha_nondim(linear("heavy", k), HEAVY) for k in (300.0, 360.0, 420.0)]
    print("trim Cm_alpha at 300/360/420 KIAS:", np.round(trims, 4))
    assert trims[0] < trims[1] < trims[2] and trims[2] > 0.1


def test_light_loading_is_more_stable() -> None:
    heavy, light = linear("heavy", 300.0), linear("light", 300.0)
    print(f"Mw heavy {heavy.longitudinal['Mw']:.3e}, light {light.longitudinal['Mw']:.3e}; "
          f"Lda heavy {heavy.lateral['Lda']:.4f}, light {light.lateral['Lda']:.4f} "
          f"(paper -0.49, -0.61)")
    assert light.longitudinal["Mw"] < heavy.longitudinal["Mw"] - 5e-4
    ratio = light.lateral["Lda"] / heavy.lateral["Lda"]
    assert ratio == pytest.approx(HEAVY.ixx_slugft2 / LIGHT.ixx_slugft2, rel=0.05)
    assert light.lateral["Lda"] == pytest.approx(-0.61, rel=0.25)


def test_modes_at_every_test_point_and_json() -> None:
    print("point           mode            eigenvalue            zeta     omega")
    for loading, kias in CAMPAIGN:
        lin = linear(loading, kias)
        names = [m.name for m in lin.modes()]
        assert "Dutch roll" in names and "roll" in names and "spiral" in names
        assert sum("short period" in n for n in names) in (1, 2)
        assert not any(n[-1].isdigit() for n in names)  # never named by their order
        for m in lin.modes():
            print(f"{loading:5s} {kias:4.0f}  {m.name:15s} {m.roots[0].real: 9.4f}"
                  f"{m.roots[0].imag:+9.4f}j {m.zeta: 8.4f} {m.omega_radps: 8.4f}")
        d = json.loads(json.dumps(lin.to_dict()))
        assert d["trim"]["loading"] == loading and "Mde" in d["longitudinal"]
        assert len(d["modes"]) == len(names)


def test_modes_are_named_by_linear_modes() -> None:
    """One implementation: the airframe's modes are flightid.linear.modes.name_modes of its
    Eq. 7 and Eq. 8 matrices (the naming rules are tested in tests/unit/linear/test_modes.py);
    truth.json's mode entries are those modes."""
    for loading, kias in (("heavy", 200.0), ("heavy", 300.0), ("heavy", 420.0)):
        lin = linear(loading, kias)
        lon = name_modes(None, "longitudinal", matrix=lin.longitudinal_matrices()[0])
        lat = name_modes(None, "lateral", matrix=lin.lateral_matrices()[0])
        assert lin.modes() == lon + lat
        d = lin.to_dict()["modes"]
        for m, e in zip(lin.modes(), d):
            assert e["name"] == m.name and e["damping"] == m.zeta
            assert complex(e["eigenvalue_real"], e["eigenvalue_imag"]) == m.roots[0]
            assert e["frequency_radps"] == m.omega_radps
    names = [m.name for m in linear("heavy", 420.0).modes()]  # four real longitudinal roots
    assert set(names[:4]) == {"real root (short period, stable)",
                              "real root (short period, unstable)",
                              "real root (phugoid, stable)", "real root (phugoid, unstable)"}


# --- vectorization, wind, outputs -------------------------------------------------------------
def test_batch_evaluation_equals_single() -> None:
    af = airframe("heavy")
    tr = trim_at("heavy", 300.0)
    rng = np.random.default_rng(7)
    x = tr.x0 + rng.normal(size=(5, 2, 14)) * np.array(
        [20, 10, 10, 0.2, 0.1, 0.1, 0.2, 0.05, 1, 100, 100, 500, 200, 50])
    u = tr.controls0 + rng.normal(size=(5, 2, 6)) * 2.0
    wind = rng.normal(size=(5, 2, 3)) * 5.0
    batch = af.state_derivative(x, u, wind)
    assert batch.shape == (5, 2, 14)
    for i, j in ((0, 0), (3, 1), (4, 0)):
        np.testing.assert_allclose(batch[i, j], af.state_derivative(x[i, j], u[i, j], wind[i, j]),
                                   rtol=1e-13, atol=1e-12)


def test_wind_enters_aero_air_relative() -> None:
    af = airframe("heavy")
    tr = trim_at("heavy", 300.0)
    wind = np.array([10.0, -5.0, 8.0])
    rates = np.array([0.01, -0.02, 0.005])
    x_air = tr.x0.copy()
    x_air[0:3] -= wind
    x_air[3:6] -= rates
    f_w, m_w = af.forces_moments(tr.x0, tr.controls0, wind, rates)
    f_a, m_a = af.forces_moments(x_air, tr.controls0)
    np.testing.assert_allclose(f_w, f_a, rtol=1e-13)
    np.testing.assert_allclose(m_w, m_a, rtol=1e-13)
    out = af.outputs(tr.x0, tr.controls0, wind)
    assert out["alpha"] == pytest.approx(np.arctan((tr.w0_ftps - 8.0) / (tr.u0_ftps - 10.0))
                                         / DEG, rel=1e-12)
    # inertial kinematics are unchanged by the wind: position rate from inertial velocity
    xdot = af.state_derivative(tr.x0, tr.controls0, wind, rates)
    assert xdot[IX["north"]] == pytest.approx(af.state_derivative(tr.x0, tr.controls0)[9])


def test_outputs_and_sensor_acceleration() -> None:
    af = airframe("heavy")
    tr = trim_at("heavy", 300.0)
    x = tr.x0.copy()
    x[IX["q"]] = 5.0 * DEG
    x[IX["p"]] = 20.0 * DEG
    out = af.outputs(x, tr.controls0)
    for key in ("alpha", "beta", "vtas", "mach", "qbar", "h", "phi", "theta", "psi", "p", "q",
                "r", "ax", "ay", "az", "u", "v", "w", "udot", "vdot", "wdot", "dT"):
        assert key in out
    assert out["q"] == pytest.approx(5.0) and out["p"] == pytest.approx(20.0)
    assert out["qbar"] == pytest.approx(tr.qbar_psf, rel=1e-12)
    r = np.array([15.0, 1.0, -2.0])
    a_s = af.acceleration_at(x, tr.controls0, r)
    xdot = af.state_derivative(x, tr.controls0)
    w, wd = x[3:6], xdot[3:6]
    a_cg = np.array([out["ax"], out["ay"], out["az"]])
    np.testing.assert_allclose(a_s, a_cg + np.cross(wd, r) + np.cross(w, np.cross(w, r)),
                               rtol=1e-13)
    # the specific force plus gravity is the inertial acceleration (udot + omega x v)
    g_body = G_FTPS2 * np.array([-np.sin(x[7]), 0.0, np.cos(x[7])])
    # each side is a sum of terms of ~30 ft/s^2 that nearly cancel in x: rounding ~1e-14 ft/s^2
    np.testing.assert_allclose(a_cg + g_body, xdot[0:3] + np.cross(w, x[0:3]), rtol=1e-12,
                               atol=1e-12)


def test_leading_edge_flap_is_scheduled_and_smooth() -> None:
    af = airframe("heavy")
    dlef = [af.outputs(trim_at("heavy", k).x0, trim_at("heavy", k).controls0)["dlef"]
            for k in (200.0, 300.0, 420.0)]
    print("dlef at 200/300/420 KIAS (deg):", np.round(dlef, 3))
    assert dlef[0] > dlef[1] > dlef[2] > 0.0
    assert all(d < AeroParams().lef_max_deg for d in dlef)


def test_trim_is_a_steady_state_of_the_nonlinear_model() -> None:
    af = airframe("heavy")
    tr = trim_at("heavy", 300.0)
    x = tr.x0.copy()
    for _ in range(200):  # 2 s of RK4 at 100 Hz
        x = rk4_step(af.state_derivative, x, 0.01, tr.controls0)
    drift = x - tr.x0
    print(f"after 2 s at trim: du {drift[0]:.1e} ft/s, dw {drift[2]:.1e}, dq {drift[4]:.1e} "
          f"rad/s, dh {drift[11]:.1e} ft, north {drift[9]:.4f} ft")
    assert np.max(np.abs(drift[[0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 12, 13]])) < 1e-8
    assert drift[9] == pytest.approx(2.0 * tr.vtas_ftps, rel=1e-9)  # flies north at V0


@pytest.mark.parametrize("weight_lb", [22500.0, 28400.0])
def test_trims_for_the_loading_sweep(weight_lb: float) -> None:
    """Figs. 32-33 span 22,500-28,400 lb: loadings interpolated/extrapolated along the fuel line."""
    af = Airframe(loading_for_weight(weight_lb))
    for kias in (180.0, 300.0, 440.0):
        tr = af.trim(ALT_FT, kias)
        assert tr.residual_max < 1e-6 and abs(tr.de_deg) < 25.0 and 0 < tr.throttle_deg < 100
