"""Modal analysis: eigenvalues named as the paper's Table 3 names them, from their eigenvectors.

For an eigenvalue ``lam`` (rad/s): ``omega = |lam|`` and ``zeta = -Re(lam)/|lam|`` (Table 3). A
real root gets ``zeta = +1`` (stable) or ``-1`` (unstable) and ``omega = |lam|`` (the inverse time
constant), so one formula serves both kinds; ``oscillatory`` tells them apart.

Naming (:func:`name_modes` with the system ``matrix``): each root belongs to the family whose
states dominate its participation factors ``|l_ik r_ki|`` (left and right eigenvectors; they are
dimensionless, so the units of the states do not matter):

longitudinal (u, w, q, theta)
    short period: w and q; phugoid: u and theta. A complex pair is called "short period" or
    "phugoid"; two pairs of one family go to the better-scoring one and the other family. A real
    root is a real root: "real root (short period)" or "real root (phugoid)", with ", stable" /
    ", unstable" or ", fast" / ", slow" added when two real roots share a family (e.g. -4.1 and
    an unstable +1.2 rad/s at 420 KIAS, Section VI; -0.15 and -0.59 rad/s at 200 KIAS).
lateral (v, p, r, phi)
    Dutch roll: v and r; roll: p; spiral: phi. A complex pair is the "Dutch roll" or, when roll
    and spiral dominate, the coupled "roll-spiral"; real roots of the roll and spiral families
    are "roll" and "spiral" (real modes by definition), real roots of the Dutch-roll family
    "real root (Dutch roll)" as above.

Reduced structures (fewer states) name what their states allow; roots beyond one per family are
"other". Without the matrix (eigenvalues only) the families follow from the magnitudes: the
faster longitudinal pair or real roots are short period, the slower phugoid; the lateral pair
the Dutch roll, the fastest real root roll, the slowest spiral (a fallback: give the matrix).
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


def _real(name: str, lam: complex) -> Mode:
    z, w = damping_frequency(lam)
    return Mode(name, (complex(lam.real),), z, w, False)


_FAMILIES: dict[str, dict[str, tuple[str, ...]]] = {
    "longitudinal": {"short period": ("w", "q"), "phugoid": ("u", "theta")},
    "lateral": {"Dutch roll": ("v", "r"), "roll": ("p",), "spiral": ("phi",)},
}
_STATES = {"longitudinal": ("u", "w", "q", "theta"), "lateral": ("v", "p", "r", "phi")}


def participation(matrix: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(eigenvalues, participation factors (n_states, n_roots)): ``|l_ik r_ki|`` normalized
    to sum 1 per root (left eigenvectors from the inverse of the right ones)."""
    A = np.asarray(matrix, dtype=float)
    lam, V = np.linalg.eig(A)
    L = np.linalg.pinv(V)
    P = np.abs(V * L.T)
    return lam, P / np.maximum(P.sum(axis=0, keepdims=True), 1e-300)


def name_modes(eigenvalues: ArrayLike | None, axis: Axis, *, matrix: ArrayLike | None = None,
               states: tuple[str, ...] | None = None) -> tuple[Mode, ...]:
    """Name the roots of a longitudinal or lateral model (rules in the module docstring).

    ``matrix``: the system matrix ``M^-1 F`` whose eigenvectors decide the names (its
    eigenvalues replace ``eigenvalues``); ``states``: its state names (default the four of
    Eq. 7 or Eq. 8, then any extra rows are other states)."""
    if axis not in _FAMILIES:
        raise ValueError(f"axis must be 'longitudinal' or 'lateral', got {axis!r}")
    if matrix is None:
        if eigenvalues is None:
            raise ValueError("name_modes needs eigenvalues or a matrix")
        return _name_by_magnitude(eigenvalues, axis)
    lam, P = participation(matrix)
    states = tuple(states or _STATES[axis])
    fams = _FAMILIES[axis]
    score = {f: sum((P[states.index(s)] for s in ss if s in states), np.zeros(lam.size))
             for f, ss in fams.items()}
    keep = [k for k in range(lam.size) if lam[k].imag >= -1e-9 * max(1.0, abs(lam[k]))]
    family = {k: max(fams, key=lambda f: score[f][k]) for k in keep}
    pairs = [k for k in keep if abs(lam[k].imag) > 1e-9 * max(1.0, abs(lam[k]))]
    if axis == "longitudinal" and len(pairs) == 2:
        sp = max(pairs, key=lambda k: score["short period"][k])
        for k in pairs:
            family[k] = "short period" if k == sp else "phugoid"
    modes: list[Mode] = []
    used: set[str] = set()
    for k in sorted(pairs, key=lambda k: -abs(lam[k])):
        f = family[k]
        name = f if axis == "longitudinal" or f == "Dutch roll" else "roll-spiral"
        if name in used:
            name = "other"
        used.add(name)
        modes.append(_osc(name, complex(lam[k])))
    reals = [k for k in keep if k not in pairs]
    for f in fams:
        ks = sorted((complex(lam[k].real) for k in reals if family[k] == f), key=abs)
        if not ks:
            continue
        if axis == "lateral" and f != "Dutch roll":
            main = ks[-1] if f == "roll" else ks[0]
            modes += [_real(f if x is main else "other", x) for x in ks]
        elif len(ks) == 1:
            modes.append(_real(f"real root ({f})", ks[0]))
        else:
            modes += _two_reals(f, ks[-1], ks[-2]) + [_real("other", x) for x in ks[:-2]]
    return tuple(modes)


def _name_by_magnitude(eigenvalues: ArrayLike, axis: Axis) -> tuple[Mode, ...]:
    pairs, reals = _pairs_and_reals(eigenvalues)
    modes: list[Mode] = []
    if axis == "longitudinal":
        if len(pairs) >= 2:
            modes += [_osc("short period", pairs[-1]), _osc("phugoid", pairs[-2])]
            pairs = pairs[:-2]
        elif len(pairs) == 1 and len(reals) >= 2:
            sp = abs(pairs[0]) >= abs(reals[-1])
            modes.append(_osc("short period" if sp else "phugoid", pairs[0]))
            two = reals[:2] if sp else reals[-2:]
            modes += _two_reals("phugoid" if sp else "short period", *two)
            reals = reals[2:] if sp else reals[:-2]
            pairs = []
        elif not pairs and len(reals) >= 4:
            modes += (_two_reals("short period", *reals[-2:])
                      + _two_reals("phugoid", *reals[:2]))
            reals = reals[2:-2]
    else:
        if pairs:
            modes.append(_osc("Dutch roll", pairs[-1]))
            pairs = pairs[:-1]
            if pairs and not reals:
                modes.append(_osc("roll-spiral", pairs[-1]))
                pairs = pairs[:-1]
            elif len(reals) >= 2:
                modes += [_real("roll", reals[-1]), _real("spiral", reals[0])]
                reals = reals[1:-1]
        elif len(reals) >= 4:
            modes += ([_real("roll", reals[-1]), _real("spiral", reals[0])]
                      + _two_reals("Dutch roll", *reals[1:3]))
            reals = reals[3:-1]
    modes += [_osc("other", p) for p in pairs] + [_real("other", r) for r in reals]
    return tuple(modes)


def _two_reals(family: str, a: complex, b: complex) -> list[Mode]:
    """Two real roots of one family, told apart by stability or speed, never by order."""
    if (a.real < 0) != (b.real < 0):
        tags = ["stable" if x.real < 0 else "unstable" for x in (a, b)]
    else:
        tags = ["fast" if abs(a) >= abs(b) else "slow", "slow" if abs(a) >= abs(b) else "fast"]
    return [_real(f"real root ({family}, {t})", x) for t, x in zip(tags, (a, b))]


def mode(modes: tuple[Mode, ...], name: str) -> Mode:
    """The mode called ``name`` (KeyError if absent)."""
    for m in modes:
        if m.name == name:
            return m
    raise KeyError(name)
