"""Modal analysis: the Table 2 model reproduces Table 3; naming of real-root cases."""

from __future__ import annotations

import numpy as np

from flightid.conventions import DEG, G_FTPS2
from flightid.identify.structures import TABLE2_LONGITUDINAL, TABLE2_TRIM, longitudinal_structure
from flightid.linear.modes import mode, name_modes

TABLE3 = {"short period": (0.9863, 0.5962), "phugoid": (-0.0745, 0.1081)}


def test_table2_model_gives_table3_modes() -> None:
    structure = longitudinal_structure(TABLE2_TRIM)
    model = structure.build({**TABLE2_LONGITUDINAL, "tau_alpha": 0.0})
    assert np.isclose(model.F[0, 3], -32.09, atol=0.005)  # -g cos(Theta0), Table 2
    assert np.isclose(model.F[1, 3], -2.314, atol=0.005)  # -g sin(Theta0)
    assert np.isclose(G_FTPS2 * np.sin(4.12 * DEG), 2.3115, atol=1e-3)
    modes = name_modes(model.eigenvalues(), "longitudinal")
    print(f"{'mode':14s} {'zeta':>8s} {'Table 3':>8s} {'omega':>8s} {'Table 3':>8s}")
    for name, (z, w) in TABLE3.items():
        m = mode(modes, name)
        print(f"{name:14s} {m.zeta:8.4f} {z:8.4f} {m.omega_radps:8.4f} {w:8.4f}")
        assert abs(m.zeta - z) <= 0.02 * abs(z)
        assert abs(m.omega_radps - w) <= 0.02 * w
    assert not mode(modes, "phugoid").stable and mode(modes, "short period").stable


def test_real_roots_are_called_real_roots_never_by_order() -> None:
    ph = -0.01 + 0.11j
    low = name_modes([-0.15, -0.59, ph, np.conj(ph)], "longitudinal")  # 200 KIAS, Section VI
    names = {m.name: m.roots[0].real for m in low}
    assert names == {"phugoid": -0.01, "real root (short period, fast)": -0.59,
                     "real root (short period, slow)": -0.15}
    high = name_modes([-4.1, 1.2, ph, np.conj(ph)], "longitudinal")  # 420 KIAS
    sp = {m.name: m for m in high if m.name.startswith("real root")}
    assert set(sp) == {"real root (short period, stable)", "real root (short period, unstable)"}
    unstable = sp["real root (short period, unstable)"]
    assert unstable.zeta == -1.0 and np.isclose(unstable.omega_radps, 1.2)
    assert not unstable.oscillatory and not unstable.stable
    assert np.isclose(unstable.time_to_half_or_double_s, np.log(2) / 1.2)
    four = name_modes([-3.0, -1.0, -0.02, -0.05], "longitudinal")
    assert not any(m.name[-1].isdigit() for m in four)


def test_names_from_eigenvectors() -> None:
    """Participation factors decide: the synthetic airframe at 420 KIAS (two real short-period
    roots, one unstable, and a split phugoid) and a model whose slower pair is the short
    period (a pitch-dominated slow pair is still the short period, not the phugoid)."""
    from flightid.aircraft import HEAVY
    from flightid.flightsim.airframe import Airframe

    af = Airframe(HEAVY)
    lin = af.linearize(af.trim(20000.0, 420.0))
    lon = name_modes(None, "longitudinal", matrix=lin.longitudinal_matrices()[0])
    names = {m.name: m for m in lon}
    assert set(names) == {"real root (short period, stable)",
                          "real root (short period, unstable)",
                          "real root (phugoid, stable)", "real root (phugoid, unstable)"}
    assert names["real root (short period, unstable)"].roots[0].real > 1.0
    lat = name_modes(None, "lateral", matrix=lin.lateral_matrices()[0])
    assert [m.name for m in lat] == ["Dutch roll", "roll", "spiral"]
    # short period and phugoid by states, whichever is faster
    A = np.diag([-0.01, 0.0, 0.0, 0.0]).astype(float)
    A[1:3, 1:3] = [[-0.3, 1.0], [-0.2, -0.3]]      # w-q pair at 0.5 rad/s (short period)
    A[0, 3], A[3, 0] = -3.0, 3.0                   # u-theta pair at 3 rad/s
    got = {m.name: m.omega_radps for m in name_modes(None, "longitudinal", matrix=A)}
    assert np.isclose(got["short period"], np.sqrt(0.3**2 + 0.2), rtol=1e-6)
    assert got["phugoid"] > got["short period"]


def test_lateral_names() -> None:
    dr = -0.383 + 2.353j  # Table 3: zeta 0.1606, omega 2.384
    modes = name_modes([-2.192, -0.02441, dr, np.conj(dr)], "lateral")
    assert [m.name for m in modes] == ["Dutch roll", "roll", "spiral"]
    assert np.isclose(mode(modes, "Dutch roll").zeta, 0.1606, atol=1e-3)
    assert np.isclose(mode(modes, "roll").omega_radps, 2.192)
    assert mode(modes, "spiral").stable
    assert mode(modes, "spiral").to_dict()["oscillatory"] is False
