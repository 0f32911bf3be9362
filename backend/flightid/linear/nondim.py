"""Nondimensional derivatives from the dimensional ones of Eqs. 7 and 8 (Section VI, Fig. 31).

With dynamic pressure ``qbar`` (lbf/ft^2), wing area S, chord c, span b (ft), mass m (slug),
inertias (slug ft^2), reference speed U0 (ft/s, alpha = w/U0 and beta = v/U0 to first order)::

    Mw  = qbar S c  Cm_alpha / (Iyy U0)        Mu = qbar S c  Cm_u / (Iyy U0)
    Mq  = qbar S c^2 Cm_q / (2 Iyy U0)          M_d = qbar S c  Cm_d / Iyy   (per rad of d)
    Zw  = qbar S Cz_alpha / (m U0)             Zu = qbar S Cz_u / (m U0)
    Zq  = qbar S c Cz_q / (2 m U0)              Z_d = qbar S Cz_d / m
    Xw, Xu, Xq, X_d   as Z with Cx
    Yv  = qbar S Cy_beta / (m U0)              Yp, Yr = qbar S b Cy_p,r / (2 m U0)
    Lv  = qbar S b Cl_beta / (Ixx U0)          Lp, Lr = qbar S b^2 Cl_p,r / (2 Ixx U0)
    Nv  = qbar S b Cn_beta / (Izz U0)          Np, Nr = qbar S b^2 Cn_p,r / (2 Izz U0)
    L_d = qbar S b Cl_d / Ixx,  N_d = qbar S b Cn_d / Izz,  Y_d = qbar S Cy_d / m

Control coefficients are per rad (the dimensional ones per deg, hence a factor 57.3); rates are
normalized by c/(2 U0) and b/(2 U0). ``Cz_u``, ``Cx_u`` and ``Cm_u`` are the total derivatives
with respect to u/U0 as they appear in Zu, Xu, Mu, i.e. the textbook ``Cz_u + 2 Cz0``. The
lateral L and N of Eq. 8 are primed (inertia-coupled); they are unprimed first with
``L = L' - (Ixz/Ixx) N'``, ``N = N' - (Ixz/Izz) L'``. Thrust derivatives are not converted.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from flightid.aircraft import Geometry, Loading
from flightid.conventions import DEG


@dataclass(frozen=True)
class FlightCondition:
    """Dynamic pressure (lbf/ft^2) and reference speed U0 (ft/s) with loading and geometry."""

    qbar_psf: float
    U0_ftps: float
    loading: Loading
    geometry: Geometry


_AXES = {"X": ("Cx", "mass", 1), "Z": ("Cz", "mass", 1), "M": ("Cm", "iyy", 1),
         "Y": ("Cy", "mass", 0), "L": ("Cl", "ixx", 0), "N": ("Cn", "izz", 0)}
"""axis letter -> (coefficient prefix, inertia, longitudinal?)"""
_STATES = {"u": ("u", 1, 1), "w": ("alpha", 1, 1), "q": ("q", 2, 1),
           "v": ("beta", 1, 0), "p": ("p", 2, 0), "r": ("r", 2, 0)}
"""state -> (coefficient suffix, 2 for a rate normalized by length/(2 U0), longitudinal?)"""


def _factor(name: str, fc: FlightCondition) -> tuple[str, float] | None:
    """(coefficient name, factor) with derivative = factor * coefficient; None if not known."""
    if len(name) < 2 or name[0] not in _AXES:
        return None
    prefix, inertia, lon = _AXES[name[0]]
    g, ld = fc.geometry, fc.loading
    mass = {"mass": ld.mass_slug, "iyy": ld.iyy_slugft2, "ixx": ld.ixx_slugft2,
            "izz": ld.izz_slugft2}[inertia]
    length = g.chord_ft if lon else g.span_ft
    qs = fc.qbar_psf * g.wing_area_ft2 * (1.0 if prefix in ("Cx", "Cz", "Cy") else length) / mass
    var = name[1:]
    if var in _STATES:
        suffix, rate, var_lon = _STATES[var]
        if var_lon != lon:
            return None
        return f"{prefix}_{suffix}", qs / fc.U0_ftps * (length / 2.0 if rate == 2 else 1.0)
    if var.startswith("d") and var != "dt":
        return f"{prefix}_{var}", qs * DEG
    return None


def _unprime(d: Mapping[str, float], L: Loading, sign: float) -> dict[str, float]:
    """Primed <-> unprimed L and N (sign -1 unprimes, +1 primes, first order exact inverse)."""
    out = dict(d)
    a, b = L.ixz_slugft2 / L.ixx_slugft2, L.ixz_slugft2 / L.izz_slugft2
    for k in d:
        if k.startswith("L") and "N" + k[1:] in d:
            lp, np_ = d[k], d["N" + k[1:]]
            if sign < 0:
                out[k], out["N" + k[1:]] = lp - a * np_, np_ - b * lp
            else:
                det = 1.0 - a * b
                out[k], out["N" + k[1:]] = (lp + a * np_) / det, (np_ + b * lp) / det
    return out


def nondimensional(derivatives: Mapping[str, float], condition: FlightCondition
                   ) -> dict[str, float]:
    """Nondimensional coefficients (per rad) of every Eq. 7/8 derivative it knows."""
    d = _unprime(derivatives, condition.loading, -1.0)
    out = {}
    for k, v in d.items():
        f = _factor(k, condition)
        if f is not None:
            out[f[0]] = v / f[1]
    return out


def dimensional(coefficients: Mapping[str, float], condition: FlightCondition
                ) -> dict[str, float]:
    """The inverse of :func:`nondimensional`: Eq. 7/8 derivatives (L, N primed)."""
    names = [a + s for a in "XZMYLN" for s in "uwqvpr"]
    names += [a + c.split("_", 1)[1] for c in coefficients for a in "XZMYLN"
              if c.split("_", 1)[1].startswith("d")]
    out = {}
    for k in dict.fromkeys(names):
        f = _factor(k, condition)
        if f is not None and f[0] in coefficients:
            out[k] = coefficients[f[0]] * f[1]
    return _unprime(out, condition.loading, +1.0)
