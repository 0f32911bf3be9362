"""Point models and their baselining to one reference loading (``docs/method.md`` §11.1-11.2).

A :class:`StitchPointModel` is an identified (or exact) point model in the paper's form: Eq. 7
(longitudinal: per-mass derivatives, ``Xq``/``Zq`` aerodynamic parts only) and Eq. 8
(lateral: ``Y`` per mass, ``L``/``N`` primed, i.e. already multiplied by the inverse of the
Ixx/Izz/Ixz block). Units as in :mod:`flightid.conventions`: u, v, w ft/s; p, q, r rad/s;
surfaces deg; thrust lbf.

Baselining (:func:`baseline`) turns it into an :class:`AnchorModel`:

1. kinematic and gravity entries are dropped (U0, W0, g terms return in nonlinear form in the
   stitched equations of motion, 11.4) - they are never part of ``longitudinal``/``lateral``;
2. force/moment form at the identification loading: forces = m * (X, Y, Z), M = Iyy * M,
   ``[L; N] = [[Ixx, -Ixz], [-Ixz, Izz]] [L'; N']`` (11.1, step 3);
3. aero parts scaled to the reference altitude with ``rho_ref / rho_i`` (11.3, tables keyed on
   true airspeed; the thrust column is a geometric lbf-per-lbf term and is not scaled);
4. moment reference moved from the identification cg to the reference cg with the ``[d]x``
   formulas of 11.2 (mass and inertia changes leave force-form derivatives unchanged);
5. trim moved to the reference loading by a level-flight retrim of the anchor's own linear
   force model (:func:`linear_level_trim`), so every table entry belongs to one loading.

Axes: body x forward, z down; fuselage station grows aft and water line grows up, so the body
position of a point is ``(-FS/12, 0, -WL/12)`` ft.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flightid.aircraft import Loading
from flightid.conventions import DEG, G_FTPS2
from flightid.errors import FlightIdError
from flightid.results import PointModel as ResultPointModel

ROWS: tuple[str, ...] = ("X", "Y", "Z", "L", "M", "N")
STATES: tuple[str, ...] = ("u", "v", "w", "p", "q", "r")
CONTROLS: tuple[str, ...] = ("de", "df", "da", "dh", "dr", "dT")
SURFACES: tuple[str, ...] = CONTROLS[:5]
LON_DERIVATIVES: tuple[str, ...] = (
    "Xu", "Xw", "Xq", "Zu", "Zw", "Zq", "Mu", "Mw", "Mq",
    "Xde", "Xdf", "Xdt", "Zde", "Zdf", "Zdt", "Mde", "Mdf", "Mdt",
)
LAT_DERIVATIVES: tuple[str, ...] = (
    "Yv", "Yp", "Yr", "Lv", "Lp", "Lr", "Nv", "Np", "Nr",
    "Yda", "Ydh", "Ydr", "Lda", "Ldh", "Ldr", "Nda", "Ndh", "Ndr",
)
TRIM_KEYS: tuple[str, ...] = (
    "alpha_deg", "theta_deg", "de_deg", "df_deg", "da_deg", "dh_deg", "dr_deg", "thrust_lbf",
)
AXES: tuple[str, ...] = ("longitudinal", "lateral")
AXIS_CONTROLS: dict[str, tuple[str, ...]] = {"longitudinal": ("de", "df", "dT"),
                                             "lateral": ("da", "dh", "dr")}
_COL = {**{s: ("A", i) for i, s in enumerate(STATES)},
        **{c: ("B", i) for i, c in enumerate(CONTROLS)}, "dt": ("B", 5)}


def _split(name: str) -> tuple[int, str, int]:
    """'Mde' -> (row 4, 'B', col 0); the name's first letter is the row, the rest the column."""
    kind, col = _COL[name[1:]]
    return ROWS.index(name[0]), kind, col


@dataclass(frozen=True)
class StitchPointModel:
    """One point model (Eqs. 7 and 8) with its flight condition, loading and trim.

    ``trim`` holds :data:`TRIM_KEYS` (deg, lbf; missing lateral surfaces are 0). ``delays`` are
    input time delays in s (``tau_de`` ...). ``source`` is provenance (model id, reviewer,
    approved_at), passed through to exports. ``axes``: the axes (:data:`AXES`) this model
    carries; an axis that is not among them (rejected, not reviewed or not identified) has an
    empty derivative dict and is bridged from the other anchors of that axis by
    :func:`flightid.stitch.tables.build_tables`, never read as zeros.
    """

    test_point: str
    alt_ft: float
    kias: float
    vtas_ftps: float
    loading: Loading
    trim: Mapping[str, float]
    longitudinal: Mapping[str, float]
    lateral: Mapping[str, float]
    delays: Mapping[str, float] = field(default_factory=dict)
    source: Mapping[str, Any] = field(default_factory=dict)
    axes: tuple[str, ...] = AXES

    def axis_id(self, axis: str) -> str:
        """``"TP2/heavy/lateral"``: how a point model of one axis is named to people."""
        return f"{self.test_point}/{self.loading.name}/{axis}"

    @classmethod
    def from_linear_airframe(cls, lin: Any, test_point: str, trim: Any = None,
                             alt_ft: float | None = None, kias: float | None = None,
                             source: Mapping[str, Any] | None = None) -> StitchPointModel:
        """From :class:`flightid.flightsim.airframe.LinearAirframe` (its exact linearization).

        ``trim`` defaults to ``lin.trim``; ``alt_ft``/``kias`` default to the trim's fields.
        """
        trim = trim if trim is not None else lin.trim
        alt = float(alt_ft if alt_ft is not None else trim.alt_ft)
        kias_v = float(kias if kias is not None else trim.kias)
        t = {k: float(getattr(trim, k, 0.0) or 0.0) for k in TRIM_KEYS}
        return cls(test_point=test_point, alt_ft=alt, kias=kias_v,
                   vtas_ftps=float(trim.vtas_ftps), loading=trim.loading, trim=t,
                   longitudinal={k: float(lin.longitudinal.get(k, 0.0)) for k in LON_DERIVATIVES},
                   lateral={k: float(lin.lateral.get(k, 0.0)) for k in LAT_DERIVATIVES},
                   source=dict(source or {"model": "truth airframe linearization"}))


def point_models_from_results(results: Mapping[str, Any],
                              loadings: Mapping[str, Loading]) -> list[StitchPointModel]:
    """Point models from a pipeline results dict (``results["point_models"]``).

    Each entry: a :class:`flightid.results.PointModel`, or a dict ``{test_point, loading, axis: "longitudinal"|"lateral", parameters: {name:
    {value, ...}}, trim: {alt_ft, kias, vtas_ftps, alpha_deg, ...}}`` plus optional provenance
    (``model_id``, ``reviewer``, ``approved_at`` or a ``source`` dict). The two axes of one
    (test point, loading) are merged; an axis that is missing is left out of ``axes`` (its
    derivative dict empty, its input delays absent).
    Parameters ``tau_<control>`` (``tau_de`` ...) become input delays; sensor delays
    (``tau_alpha``, ``tau_beta``: the instrumentation, not the airframe) and other names outside
    Eqs. 7/8 (fixed gravity entries) are ignored.
    """
    entries = results.get("point_models") if isinstance(results, Mapping) else None
    if not isinstance(entries, list) or not entries:
        raise FlightIdError("stitch.no_point_models", "results hold no 'point_models' list",
                            field="point_models")
    groups: dict[tuple[str, str], dict[str, Any]] = {}
    for i, e in enumerate(entries):
        where = f"point_models[{i}]"
        try:
            if isinstance(e, ResultPointModel):
                tp, ld, axis = e.test_point, e.loading, e.axis
                params = {k: float(v.value) for k, v in e.parameters.items()}  # type: ignore[arg-type]
                raw_trim: Mapping[str, Any] = e.trim.to_json()
                src = e.source.to_json() if e.source is not None else {}
            else:
                tp, ld, axis = str(e["test_point"]), str(e["loading"]), str(e["axis"])
                params = {k: float(v["value"] if isinstance(v, Mapping) else v)
                          for k, v in e["parameters"].items()}
                raw_trim = e["trim"]
                src = dict(e.get("source") or {})
                src.update({k: e[k] for k in ("model_id", "reviewer", "approved_at") if k in e})
            trim = {k: float(v) for k, v in raw_trim.items()
                    if isinstance(v, (int, float))}
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise FlightIdError("stitch.bad_point_model", f"malformed entry: {exc!r}",
                                field=where) from None
        if ld not in loadings:
            raise FlightIdError("stitch.unknown_loading", f"loading {ld!r} not given",
                                field=f"{where}.loading")
        if axis not in ("longitudinal", "lateral"):
            raise FlightIdError("stitch.bad_axis", f"axis {axis!r}", field=f"{where}.axis")
        g = groups.setdefault((tp, ld), {"trim": {}, "longitudinal": {}, "lateral": {},
                                         "delays": {}, "source": {}})
        g["trim"].update(trim)
        names = LON_DERIVATIVES if axis == "longitudinal" else LAT_DERIVATIVES
        g[axis].update({k: v for k, v in params.items() if k in names})
        g["delays"].update({k: v for k, v in params.items()
                            if k.startswith("tau_") and k[4:] in CONTROLS})
        g["source"][axis] = src
    out = []
    for (tp, ld), g in groups.items():
        t = g["trim"]
        for k in ("alt_ft", "alpha_deg", "de_deg", "thrust_lbf"):
            if k not in t:
                raise FlightIdError("stitch.bad_trim", f"trim of {tp}/{ld} lacks {k!r}",
                                    field=f"{tp}.trim.{k}")
        if "vtas_ftps" not in t and "kias" not in t:
            raise FlightIdError("stitch.bad_trim", f"trim of {tp}/{ld} needs kias or vtas_ftps",
                                field=f"{tp}.trim")
        if "vtas_ftps" not in t:
            from flightid.physics.atmosphere import kias_to_vtas
            t["vtas_ftps"] = float(kias_to_vtas(t["kias"], t["alt_ft"]))
        trim = {k: float(t.get(k, t.get("alpha_deg", 0.0) if k == "theta_deg" else 0.0))
                for k in TRIM_KEYS}
        axes = tuple(a for a in AXES if a in g["source"])
        out.append(StitchPointModel(
            test_point=tp, alt_ft=t["alt_ft"], kias=float(t.get("kias", math.nan)),
            vtas_ftps=t["vtas_ftps"], loading=loadings[ld], trim=trim,
            longitudinal=({k: g["longitudinal"].get(k, 0.0) for k in LON_DERIVATIVES}
                          if "longitudinal" in axes else {}),
            lateral=({k: g["lateral"].get(k, 0.0) for k in LAT_DERIVATIVES}
                     if "lateral" in axes else {}),
            delays=g["delays"], source=g["source"], axes=axes))
    return out


# --- force/moment form ------------------------------------------------------------------------

def _lat_inertia(loading: Loading) -> NDArray[np.float64]:
    return np.array([[loading.ixx_slugft2, -loading.ixz_slugft2],
                     [-loading.ixz_slugft2, loading.izz_slugft2]])


def to_force_form(longitudinal: Mapping[str, float], lateral: Mapping[str, float],
                  loading: Loading) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Eq. 7/8 dicts -> force/moment-form ``A`` (6x6, rows X Y Z L M N, columns u v w p q r)
    and ``B`` (6x6, columns de df da dh dr dT) at ``loading`` (11.1 step 3).

    Units: lbf per ft/s, lbf per rad/s, lbf per deg, lbf per lbf; moments ft*lbf per the same.
    """
    A = np.zeros((6, 6))
    B = np.zeros((6, 6))
    for name, value in (*longitudinal.items(), *lateral.items()):
        if name in LON_DERIVATIVES or name in LAT_DERIVATIVES:
            row, kind, col = _split(name)
            (A if kind == "A" else B)[row, col] = float(value)
    for M in (A, B):
        M[:3] *= loading.mass_slug
        M[4] *= loading.iyy_slugft2
        M[[3, 5]] = _lat_inertia(loading) @ M[[3, 5]]
    return A, B


def from_force_form(A: NDArray[np.float64], B: NDArray[np.float64],
                    loading: Loading) -> tuple[dict[str, float], dict[str, float]]:
    """Inverse of :func:`to_force_form`: per-mass, primed Eq. 7/8 dicts at ``loading``."""
    A = np.array(A, dtype=float)
    B = np.array(B, dtype=float)
    for M in (A, B):
        M[:3] /= loading.mass_slug
        M[4] /= loading.iyy_slugft2
        M[[3, 5]] = np.linalg.solve(_lat_inertia(loading), M[[3, 5]])
    out = []
    for names in (LON_DERIVATIVES, LAT_DERIVATIVES):
        d = {}
        for name in names:
            row, kind, col = _split(name)
            d[name] = float((A if kind == "A" else B)[row, col])
        out.append(d)
    return out[0], out[1]


def cg_position_ft(loading: Loading) -> NDArray[np.float64]:
    """Body-axes position of the cg (ft) from fuselage station / water line (in)."""
    return np.array([-loading.xcg_in / 12.0, 0.0, -loading.zcg_in / 12.0])


def cross_matrix(d: NDArray[np.float64]) -> NDArray[np.float64]:
    """``[d]x`` such that ``[d]x F = d x F``."""
    return np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])


def transfer_matrix(d_ft: NDArray[np.float64]) -> NDArray[np.float64]:
    """6x6 map of a (force, moment) vector to a new moment point: ``M_new = M_old + d x F``,
    ``d`` = vector from the new point to the old one (11.2)."""
    T = np.eye(6)
    T[3:, :3] = cross_matrix(np.asarray(d_ft, dtype=float))
    return T


def move_moment_reference(A: NDArray[np.float64], B: NDArray[np.float64],
                          d_ft: NDArray[np.float64]) -> tuple[NDArray[np.float64],
                                                               NDArray[np.float64]]:
    """Force-form derivatives about a new point, ``d`` from the new point to the old (11.2).

    ``D_w' = D_w - D_v [d]x``, ``M_v' = M_v + [d]x D_v``, ``M_w' = M_w - M_v [d]x + [d]x D_w'``,
    ``M_d' = M_d + [d]x D_d`` (velocity at the old point is ``v_new + w x d``).
    """
    dx = cross_matrix(np.asarray(d_ft, dtype=float))
    Dv, Dw, Mv, Mw = A[:3, :3], A[:3, 3:], A[3:, :3], A[3:, 3:]
    Dw2 = Dw - Dv @ dx
    A2 = np.block([[Dv, Dw2], [Mv + dx @ Dv, Mw - Mv @ dx + dx @ Dw2]])
    B2 = np.vstack([B[:3], B[3:] + dx @ B[:3]])
    return A2, B2


# --- anchors ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class AnchorModel:
    """A baselined anchor: force-form derivatives about the reference cg at the reference
    altitude, and its level-flight trim at the reference loading (11.1-11.2).

    ``A``, ``B`` as in :func:`to_force_form`; ``trim`` holds :data:`TRIM_KEYS`; ``vtas_ftps`` is
    the table key (true airspeed).
    """

    test_point: str
    vtas_ftps: float
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    trim: Mapping[str, float]
    loading: Loading
    delays: Mapping[str, float] = field(default_factory=dict)
    source: Mapping[str, Any] = field(default_factory=dict)

    def trim_force(self) -> NDArray[np.float64]:
        """Aero + thrust (force, moment) that balances gravity at the trim (wings level)."""
        th = self.trim["theta_deg"] * DEG
        w = self.loading.mass_slug * G_FTPS2
        return np.array([w * math.sin(th), 0.0, -w * math.cos(th), 0.0, 0.0, 0.0])

    def derivatives(self) -> tuple[dict[str, float], dict[str, float]]:
        """Eq. 7/8 dicts of this anchor at its (reference) loading."""
        return from_force_form(self.A, self.B, self.loading)


def linear_level_trim(A: NDArray[np.float64], B: NDArray[np.float64], trim: Mapping[str, float],
                      vtas0_ftps: float, F0: NDArray[np.float64], vtas_ftps: float,
                      mass_slug: float, sigma: float = 1.0) -> dict[str, float]:
    """Level (gamma = 0, wings level, beta = 0) equilibrium of a linear force model.

    The model: aero + thrust = ``sigma (F0a + A dx + B_s dds) + B_T T`` with ``F0a = F0 - B_T T0``
    (force, moment about the mass's cg), expanded about ``trim`` at ``vtas0_ftps``. Solves for
    (alpha, de, T) at ``vtas_ftps`` with theta = alpha; df, da, dh, dr stay at their trim values.
    Used for the LSS repurposing (Fig. 19), for moving a trim to another loading (11.2) and for
    trim shots flown at another loading. Newton on the 3 equations X, Z, M (gravity exact).
    """
    t = {k: float(trim.get(k, 0.0)) for k in TRIM_KEYS}
    a0 = t["alpha_deg"] * DEG
    x0 = np.array([vtas0_ftps * math.cos(a0), 0.0, vtas0_ftps * math.sin(a0), 0.0, 0.0, 0.0])
    d0 = np.array([t["de_deg"], t["df_deg"], t["da_deg"], t["dh_deg"], t["dr_deg"],
                   t["thrust_lbf"]])
    F0a = np.asarray(F0, dtype=float) - B[:, 5] * d0[5]
    w = mass_slug * G_FTPS2

    def residual(z: NDArray[np.float64]) -> NDArray[np.float64]:
        al, de, T = z
        x = np.array([vtas_ftps * math.cos(al), 0.0, vtas_ftps * math.sin(al), 0.0, 0.0, 0.0])
        d = d0.copy()
        d[0], d[5] = de, T
        F = sigma * (F0a + A @ (x - x0) + B[:, :5] @ (d - d0)[:5]) + B[:, 5] * T
        return np.array([F[0] - w * math.sin(al), F[2] + w * math.cos(al), F[4]])

    z = np.array([a0, d0[0], d0[5]])
    scale = np.array([1e-4, 1e-3, 1.0])
    for _ in range(30):
        r = residual(z)
        J = np.empty((3, 3))
        for j in range(3):
            dz = np.zeros(3)
            dz[j] = scale[j]
            J[:, j] = (residual(z + dz) - residual(z - dz)) / (2 * scale[j])
        try:
            step = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:
            raise FlightIdError("stitch.trim_singular",
                                "linear trim is singular (Zw/Zde/Mw/Mde/thrust derivatives?)",
                                field="derivatives") from None
        z = z + step
        if np.all(np.abs(step) < np.array([1e-13, 1e-11, 1e-8])):
            break
    if np.max(np.abs(residual(z)) / np.array([w, w, w * 10.0])) > 1e-9:
        raise FlightIdError("stitch.trim_failed", f"linear trim did not converge at "
                            f"{vtas_ftps:.1f} ft/s", field="trim")
    out = dict(t)
    out.update(alpha_deg=float(z[0] / DEG), theta_deg=float(z[0] / DEG), de_deg=float(z[1]),
               thrust_lbf=float(z[2]))
    return out


def _density(alt_ft: float) -> float:
    from flightid.physics.atmosphere import isa
    return float(isa(alt_ft).density_slugft3)


def baseline(pm: StitchPointModel, reference: Loading, ref_alt_ft: float) -> AnchorModel:
    """Baseline a point model to the ``reference`` loading and altitude (11.1-11.2, 11.3).

    Force form at the identification loading, aero scaled by ``rho_ref/rho_i`` at the same true
    airspeed, moments moved to the reference cg, trim re-solved for the reference loading.
    The axes stay apart (the cg lies in the plane of symmetry, so the moment transfer maps
    longitudinal entries onto longitudinal ones only). The trim needs the longitudinal
    derivatives (X, Z, M equations): a model without that axis keeps its measured trim,
    unchanged, and gives lateral table entries only.
    """
    A, B = to_force_form(pm.longitudinal, pm.lateral, pm.loading)
    ratio = _density(ref_alt_ft) / _density(pm.alt_ft) if pm.alt_ft != ref_alt_ft else 1.0
    th = pm.trim["theta_deg"] * DEG
    w_i = pm.loading.mass_slug * G_FTPS2
    F0 = np.array([w_i * math.sin(th), 0.0, -w_i * math.cos(th), 0.0, 0.0, 0.0])
    thrust = B[:, 5].copy()
    F0a = (F0 - thrust * pm.trim["thrust_lbf"]) * ratio
    A, B = A * ratio, B * ratio
    B[:, 5] = thrust
    F0 = F0a + thrust * pm.trim["thrust_lbf"]
    d = cg_position_ft(pm.loading) - cg_position_ft(reference)
    A, B = move_moment_reference(A, B, d)
    F0 = transfer_matrix(d) @ F0
    trim = (linear_level_trim(A, B, pm.trim, pm.vtas_ftps, F0, pm.vtas_ftps, reference.mass_slug)
            if "longitudinal" in pm.axes else dict(pm.trim))
    return AnchorModel(test_point=pm.test_point, vtas_ftps=pm.vtas_ftps, A=A, B=B, trim=trim,
                       loading=reference, delays=dict(pm.delays),
                       source={"identified_loading": pm.loading.name, "alt_ft": pm.alt_ft,
                               "kias": pm.kias, **dict(pm.source)})


def rescale_to_loading(anchor: AnchorModel, loading: Loading) -> tuple[dict[str, float],
                                                                       dict[str, float]]:
    """Eq. 7/8 dicts of a baselined anchor moved to another loading (cg and inertia, 11.2)."""
    d = cg_position_ft(anchor.loading) - cg_position_ft(loading)
    A, B = move_moment_reference(anchor.A, anchor.B, d)
    return from_force_form(A, B, loading)


@dataclass(frozen=True)
class InertiaRatio:
    """Eq. 12: ``Lda_light / Lda_heavy ~ Ixx_heavy / Ixx_light`` and the known ratio."""

    derivative_ratio: float
    inertia_ratio: float

    @property
    def error(self) -> float:
        return self.derivative_ratio / self.inertia_ratio - 1.0


def inertia_ratio_estimate(Lda_light: float, Lda_heavy: float, light: Loading | None = None,
                           heavy: Loading | None = None) -> InertiaRatio:
    """Eq. 12 first estimate of the roll-inertia ratio from Lda at two loadings of one point."""
    if Lda_heavy == 0.0:
        raise FlightIdError("stitch.bad_derivative", "Lda_heavy is zero", field="Lda")
    known = heavy.ixx_slugft2 / light.ixx_slugft2 if light and heavy else math.nan
    return InertiaRatio(derivative_ratio=Lda_light / Lda_heavy, inertia_ratio=known)


__all__ = [
    "AXES", "AXIS_CONTROLS", "AnchorModel", "CONTROLS", "InertiaRatio",
    "LAT_DERIVATIVES", "LON_DERIVATIVES",
    "StitchPointModel", "ROWS", "STATES", "SURFACES", "TRIM_KEYS", "baseline", "cg_position_ft",
    "cross_matrix", "from_force_form", "inertia_ratio_estimate", "linear_level_trim",
    "move_moment_reference", "point_models_from_results", "rescale_to_loading",
    "to_force_form", "transfer_matrix",
]
