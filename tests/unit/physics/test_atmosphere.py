"""ISA and airspeed conversions against standard-atmosphere values (physics/atmosphere.py)."""

from __future__ import annotations

import numpy as np
import pytest

from flightid.conventions import KT_TO_FTPS
from flightid.physics.atmosphere import H_TROPOPAUSE_FT, isa, kias_to_vtas, mach, qbar_psf, vtas_to_kias


def test_sea_level_values() -> None:
    atm = isa(0.0)
    print(f"sea level: T {atm.temperature_K} K, p {atm.pressure_psf} psf, "
          f"rho {atm.density_slugft3} slug/ft^3, a {atm.speed_of_sound_ftps} ft/s")
    assert atm.temperature_K == pytest.approx(288.15, abs=1e-9)
    assert atm.pressure_psf == pytest.approx(2116.22, abs=0.01)
    assert atm.density_slugft3 == pytest.approx(0.0023769, rel=2e-5)
    assert atm.speed_of_sound_ftps == pytest.approx(1116.45, abs=0.01)


def test_20000_ft_values() -> None:
    atm = isa(20000.0)
    print(f"20,000 ft: T {atm.temperature_K} K, p {atm.pressure_psf} psf, "
          f"rho {atm.density_slugft3}, a {atm.speed_of_sound_ftps}")
    # Pressure-altitude (geopotential) tables: 972.5 psf, 248.53 K, a = 1036.9 ft/s.
    assert atm.pressure_psf == pytest.approx(972.5, abs=0.1)
    assert atm.temperature_K == pytest.approx(248.526, abs=1e-3)
    assert atm.speed_of_sound_ftps == pytest.approx(1036.9, abs=0.1)
    # 0.0012673 is the geometric-altitude table value; geopotential 20,000 ft sits 19 ft higher,
    # hence 0.07 % less dense.
    assert atm.density_slugft3 == pytest.approx(0.0012673, rel=1e-3)


def test_isothermal_layer_and_continuity() -> None:
    below, above = isa(H_TROPOPAUSE_FT - 1e-6), isa(H_TROPOPAUSE_FT + 1e-6)
    assert above.temperature_K == pytest.approx(216.65, abs=1e-6)
    assert below.pressure_psf == pytest.approx(above.pressure_psf, rel=1e-9)
    top = isa(50000.0)
    assert top.temperature_K == pytest.approx(216.65)
    assert top.pressure_psf == pytest.approx(242.2, abs=0.2)


def test_vectorized_and_complex_altitude() -> None:
    h = np.array([[0.0, 10000.0], [30000.0, 45000.0]])
    atm = isa(h)
    assert atm.density_slugft3.shape == (2, 2)
    assert np.all(np.diff(isa(np.linspace(0, 50000, 51)).density_slugft3) < 0)
    # complex step through both layers equals central differences
    for h0 in (20000.0, 40000.0):
        cs = isa(h0 + 1e-20j).density_slugft3.imag / 1e-20
        fd = (isa(h0 + 0.01).density_slugft3 - isa(h0 - 0.01).density_slugft3) / 0.02
        assert cs == pytest.approx(fd, rel=1e-7)


def test_300_kcas_at_20000_ft_is_675_ftps() -> None:
    vtas = kias_to_vtas(300.0, 20000.0)
    print(f"300 KCAS at 20,000 ft: {vtas:.2f} ft/s TAS, Mach {mach(vtas, 20000.0):.4f}, "
          f"qbar {qbar_psf(vtas, 20000.0):.1f} psf (paper V0 = 675 ft/s)")
    assert vtas == pytest.approx(675.0, abs=1.0)
    assert mach(vtas, 20000.0) == pytest.approx(0.651, abs=0.002)


def test_sea_level_tas_equals_cas_and_round_trip() -> None:
    assert kias_to_vtas(250.0, 0.0) == pytest.approx(250.0 * KT_TO_FTPS, rel=1e-12)
    kias = np.linspace(120.0, 480.0, 13)
    for alt in (0.0, 10000.0, 20000.0, 30000.0, 40000.0):
        back = vtas_to_kias(kias_to_vtas(kias, alt), alt)
        np.testing.assert_allclose(back, kias, rtol=1e-12)
