"""Trends of the stitched model over the envelope (paper Section VI, Figs. 26-33).

Everything comes from the stitched model's own trim and linearization
(:meth:`StitchedModel.trim`, :meth:`StitchedModel.linearize`, frozen schedule) put into the
state-space forms of Eqs. 7 and 8 (:func:`state_space`), so the same code serves the truth
airframe's linearizations in the tests. Results are frozen dataclasses with ``to_dict()`` giving
plain lists ready for JSON.

Frequency-response outputs and units: u, w, v (ft/s), q, p, r (deg/s), theta, phi, alpha, beta
(deg), az, ay (ft/s^2, specific force at the cg) per deg of surface (or per lbf of thrust).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flightid.aircraft import F16_GEOMETRY, Geometry, Loading, loading_for_weight
from flightid.conventions import DEG
from flightid.errors import FlightIdError
from flightid.linear.modes import name_modes
from flightid.linear.statespace import StateSpaceModel
from flightid.physics.atmosphere import isa
from flightid.stitch.baseline import TRIM_KEYS
from flightid.stitch.model import StitchedModel
from flightid.stitch.tables import TABLE_NAMES, unit_of

LON_INPUTS: tuple[str, ...] = ("de", "df", "dT")
LAT_INPUTS: tuple[str, ...] = ("da", "dh", "dr")
LON_OUTPUTS: tuple[str, ...] = ("u", "w", "q", "theta", "alpha", "az")
LAT_OUTPUTS: tuple[str, ...] = ("v", "p", "r", "phi", "beta", "ay")
DEFAULT_PAIRS: tuple[tuple[str, str], ...] = (("q", "de"), ("w", "df"), ("p", "da"),
                                              ("r", "dr"), ("p", "dh"), ("r", "da"))
"""The responses of the paper's Fig. 21 (output, input)."""


def state_space(derivatives: Mapping[str, float], axis: str,
                delays: Mapping[str, float] | None = None) -> StateSpaceModel:
    """Eq. 7 (``axis="longitudinal"``) or Eq. 8 (``"lateral"``) as a :class:`StateSpaceModel`
    from a derivative dict in the :class:`flightid.flightsim.airframe.LinearAirframe` form
    (with U0, W0, Theta0, g and, lateral, Vtot). Outputs :data:`LON_OUTPUTS` /
    :data:`LAT_OUTPUTS` in deg, deg/s, ft/s, ft/s^2; ``delays`` {input: s}."""
    d = derivatives
    U0, W0, th, g = d["U0"], d["W0"], d["Theta0"], d["g"]
    ct, st = np.cos(th), np.sin(th)
    r2d = 1.0 / DEG
    if axis == "longitudinal":
        F = np.array([[d["Xu"], d["Xw"], d["Xq"] - W0, -g * ct],
                      [d["Zu"], d["Zw"], d["Zq"] + U0, -g * st],
                      [d["Mu"], d["Mw"], d["Mq"], 0.0],
                      [0.0, 0.0, 1.0, 0.0]])
        G = np.array([[d["Xde"], d["Xdf"], d["Xdt"]], [d["Zde"], d["Zdf"], d["Zdt"]],
                      [d["Mde"], d["Mdf"], d["Mdt"]], [0.0, 0.0, 0.0]])
        H0 = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, r2d, 0], [0, 0, 0, r2d],
                       [0, r2d / U0, 0, 0], [0, 0, -U0, g * st]])
        H1 = np.zeros((6, 4))
        H1[5, 1] = 1.0  # az = wdot - U0 q + g sin(Theta0) theta
        states, inputs, outputs = ("u", "w", "q", "theta"), LON_INPUTS, LON_OUTPUTS
    elif axis == "lateral":
        F = np.array([[d["Yv"], d["Yp"] + W0, d["Yr"] - U0, g * ct],
                      [d["Lv"], d["Lp"], d["Lr"], 0.0],
                      [d["Nv"], d["Np"], d["Nr"], 0.0],
                      [0.0, 1.0, np.tan(th), 0.0]])
        G = np.array([[d["Yda"], d["Ydh"], d["Ydr"]], [d["Lda"], d["Ldh"], d["Ldr"]],
                      [d["Nda"], d["Ndh"], d["Ndr"]], [0.0, 0.0, 0.0]])
        H0 = np.array([[1.0, 0, 0, 0], [0, r2d, 0, 0], [0, 0, r2d, 0], [0, 0, 0, r2d],
                       [r2d / d["Vtot"], 0, 0, 0], [0, -W0, U0, -g * ct]])
        H1 = np.zeros((6, 4))
        H1[5, 0] = 1.0  # ay = vdot - W0 p + U0 r - g cos(Theta0) phi
        states, inputs, outputs = ("v", "p", "r", "phi"), LAT_INPUTS, LAT_OUTPUTS
    else:
        raise FlightIdError("stitch.bad_axis", f"axis {axis!r} (longitudinal or lateral)",
                            field="axis")
    tau = [float((delays or {}).get(i, 0.0)) for i in inputs]
    return StateSpaceModel(M=np.eye(4), F=F, G=G, H0=H0, H1=H1, states=states, inputs=inputs,
                           outputs=outputs, input_delay_s=np.array(tau))


def axis_of(output: str, input: str) -> str:
    if input in LON_INPUTS and output in LON_OUTPUTS:
        return "longitudinal"
    if input in LAT_INPUTS and output in LAT_OUTPUTS:
        return "lateral"
    raise FlightIdError("stitch.bad_pair", f"no response {output}/{input} in Eqs. 7/8",
                        field="pairs")


def bode(lon: Mapping[str, float], lat: Mapping[str, float], pairs: Sequence[tuple[str, str]],
         freq_radps: ArrayLike, delays: Mapping[str, float] | None = None
         ) -> dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """{"q/de": (magnitude dB, phase deg unwrapped)} of Eq. 7/8 dicts at ``freq_radps``."""
    w = np.asarray(freq_radps, dtype=float)
    models = {"longitudinal": state_space(lon, "longitudinal", delays),
              "lateral": state_space(lat, "lateral", delays)}
    out = {}
    for o, i in pairs:
        H = models[axis_of(o, i)].frequency_response(w, o, i)
        out[f"{o}/{i}"] = (20.0 * np.log10(np.abs(H)), np.unwrap(np.angle(H)) / DEG)
    return out


@dataclass(frozen=True, eq=False)
class FrequencyTrend:
    """Responses at several conditions: ``labels`` (e.g. "300 KIAS"), ``freq_radps``,
    ``magnitude_db``/``phase_deg`` {"q/de": (n_conditions, n_freq)}."""

    labels: tuple[str, ...]
    freq_radps: NDArray[np.float64]
    magnitude_db: dict[str, NDArray[np.float64]]
    phase_deg: dict[str, NDArray[np.float64]]

    def to_dict(self) -> dict[str, Any]:
        return {"labels": list(self.labels), "freq_radps": self.freq_radps.tolist(),
                "magnitude_db": {k: v.tolist() for k, v in self.magnitude_db.items()},
                "phase_deg": {k: v.tolist() for k, v in self.phase_deg.items()}}


def _trend(lins: Sequence[Any], labels: Sequence[str], pairs: Sequence[tuple[str, str]],
           freq_radps: ArrayLike) -> FrequencyTrend:
    w = np.asarray(freq_radps, dtype=float)
    curves = [bode(lin.longitudinal, lin.lateral, pairs, w, lin.delays) for lin in lins]
    keys = [f"{o}/{i}" for o, i in pairs]
    return FrequencyTrend(tuple(labels), w,
                          {k: np.array([c[k][0] for c in curves]) for k in keys},
                          {k: np.array([c[k][1] for c in curves]) for k in keys})


def default_frequencies(n: int = 100) -> NDArray[np.float64]:
    """Log-spaced 0.1-100 rad/s (the band of the paper's figures)."""
    return np.logspace(-1.0, 2.0, n)


def frequency_responses_over_airspeed(model: StitchedModel, kias: Sequence[float],
                                      alt_ft: float | None = None, loading: Loading | None = None,
                                      pairs: Sequence[tuple[str, str]] = (("q", "de"),
                                                                          ("p", "da"),
                                                                          ("r", "dr")),
                                      freq_radps: ArrayLike | None = None) -> FrequencyTrend:
    """Figs. 26-28: responses of the stitched linearization at each indicated airspeed."""
    lins = [model.linearize(model.trim(kias=k, alt_ft=alt_ft, loading=loading)) for k in kias]
    return _trend(lins, [f"{k:g} KIAS" for k in kias], pairs,
                  default_frequencies() if freq_radps is None else freq_radps)


def frequency_responses_over_loading(model: StitchedModel, weights_lb: Sequence[float],
                                     kias: float = 300.0, alt_ft: float | None = None,
                                     pairs: Sequence[tuple[str, str]] = (("q", "de"),
                                                                         ("w", "df")),
                                     freq_radps: ArrayLike | None = None,
                                     light: Loading | None = None,
                                     heavy: Loading | None = None) -> FrequencyTrend:
    """Figs. 32-33: responses at one condition for loadings on the fuel line (e.g. 22,500-
    28,400 lb, :func:`flightid.aircraft.loading_for_weight`)."""
    kw = {k: v for k, v in (("light", light), ("heavy", heavy)) if v is not None}
    lins = [model.linearize(model.trim(kias=kias, alt_ft=alt_ft,
                                       loading=loading_for_weight(w, **kw)))
            for w in weights_lb]
    return _trend(lins, [f"{w:.0f} lb" for w in weights_lb], pairs,
                  default_frequencies() if freq_radps is None else freq_radps)


@dataclass(frozen=True, eq=False)
class EigenTrend:
    """Figs. 29-30: eigenvalues (rad/s) of Eq. 7 and Eq. 8 at each airspeed, with the modes
    named by :func:`flightid.linear.modes.name_modes` (``modes``: one list of dicts per speed)."""

    kias: NDArray[np.float64]
    longitudinal: NDArray[np.complex128]
    lateral: NDArray[np.complex128]
    modes: tuple[tuple[dict[str, Any], ...], ...]

    def to_dict(self) -> dict[str, Any]:
        def c(a: NDArray[np.complex128]) -> list[list[list[float]]]:
            return [[[float(z.real), float(z.imag)] for z in row] for row in a]
        return {"kias": self.kias.tolist(), "longitudinal": c(self.longitudinal),
                "lateral": c(self.lateral), "modes": [list(m) for m in self.modes]}


def eigenvalues_over_airspeed(model: StitchedModel, kias: Sequence[float],
                              alt_ft: float | None = None,
                              loading: Loading | None = None) -> EigenTrend:
    """Eigenvalues of the stitched model's Eq. 7/8 linearizations over airspeed."""
    lon, lat, modes = [], [], []
    for k in kias:
        lin = model.linearize(model.trim(kias=k, alt_ft=alt_ft, loading=loading))
        f1 = state_space(lin.longitudinal, "longitudinal").F
        f2 = state_space(lin.lateral, "lateral").F
        lon.append(np.sort_complex(np.linalg.eigvals(f1)))
        lat.append(np.sort_complex(np.linalg.eigvals(f2)))
        modes.append(tuple(m.to_dict() for m in (*name_modes(None, "longitudinal", matrix=f1),
                                                 *name_modes(None, "lateral", matrix=f2))))
    return EigenTrend(np.asarray(kias, dtype=float), np.array(lon), np.array(lat), tuple(modes))


@dataclass(frozen=True, eq=False)
class NondimensionalTrend:
    """Fig. 31: nondimensional pitching-moment derivatives over Mach (per rad and per unit u/V).

    ``Cm_alpha = Iyy Mw V / (qbar S c)``, ``Cm_u = Iyy Mu V / (qbar S c)`` (Mw, Mu per ft/s:
    dalpha = dw/V and the speed perturbation normalized by V; Cm0 = 0 in trim, so no 2 Cm0 term);
    also ``Cm_q = Iyy Mq 2V / (qbar S c^2)`` and ``Cm_de`` per rad.
    """

    kias: NDArray[np.float64]
    mach: NDArray[np.float64]
    Cm_alpha: NDArray[np.float64]
    Cm_u: NDArray[np.float64]
    Cm_q: NDArray[np.float64]
    Cm_de: NDArray[np.float64]

    def to_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k).tolist()
                for k in ("kias", "mach", "Cm_alpha", "Cm_u", "Cm_q", "Cm_de")}


def nondimensional_over_mach(model: StitchedModel, kias: Sequence[float],
                             alt_ft: float | None = None, loading: Loading | None = None,
                             geometry: Geometry = F16_GEOMETRY) -> NondimensionalTrend:
    """Nondimensional Cm derivatives of the stitched linearization (formulas in the class)."""
    rows = []
    for k in kias:
        tr = model.trim(kias=k, alt_ft=alt_ft, loading=loading)
        lon = model.linearize(tr).longitudinal
        atm = isa(tr.alt_ft)
        V = tr.vtas_ftps
        qsc = 0.5 * float(atm.density_slugft3) * V * V * geometry.wing_area_ft2 * geometry.chord_ft
        iyy = tr.loading.iyy_slugft2
        rows.append((V / float(atm.speed_of_sound_ftps), iyy * lon["Mw"] * V / qsc,
                     iyy * lon["Mu"] * V / qsc, iyy * lon["Mq"] * 2.0 * V / (qsc * geometry.chord_ft),
                     iyy * lon["Mde"] / DEG / qsc))
    a = np.array(rows)
    return NondimensionalTrend(np.asarray(kias, dtype=float), a[:, 0], a[:, 1], a[:, 2],
                               a[:, 3], a[:, 4])


def derivative_tables(model: StitchedModel, names: Sequence[str] | None = None
                      ) -> dict[str, Any]:
    """Figs. 22-24 data: the tables as plain lists (anchor airspeeds, derivative columns in
    force/moment form, trim columns on the trim grid)."""
    t = model.tables
    cols = list(names) if names is not None else list(TABLE_NAMES)
    return {"anchor_vtas_ftps": t.anchor_vtas_ftps.tolist(),
            "derivatives": {n: t.column(n).tolist() for n in cols},
            "units": {n: unit_of(n) for n in (*cols, *TRIM_KEYS)},
            "trim_vtas_ftps": t.trim_vtas_ftps.tolist(),
            "trim": {k: t.column(k).tolist() for k in TRIM_KEYS}}
