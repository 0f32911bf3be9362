"""Modal analysis: eigenvalues named as the paper's Table 3 names them.

For an eigenvalue ``lam`` (rad/s): ``omega = |lam|`` and ``zeta = -Re(lam)/|lam|`` (Table 3). A
real root gets ``zeta = +1`` (stable) or ``-1`` (unstable) and ``omega = |lam|`` (the inverse time
constant), so one formula serves both kinds.

Naming rules (4-state rigid-body axes; extra roots are called ``"other"``):

longitudinal (u, w, q, theta)
    two complex pairs: the faster is the short period, the slower the phugoid. One pair and two
    real roots: if the pair is slower than the largest real root it is the phugoid and the two
    real roots are a real-root short period (e.g. -0.15 and -0.59 rad/s at 200 KIAS, or -4.1 and
    an unstable +1.2 rad/s at 420 KIAS, Section VI); otherwise the pair is the short period and
    the real roots a real-root phugoid. Four real roots: the two fastest are the short period.
lateral (v, p, r, phi)
    one complex pair: Dutch roll; of the real roots the fastest is the roll mode and the slowest
    the spiral. Two pairs: the faster is the Dutch roll, the slower a coupled roll-spiral mode.
    Four real roots: fastest roll, slowest spiral, the middle two a real-root Dutch roll.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

Axis = Literal["longitudinal", "lateral"]


@dataclass(frozen=True)
class Mode:
    """One mode: ``name``, its root(s) (rad/s), ``zeta``, ``omega_radps``, ``stable``."""

    name: str
    roots: tuple[complex, ...]
    zeta: float
    omega_radps: float
    oscillatory: bool

    @property
    def stable(self) -> bool:
        return all(r.real < 0 for r in self.roots)

    @property
    def time_to_half_or_double_s(self) -> float:
        """ln 2 / |Re(lam)| (s): time to half amplitude (stable) or to double (unstable)."""
        re = max(abs(r.real) for r in self.roots)
        return float(np.log(2.0) / re) if re > 0 else float("inf")

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "roots": [[r.real, r.imag] for r in self.roots],
                "zeta": self.zeta, "omega_radps": self.omega_radps,
                "oscillatory": self.oscillatory, "stable": self.stable}


def damping_frequency(lam: complex) -> tuple[float, float]:
    """(zeta, omega_radps) of one root: omega = |lam|, zeta = -Re(lam)/|lam| (Table 3)."""
    om = abs(lam)
    return (float(-lam.real / om) if om > 0 else 1.0), float(om)


def _pairs_and_reals(eigenvalues: ArrayLike, tol: float = 1e-9
                     ) -> tuple[list[complex], list[complex]]:
    ev = np.asarray(eigenvalues, dtype=complex).ravel()
    pairs = sorted((complex(e) for e in ev if e.imag > tol * max(1.0, abs(e))), key=abs)
    reals = sorted((complex(e.real) for e in ev if abs(e.imag) <= tol * max(1.0, abs(e))),
                   key=abs)
    return pairs, reals


def _osc(name: str, lam: complex) -> Mode:
    z, w = damping_frequency(lam)
    return Mode(name, (lam, lam.conjugate()), z, w, True)


def _real(name: str, *lams: complex) -> list[Mode]:
    if len(lams) == 1:
        z, w = damping_frequency(lams[0])
        return [Mode(name, (lams[0],), z, w, False)]
    return [m for k, lam in enumerate(lams) for m in _real(f"{name} {k + 1}", lam)]


def name_modes(eigenvalues: ArrayLike, axis: Axis) -> tuple[Mode, ...]:
    """Name the roots of a longitudinal or lateral model (rules in the module docstring)."""
    pairs, reals = _pairs_and_reals(eigenvalues)
    modes: list[Mode] = []
    if axis == "longitudinal":
        if len(pairs) >= 2:
            modes += [_osc("short period", pairs[-1]), _osc("phugoid", pairs[-2])]
            pairs = pairs[:-2]
        elif len(pairs) == 1 and len(reals) >= 2:
            if abs(pairs[0]) < abs(reals[-1]):
                modes += [_osc("phugoid", pairs[0])] + _real("short period", *reals[-2:])
                reals = reals[:-2]
            else:
                modes += [_osc("short period", pairs[0])] + _real("phugoid", *reals[:2])
                reals = reals[2:]
            pairs = []
        elif not pairs and len(reals) >= 4:
            modes += _real("short period", *reals[-2:]) + _real("phugoid", *reals[:2])
            reals = reals[2:-2]
    elif axis == "lateral":
        if pairs:
            modes.append(_osc("Dutch roll", pairs[-1]))
            pairs = pairs[:-1]
            if pairs and not reals:
                modes.append(_osc("roll-spiral", pairs[-1]))
                pairs = pairs[:-1]
            elif len(reals) >= 2:
                modes += _real("roll", reals[-1]) + _real("spiral", reals[0])
                reals = reals[1:-1]
        elif len(reals) >= 4:
            modes += (_real("roll", reals[-1]) + _real("spiral", reals[0])
                      + _real("Dutch roll", *reals[1:3]))
            reals = reals[3:-1]
    else:
        raise ValueError(f"axis must be 'longitudinal' or 'lateral', got {axis!r}")
    return _finish(modes, pairs, reals)


def _finish(modes: list[Mode], pairs: list[complex], reals: list[complex]) -> tuple[Mode, ...]:
    modes += [_osc("other", p) for p in pairs] + [m for r in reals for m in _real("other", r)]
    return tuple(modes)


def mode(modes: tuple[Mode, ...], name: str) -> Mode:
    """The mode called ``name`` (KeyError if absent)."""
    for m in modes:
        if m.name == name:
            return m
    raise KeyError(name)
