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


def test_real_short_period_roots() -> None:
    ph = -0.01 + 0.11j
    low = name_modes([-0.15, -0.59, ph, np.conj(ph)], "longitudinal")  # 200 KIAS, Section VI
    assert [m.name for m in low] == ["phugoid", "short period 1", "short period 2"]
    high = name_modes([-4.1, 1.2, ph, np.conj(ph)], "longitudinal")  # 420 KIAS
    sp = [m for m in high if m.name.startswith("short period")]
    assert {m.roots[0].real for m in sp} == {-4.1, 1.2}
    unstable = [m for m in sp if not m.stable][0]
    assert unstable.zeta == -1.0 and np.isclose(unstable.omega_radps, 1.2)
    assert np.isclose(unstable.time_to_half_or_double_s, np.log(2) / 1.2)
    four = name_modes([-3.0, -1.0, -0.02, -0.05], "longitudinal")
    assert [m.name for m in four][:2] == ["short period 1", "short period 2"]


def test_lateral_names() -> None:
    dr = -0.383 + 2.353j  # Table 3: zeta 0.1606, omega 2.384
    modes = name_modes([-2.192, -0.02441, dr, np.conj(dr)], "lateral")
    assert [m.name for m in modes] == ["Dutch roll", "roll", "spiral"]
    assert np.isclose(mode(modes, "Dutch roll").zeta, 0.1606, atol=1e-3)
    assert np.isclose(mode(modes, "roll").omega_radps, 2.192)
    assert mode(modes, "spiral").stable
    assert mode(modes, "spiral").to_dict()["oscillatory"] is False
