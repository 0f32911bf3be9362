"""International Standard Atmosphere (ISA) to 50,000 ft, in engine units (ft, slug, lbf, s, K).

Troposphere (lapse rate 0.0065 K/m) up to 36,089.24 ft (11 km), isothermal layer (216.65 K)
above. All functions are vectorized over numpy arrays and accept complex altitudes and speeds so
that the airframe model can be differentiated by complex step (``flightsim/airframe.py``); the
layer is chosen on the real part only.

Airspeeds: the calibrated airspeed relation is the compressible (subsonic) one,
``qc = p0 ((1 + 0.2 (Vc/a0)^2)^3.5 - 1)``, ``M = sqrt(5 ((qc/p + 1)^(2/7) - 1))``; indicated
airspeed is taken equal to calibrated (KIAS ~= KCAS, no position or instrument error).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from flightid.conventions import G_FTPS2, KT_TO_FTPS

T0_K: float = 288.15
"""Sea-level temperature, K."""
P0_PSF: float = 2116.2166
"""Sea-level pressure, lbf/ft^2 (101,325 Pa)."""
R_FTLBF_SLUGK: float = 287.05287 * 3.28083989501312**2
"""Specific gas constant of air, ft*lbf/(slug*K) (287.053 J/(kg K))."""
GAMMA_AIR: float = 1.4
LAPSE_K_PER_FT: float = 0.0065 * 0.3048
"""Troposphere lapse rate, K/ft."""
H_TROPOPAUSE_FT: float = 11000.0 / 0.3048
T_TROPOPAUSE_K: float = T0_K - LAPSE_K_PER_FT * H_TROPOPAUSE_FT
RHO0_SLUGFT3: float = P0_PSF / (R_FTLBF_SLUGK * T0_K)
A0_FTPS: float = float(np.sqrt(GAMMA_AIR * R_FTLBF_SLUGK * T0_K))
_EXPONENT = G_FTPS2 / (LAPSE_K_PER_FT * R_FTLBF_SLUGK)
P_TROPOPAUSE_PSF: float = P0_PSF * (T_TROPOPAUSE_K / T0_K) ** _EXPONENT
H_MAX_FT: float = 50000.0


@dataclass(frozen=True)
class Atmosphere:
    """ISA state at an altitude: temperature (K), pressure (lbf/ft^2), density (slug/ft^3),
    speed of sound (ft/s). Arrays with the shape of the altitude given."""

    temperature_K: Any
    pressure_psf: Any
    density_slugft3: Any
    speed_of_sound_ftps: Any


def isa(alt_ft: Any) -> Atmosphere:
    """ISA at pressure altitude ``alt_ft`` (ft, -2,000 .. 50,000 ft; complex allowed)."""
    h = np.asarray(alt_ft)
    tropo = np.real(h) <= H_TROPOPAUSE_FT
    t_trop = T0_K - LAPSE_K_PER_FT * h
    p_trop = P0_PSF * (t_trop / T0_K) ** _EXPONENT
    if np.all(tropo):  # the common case: skip the stratosphere branch (same values)
        temperature, pressure = t_trop, p_trop
    else:
        temperature = np.where(tropo, t_trop, T_TROPOPAUSE_K + 0.0 * h)
        p_strat = P_TROPOPAUSE_PSF * np.exp(-G_FTPS2 * (h - H_TROPOPAUSE_FT)
                                            / (R_FTLBF_SLUGK * T_TROPOPAUSE_K))
        pressure = np.where(tropo, p_trop, p_strat)
    density = pressure / (R_FTLBF_SLUGK * temperature)
    sound = np.sqrt(GAMMA_AIR * R_FTLBF_SLUGK * temperature)
    return Atmosphere(temperature, pressure, density, sound)


def mach(vtas_ftps: Any, alt_ft: Any) -> Any:
    """Mach number of true airspeed ``vtas_ftps`` (ft/s) at ``alt_ft`` (ft)."""
    return np.asarray(vtas_ftps) / isa(alt_ft).speed_of_sound_ftps


def qbar_psf(vtas_ftps: Any, alt_ft: Any) -> Any:
    """Dynamic pressure 0.5 rho V^2, lbf/ft^2."""
    return 0.5 * isa(alt_ft).density_slugft3 * np.asarray(vtas_ftps) ** 2


def kias_to_vtas(kias: Any, alt_ft: Any) -> Any:
    """True airspeed (ft/s) of an indicated (= calibrated) airspeed ``kias`` (kt), subsonic."""
    vc = np.asarray(kias) * KT_TO_FTPS
    qc = P0_PSF * ((1.0 + 0.2 * (vc / A0_FTPS) ** 2) ** 3.5 - 1.0)
    atm = isa(alt_ft)
    m = np.sqrt(5.0 * ((qc / atm.pressure_psf + 1.0) ** (2.0 / 7.0) - 1.0))
    return m * atm.speed_of_sound_ftps


def vtas_to_kias(vtas_ftps: Any, alt_ft: Any) -> Any:
    """Indicated (= calibrated) airspeed (kt) of true airspeed ``vtas_ftps`` (ft/s), subsonic."""
    atm = isa(alt_ft)
    m = np.asarray(vtas_ftps) / atm.speed_of_sound_ftps
    qc = atm.pressure_psf * ((1.0 + 0.2 * m**2) ** 3.5 - 1.0)
    vc = A0_FTPS * np.sqrt(5.0 * ((qc / P0_PSF + 1.0) ** (2.0 / 7.0) - 1.0))
    return vc / KT_TO_FTPS
