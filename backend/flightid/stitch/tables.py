"""Stitched-model tables over true airspeed (``docs/method.md`` §11.3; paper Figs. 19, 22-24).

Derivative table
    every force/moment-form entry (rows X Y Z L M N; columns u v w p q r de df da dh dr dT, named
    ``"M_w"``, ``"L_da"``, ``"X_dT"``...; lbf or ft*lbf per ft/s, rad/s, deg, lbf) and the input
    delays ``tau_de``.. (s) of the baselined anchors (:func:`flightid.stitch.baseline.baseline`),
    keyed on the anchors' true airspeed at the reference altitude. Interpolation is LINEAR between
    anchors (docs/method.md §11.3 default): it reproduces every anchor exactly, never overshoots between
    sparse anchors (PCHIP would add slope information the five point models do not carry), and
    makes the per-step look-up one index and one multiply-add. Outside the anchor range the end
    values are HELD. Optional smoothing (``smooth_order``) replaces each entry by a least-squares
    polynomial over the anchor airspeeds (the paper smoothed Figs. 22-23); off by default, so
    that the identified point models are reproduced exactly. Each axis's cells come from that
    axis's accepted anchors only: where an axis has no anchor at a breakpoint (its point model
    rejected or not reviewed) its cells follow the same rule, linear between the neighbouring
    anchors of the axis or held beyond them, and the provenance says so per cell
    (:func:`build_tables`); a cell is never filled with zeros.

Trim table
    alpha0, theta0, de0, df0, da0, dh0, dr0 (deg) and thrust T0 (lbf) at the reference loading and
    altitude, level flight. Data: each anchor's repurposed LSS grid (Fig. 19: the baselined point
    model's linear equilibrium at constant altitude and gamma = 0, at -20, -10, 0, +10, +20 kt,
    solving alpha, de and thrust with the point model's Xu, Zu, Mu) merged with trim shots.
    Each trim value is fitted by least squares with a piecewise-cubic polynomial (Fig. 24: a
    cubic regression spline, C2-continuous, interior knots midway between neighbouring anchors).
    Why piecewise and cubic: the stitched model's slow speed response takes its speed derivatives
    from the trim-table gradients (docs/method.md §10, 11.5), so the fit must keep each anchor's local
    LSS gradients. Global polynomials of order 3-6 over 200-440 KIAS (tested against the truth
    airframe) leave 0.05-0.4 deg on alpha and miss the local gradients by 40-70 % in Xu and Mu
    terms; the cubic pieces keep alpha and de within 0.03 deg of the truth trims and the
    quasi-static Xu, Zu within 7 % of the point models (Mu, which is tiny, within 20 %). One
    piece per anchor interval also keeps scatter of trim shots from being followed.
    The fit passes exactly through each anchor's own (baselined) trim with the gradients its
    Xu, Zu, Mu imply (equality constraints, :func:`fit_trim`; knots also at the anchors). The fits are evaluated on a grid of ``trim_step_kt`` (2 kt) over the
    data range plus the anchor airspeeds; linear between grid points, end values held outside.
    theta0 = alpha0: every trim point is first moved to level flight (gamma = 0) at the
    reference loading and altitude with the derivatives at its airspeed.

Altitude is not a table axis: aero derivatives and the aero part of the trim force scale with
``sigma = rho(h)/rho_ref`` at a fixed true airspeed (docs/method.md §11.3); the thrust column is not
scaled (lbf input). Trim at another altitude or loading: numerical retrim of the stitched model.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline

from flightid.aircraft import Loading
from flightid.conventions import DEG, G_FTPS2, KT_TO_FTPS
from flightid.errors import FlightIdError
from flightid.interpolation import interp_rows
from flightid.jsonutil import jsonable
from flightid.stitch.baseline import (
    AXES,
    AXIS_CONTROLS,
    CONTROLS,
    ROWS,
    STATES,
    TRIM_KEYS,
    AnchorModel,
    StitchPointModel,
    _density,
    baseline,
    cg_position_ft,
    linear_level_trim,
    transfer_matrix,
)

COLUMNS: tuple[str, ...] = STATES + CONTROLS
DERIVATIVE_NAMES: tuple[str, ...] = tuple(f"{r}_{c}" for r in ROWS for c in COLUMNS)
DELAY_NAMES: tuple[str, ...] = tuple(f"tau_{c}" for c in CONTROLS)
TABLE_NAMES: tuple[str, ...] = DERIVATIVE_NAMES + DELAY_NAMES
_COL_UNIT = {"u": "ft/s", "v": "ft/s", "w": "ft/s", "p": "rad/s", "q": "rad/s", "r": "rad/s",
             "de": "deg", "df": "deg", "da": "deg", "dh": "deg", "dr": "deg", "dT": "lbf"}


def unit_of(name: str) -> str:
    """Unit of a table column: ``"M_w"`` -> ``"ft*lbf/(ft/s)"``, ``"alpha_deg"`` -> ``"deg"``."""
    if name.startswith("tau_"):
        return "s"
    if name in TRIM_KEYS or name == "vtas_ftps":
        return {"thrust_lbf": "lbf", "vtas_ftps": "ft/s"}.get(name, "deg")
    row, col = name.split("_", 1)
    return f"{'lbf' if row in 'XYZ' else 'ft*lbf'}/({_COL_UNIT[col]})"


TRIM_VARIABLES: tuple[str, ...] = ("inverse_square", "airspeed")
"""Abscissa of the trim fits: ``x = (v_scale / V)^2`` (default) or ``x = V`` (ft/s)."""


def trim_abscissa(vtas_ftps: Any, variable: str, v_scale_ftps: float) -> NDArray[np.float64]:
    """The fit abscissa of :data:`TRIM_VARIABLES` at true airspeeds (ft/s)."""
    v = np.asarray(vtas_ftps, dtype=float)
    if variable == "inverse_square":
        return (v_scale_ftps / v) ** 2
    if variable == "airspeed":
        return v
    raise FlightIdError("stitch.bad_trim_variable", f"trim fit variable {variable!r} (one of "
                        f"{', '.join(TRIM_VARIABLES)})", field="trim_variable")


@dataclass(frozen=True)
class TrimFit:
    """Least-squares piecewise polynomial (B-spline of ``degree``) of one trim value (Fig. 24)
    over ``x`` = :func:`trim_abscissa` of the true airspeed (``variable``, ``v_scale_ftps``).
    ``knots`` (in x, full knot vector) and ``coefficients`` define it; ``rms_residual`` in the
    value's unit over the ``n_points`` data points."""

    name: str
    degree: int
    knots: tuple[float, ...]
    coefficients: tuple[float, ...]
    rms_residual: float
    n_points: int
    variable: str = "airspeed"
    v_scale_ftps: float = 1.0

    def __call__(self, vtas_ftps: Any) -> NDArray[np.float64]:
        spline = BSpline(np.array(self.knots), np.array(self.coefficients), self.degree)
        x = trim_abscissa(vtas_ftps, self.variable, self.v_scale_ftps)
        return spline(np.clip(x, self.knots[0], self.knots[-1]))

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "degree": self.degree, "variable": self.variable,
                "v_scale_ftps": self.v_scale_ftps, "knots": list(self.knots),
                "coefficients": list(self.coefficients), "rms_residual": self.rms_residual,
                "n_points": self.n_points}


def _basis(knots: NDArray[np.float64], k: int, v: NDArray[np.float64],
           nu: int = 0) -> NDArray[np.float64]:
    """B-spline basis (or its ``nu``-th derivative) at ``v``: (len(v), n_coefficients)."""
    n = knots.size - k - 1
    if v.size == 0:
        return np.zeros((0, n))
    if nu == 0:
        return BSpline.design_matrix(v, knots, k).toarray()
    return np.column_stack([BSpline(knots, np.eye(n)[i], k).derivative(nu)(v)
                            for i in range(n)])


def fit_trim(points: Sequence[Mapping[str, float]], anchor_vtas_ftps: ArrayLike,
             degree: int = 3, through: Sequence[Mapping[str, float]] = (),
             slopes: Sequence[Mapping[str, float]] = (),
             variable: str = "inverse_square") -> dict[str, TrimFit]:
    """Fit every trim value of ``points`` (dicts with ``vtas_ftps`` and :data:`TRIM_KEYS`) by a
    least-squares spline of ``degree``; interior knots midway between the anchors (and at the
    anchors when ``slopes`` are given).

    ``through``: points the fit passes through exactly; ``slopes``: exact gradients (per ft/s)
    at ``vtas_ftps``. Both are equality constraints, solved in their null space. Why: each
    anchor's derivatives are a linearization about its own trim, and its Xu, Zu, Mu imply the
    local trim gradients (the LSS relation, docs/method.md §10). A fit residual at an anchor would
    move the stitched trim (U0, W0, Theta0, hence the phugoid) away from the point model's; a
    gradient error would make the quasi-static speed derivatives (trim-table path, 11.5)
    disagree with the point model's, so the result would depend on the filter constant.

    ``variable``: the abscissa (:func:`trim_abscissa`). Why ``(V_s/V)^2`` by default: in level
    flight at one altitude the lift needed is W/qbar, so alpha and de are nearly linear in 1/V^2
    and thrust nearly quadratic; cubic pieces in V cannot follow that curvature over wide gaps
    between anchors (quick campaign, anchors 200 and 300 KIAS with the value and gradient
    constraints: 0.36 deg alpha error at 250 KIAS in V, see the README's stitch section).
    """
    allp = [*points, *through]
    v_all = np.array([float(p["vtas_ftps"]) for p in allp])
    v_scale = float(np.mean(np.asarray(anchor_vtas_ftps, dtype=float)))

    def to_x(vv: ArrayLike) -> NDArray[np.float64]:
        return trim_abscissa(vv, variable, v_scale)

    v = to_x(v_all)
    vs = np.sort(v)
    n_speeds = np.unique(np.round(vs, 6)).size
    if n_speeds < 2:
        raise FlightIdError("stitch.trim_data", "trim data need at least two airspeeds",
                            field="trim_shots")
    k = int(min(degree, n_speeds - 1))
    va_v = np.sort(np.asarray(anchor_vtas_ftps, dtype=float))
    va = np.sort(to_x(va_v))
    inner = np.sort(to_x(0.5 * (va_v[1:] + va_v[:-1])))
    if slopes:
        inner = np.union1d(inner, va)
    inner = inner[(inner > vs[0] + 1e-6) & (inner < vs[-1] - 1e-6)]
    knots = np.r_[[vs[0]] * (k + 1), inner, [vs[-1]] * (k + 1)]
    n_fit = len(points)
    vd, vc = v[:n_fit], v[n_fit:]
    vg_v = np.array([float(p["vtas_ftps"]) for p in slopes])
    vg = to_x(vg_v)
    # chain rule: dy/dx = (dy/dV) / (dx/dV)
    h = 1e-3 * vg_v
    dxdv = (to_x(vg_v + h) - to_x(vg_v - h)) / (2.0 * h) if vg_v.size else vg_v
    Bd = _basis(knots, k, vd)
    C = np.vstack([_basis(knots, k, vc), _basis(knots, k, vg, 1)])
    if C.shape[0]:
        _, sv, Vt = np.linalg.svd(C)
        rank = int(np.sum(sv > sv[0] * 1e-10))
        if rank < C.shape[0]:
            raise FlightIdError("stitch.trim_data", "trim constraints (anchor trims and "
                                "gradients) are inconsistent", field="point_models")
        N = Vt[rank:].T  # c = c_p + N z satisfies C c = d for any z
    else:
        N = np.eye(Bd.shape[1])
    if N.shape[1] and np.linalg.matrix_rank(Bd @ N) < N.shape[1]:
        raise FlightIdError("stitch.trim_data", "cannot fit the trim data: each anchor interval "
                            "needs trim data (too few airspeeds between anchors)",
                            field="trim_shots")
    out = {}
    for name in TRIM_KEYS:
        y = np.array([float(p.get(name, 0.0)) for p in allp])
        d = np.r_[y[n_fit:], np.array([float(p.get(name, 0.0)) for p in slopes]) / dxdv]
        cp = np.linalg.lstsq(C, d, rcond=None)[0] if C.shape[0] else np.zeros(Bd.shape[1])
        z = (np.linalg.lstsq(Bd @ N, y[:n_fit] - Bd @ cp, rcond=None)[0] if N.shape[1]
             else np.zeros(0))
        c = cp + N @ z
        spline = BSpline(knots, c, k)
        res = y - spline(v)
        out[name] = TrimFit(name, k, tuple(map(float, knots)), tuple(map(float, c)),
                            float(np.sqrt(np.mean(res**2))), int(v.size), variable, v_scale)
    return out


def anchor_trim_gradient(anchor: AnchorModel, dv_kt: float = 0.5) -> dict[str, float]:
    """d(trim value)/dV (per ft/s) at the anchor from its linear level-trim (central difference
    of :func:`repurpose_lss` at +-``dv_kt``): the LSS gradients the point model implies."""
    lo, hi = repurpose_lss(anchor, (-dv_kt, dv_kt))
    dv = hi["vtas_ftps"] - lo["vtas_ftps"]
    return {"vtas_ftps": anchor.vtas_ftps, **{k: (hi[k] - lo[k]) / dv for k in TRIM_KEYS}}


def repurpose_lss(anchor: AnchorModel,
                  offsets_kt: Sequence[float] = (-20.0, -10.0, 0.0, 10.0, 20.0)
                  ) -> list[dict[str, float]]:
    """Constant-altitude (gamma = 0) trim grid around a baselined anchor (Fig. 19).

    The anchor's linear force model, including Xu, Zu, Mu, solved for (alpha, de, thrust) at
    ``V0 + offset`` with df, da, dh, dr held (:func:`linear_level_trim`).
    """
    F0 = anchor.trim_force()
    out = []
    for dv in offsets_kt:
        v = anchor.vtas_ftps + float(dv) * KT_TO_FTPS
        t = linear_level_trim(anchor.A, anchor.B, anchor.trim, anchor.vtas_ftps, F0, v,
                              anchor.loading.mass_slug)
        out.append({"vtas_ftps": v, **t})
    return out


@dataclass(frozen=True, eq=False)
class StitchTables:
    """The stitched model's data: derivative table at the anchors, trim table on a fine grid.

    ``derivatives`` (n_anchors x :data:`TABLE_NAMES`) at ``anchor_vtas_ftps``; ``trim``
    (n_grid x :data:`TRIM_KEYS`) at ``trim_vtas_ftps``; both at ``reference`` loading and
    ``ref_alt_ft``. ``provenance`` lists the anchors (test point, identified loading, source) and
    the trim fits.
    """

    reference: Loading
    ref_alt_ft: float
    anchor_names: tuple[str, ...]
    anchor_vtas_ftps: NDArray[np.float64]
    derivatives: NDArray[np.float64]
    trim_vtas_ftps: NDArray[np.float64]
    trim: NDArray[np.float64]
    provenance: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        na, nt = self.anchor_vtas_ftps.size, self.trim_vtas_ftps.size
        ok = (self.derivatives.shape == (na, len(TABLE_NAMES)) and na >= 1
              and self.trim.shape == (nt, len(TRIM_KEYS)) and nt >= 2
              and len(self.anchor_names) == na
              and np.all(np.diff(self.anchor_vtas_ftps) > 0)
              and np.all(np.diff(self.trim_vtas_ftps) > 0)
              and np.all(np.isfinite(self.derivatives)) and np.all(np.isfinite(self.trim)))
        if not ok:
            raise FlightIdError("stitch.bad_tables", "stitched tables are inconsistent (shapes, "
                                "increasing airspeeds, finite values)", field="tables")

    def derivatives_at(self, vtas_ftps: Any) -> NDArray[np.float64]:
        """Table rows (n, :data:`TABLE_NAMES`) at airspeeds (ft/s), linear, ends held."""
        return interp_rows(vtas_ftps, self.anchor_vtas_ftps, self.derivatives)

    def matrices_at(self, vtas_ftps: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Force-form ``A`` (6x6) and ``B`` (6x6) at one airspeed (ft/s)."""
        row = self.derivatives_at(vtas_ftps)[0, :len(DERIVATIVE_NAMES)].reshape(6, 12)
        return row[:, :6].copy(), row[:, 6:].copy()

    def trim_at(self, vtas_ftps: Any) -> NDArray[np.float64]:
        """Trim rows (n, :data:`TRIM_KEYS`) at airspeeds (ft/s), linear, ends held."""
        return interp_rows(vtas_ftps, self.trim_vtas_ftps, self.trim)

    def column(self, name: str) -> NDArray[np.float64]:
        """One derivative-table column (Figs. 22-23) or trim-table column (Fig. 24)."""
        if name in TABLE_NAMES:
            return self.derivatives[:, TABLE_NAMES.index(name)].copy()
        if name in TRIM_KEYS:
            return self.trim[:, TRIM_KEYS.index(name)].copy()
        raise FlightIdError("stitch.unknown_column", f"no table column {name!r}", field=name)


def anchor_row(anchor: AnchorModel) -> NDArray[np.float64]:
    """One derivative-table row (:data:`TABLE_NAMES`) of a baselined anchor."""
    delays = [float(anchor.delays.get(n, 0.0)) for n in DELAY_NAMES]
    return np.concatenate([np.hstack([anchor.A, anchor.B]).ravel(), delays])


def _trim_shot_at_reference(shot: Mapping[str, Any], tables_vtas: NDArray[np.float64],
                            rows: NDArray[np.float64], reference: Loading, ref_alt_ft: float,
                            index: int) -> dict[str, float]:
    where = f"trim_shots[{index}]"
    try:
        t = {k: float(shot.get(k, shot.get("alpha_deg") if k == "theta_deg" else 0.0))
             for k in TRIM_KEYS}
        alt = float(shot.get("alt_ft", ref_alt_ft))
        if "vtas_ftps" in shot:
            v = float(shot["vtas_ftps"])
        else:
            from flightid.physics.atmosphere import kias_to_vtas
            v = float(kias_to_vtas(float(shot["kias"]), alt))
    except (KeyError, TypeError, ValueError) as exc:
        raise FlightIdError("stitch.bad_trim_shot", f"malformed trim shot: {exc!r}",
                            field=where) from None
    if abs(alt - ref_alt_ft) > 1000.0:
        raise FlightIdError("stitch.bad_trim_shot", f"trim shot at {alt:.0f} ft, not within "
                            f"1,000 ft of the reference altitude {ref_alt_ft:.0f} ft", field=where)
    loading = shot.get("loading")
    loading = loading if isinstance(loading, Loading) else reference
    gamma_deg = t["theta_deg"] - t["alpha_deg"]
    if loading != reference or abs(gamma_deg) > 1e-9 or alt != ref_alt_ft:
        # Move the shot to level flight at the reference loading and altitude with the stitched
        # derivatives at its airspeed (Fig. 19): the measured balance F0 holds at the shot's
        # attitude, cg and density; the aero part is brought to the reference density
        # (equivalent weight m g / sigma, docs/method.md §11.3), thrust (lbf) is not scaled.
        row = interp_rows(v, tables_vtas, rows)[0, :len(DERIVATIVE_NAMES)].reshape(6, 12)
        th = t["theta_deg"] * DEG
        w = loading.mass_slug * G_FTPS2
        F0 = np.array([w * math.sin(th), 0.0, -w * math.cos(th), 0.0, 0.0, 0.0])
        if shot.get("specific_force_ftps2") is not None:
            # a point that is not steady (an LSS window): the accelerometers measure the
            # aero + thrust force per mass directly, whatever the speed and path are doing
            F0[:3] = loading.mass_slug * np.asarray(shot["specific_force_ftps2"], dtype=float)
        # derivatives are about the reference cg; the shot's balance holds about its own cg
        F0 = transfer_matrix(cg_position_ft(loading) - cg_position_ft(reference)) @ F0
        sigma = _density(alt) / _density(ref_alt_ft)
        thrust = row[:, 11] * t["thrust_lbf"]
        F0 = (F0 - thrust) / sigma + thrust
        t = linear_level_trim(row[:, :6], row[:, 6:], t, v, F0, v, reference.mass_slug)
    return {"vtas_ftps": v, **t}


def column_axis(name: str) -> str | None:
    """The axis (:data:`AXES`) a table column belongs to: ``"L_p"`` -> ``"lateral"``,
    ``"tau_de"`` -> ``"longitudinal"``; None for the cross-coupling entries Eqs. 7/8 do not
    have (longitudinal force on a lateral state and so on: zero in every anchor)."""
    if name.startswith("tau_"):
        return next(a for a in AXES if name[4:] in AXIS_CONTROLS[a])
    row, col = name.split("_", 1)
    for axis, rows, states in (("longitudinal", "XZM", ("u", "w", "q")),
                               ("lateral", "YLN", ("v", "p", "r"))):
        if row in rows and col in (*states, *AXIS_CONTROLS[axis]):
            return axis
    return None


AXIS_COLUMNS: dict[str, tuple[str, ...]] = {a: tuple(n for n in TABLE_NAMES if column_axis(n) == a)
                                            for a in AXES}
"""The derivative-table columns each axis's point models fill."""
CELL_STATUSES: tuple[str, ...] = ("anchor", "interpolated", "extrapolated-held")
"""How a derivative-table cell got its value (``provenance["cells"]``)."""


def refused(message: str) -> FlightIdError:
    """The error of a stitched model that cannot be built correctly from the models given."""
    return FlightIdError("stitch_refused", message, field="point_models")


def coverage_refusal(accepted: Sequence[str], expected: Sequence[str] = ()) -> str | None:
    """Why no stitched table can be built, or None: an axis without any accepted point model.

    ``accepted``: ids ``"TP/loading/axis"`` of the point models to stitch; ``expected``: the
    campaign's points ``"TP/loading"`` (those with no accepted axis at all are named too).
    """
    points = dict.fromkeys([*expected, *(a.rsplit("/", 1)[0] for a in accepted)])
    have = set(accepted)
    reasons = []
    for axis in AXES:
        if not any(a.endswith("/" + axis) for a in have):
            missing = ", ".join(f"{pt}/{axis}" for pt in points) or "none given"
            reasons.append(f"no accepted {axis} point model (not accepted: {missing})")
    if not reasons:
        return None
    return ("cannot stitch: " + "; ".join(reasons) + ". A table is built only from accepted "
            "anchors of its axis: accept at least one point model of each axis")


def _condition_key(pm: StitchPointModel) -> tuple[float, float]:
    # one condition: the same nominal indicated airspeed (1 kt) and altitude (500 ft); the
    # measured true airspeeds of two loadings at one test point differ by a few ft/s
    return ((round(pm.alt_ft / 500.0), round(pm.kias)) if math.isfinite(pm.kias)
            else (math.nan, round(pm.vtas_ftps / KT_TO_FTPS)))


def _cell(axis: str, i: int, v: NDArray[np.float64], have: list[int],
          pieces: list[dict[str, StitchPointModel]], names: Sequence[str]) -> dict[str, Any]:
    """Provenance of one breakpoint's cells of one axis (:data:`CELL_STATUSES`)."""
    if i in have:
        pm = pieces[i][axis]
        return {"status": "anchor", "point_model": pm.axis_id(axis),
                "model_id": (pm.source.get(axis) or {}).get("model_id")}
    lower = [j for j in have if v[j] < v[i]]
    upper = [j for j in have if v[j] > v[i]]
    if lower and upper:
        return {"status": "interpolated", "between": [names[lower[-1]], names[upper[0]]]}
    return {"status": "extrapolated-held", "held_from": names[(lower or upper)[-1 if lower else 0]]}


def build_tables(point_models: Sequence[StitchPointModel], reference: Loading,
                 ref_alt_ft: float | None = None,
                 trim_shots: Sequence[Mapping[str, Any]] = (),
                 lss_offsets_kt: Sequence[float] = (-20.0, -10.0, 0.0, 10.0, 20.0),
                 trim_degree: int = 3, trim_step_kt: float = 2.0,
                 smooth_order: int | None = None,
                 trim_variable: str = "inverse_square",
                 trim_gradients: bool = True,
                 expected_points: Sequence[str] = ()) -> StitchTables:
    """Baseline the point models and build the derivative and trim tables (module docstring).

    ``point_models`` at one or more loadings; where two share a condition (nominal KIAS within
    1 kt and altitude within 500 ft, whatever their test-point names) the one identified at the
    loading closest in weight to ``reference`` is the anchor of each axis it carries (the others
    stay available for the scaling checks). ``trim_shots``: plain dicts (``kias`` or
    ``vtas_ftps``, ``alt_ft``, :data:`TRIM_KEYS`, optional ``loading``: :class:`Loading`)
    measured at constant altitude.

    Missing axes (:attr:`StitchPointModel.axes`: rejected or unreviewed models are not given): each
    condition with any anchor is a breakpoint; the cells of an axis without an anchor there
    (:data:`AXIS_COLUMNS`) are interpolated linearly in airspeed between that axis's nearest
    anchors, or held from the end anchor outside them - the table's own rule, so the result is
    the table that axis's anchors alone define. The trim fit uses the longitudinal anchors only
    (the trim equations are X, Z, M). ``provenance["cells"]`` states per breakpoint and axis
    ``anchor`` (which point model), ``interpolated`` (between which) or ``extrapolated-held``.
    Raises FlightIdError ``stitch_refused`` naming the point models when an axis has no anchor
    (``expected_points``: the campaign's ``"TP/loading"`` points, named in the reason) or the
    longitudinal anchors cannot trim.

    Parameters
    ----------
    point_models : sequence of StitchPointModel
        The anchors (:class:`flightid.stitch.baseline.StitchPointModel`), at one or more loadings.
    reference : Loading
        The loading the tables are baselined to.
    ref_alt_ft : float, optional
        Reference altitude (ft); default the anchors' altitude.
    trim_shots : sequence of mapping
        Measured trim points at constant altitude (see above).
    lss_offsets_kt : sequence of float
        Airspeed offsets (kt) of each anchor's repurposed LSS trim grid (docs/method.md §11).
    trim_degree : int, default 3
        Degree of the trim spline in the trim variable.
    trim_step_kt : float, default 2.0
        Airspeed step (kt) of the trim table.
    smooth_order : int, optional
        Smoothing of the derivative tables between anchors.
    trim_variable : str, default "inverse_square"
        Abscissa of the trim fit (:func:`trim_abscissa`).
    trim_gradients : bool, default True
        Fit the anchors' trim gradients too.
    expected_points : sequence of str
        The campaign's ``"TP/loading"`` points, for the refusal message.

    Returns
    -------
    StitchTables
        Derivative tables over airspeed at the anchors, trim tables on the fine grid and
        ``provenance`` of every cell.

    Examples
    --------
    >>> import flightid as fid
    >>> from flightid.aircraft import HEAVY
    >>> from flightid.flightsim.airframe import Airframe
    >>> from flightid.stitch.baseline import StitchPointModel
    >>> truth = Airframe(HEAVY)  # the synthetic airframe: exact point models and trims
    >>> anchors = [StitchPointModel.from_linear_airframe(truth.linearize(truth.trim(20000.0, kias)),
    ...                                            f"TP{i}")
    ...            for i, kias in enumerate((250.0, 330.0, 420.0), 1)]
    >>> shots = [{"kias": kias, "alt_ft": 20000.0, "loading": HEAVY,
    ...           **{k: getattr(trim, k) for k in ("alpha_deg", "theta_deg", "de_deg",
    ...                                            "df_deg", "thrust_lbf")}}
    ...          for kias in (240.0, 270.0, 300.0, 330.0, 360.0, 390.0, 420.0)
    ...          for trim in [truth.trim(20000.0, kias)]]
    >>> tables = fid.build_tables(anchors, HEAVY, trim_shots=shots)
    >>> tables.anchor_names, tables.ref_alt_ft
    (('TP1', 'TP2', 'TP3'), 20000.0)
    >>> [cell["longitudinal"]["status"] for cell in tables.provenance["cells"]]
    ['anchor', 'anchor', 'anchor']
    """
    if not point_models:
        raise FlightIdError("stitch.no_point_models", "no point models to stitch",
                            field="point_models")
    why = coverage_refusal([pm.axis_id(a) for pm in point_models for a in pm.axes],
                           expected_points)
    if why:
        raise refused(why)
    h_ref = float(point_models[0].alt_ft if ref_alt_ft is None else ref_alt_ft)
    chosen: dict[tuple[float, float], dict[str, StitchPointModel]] = {}
    for pm in point_models:
        for axis in pm.axes:
            best = chosen.setdefault(_condition_key(pm), {}).get(axis)
            if best is None or (abs(pm.loading.weight_lb - reference.weight_lb)
                                < abs(best.loading.weight_lb - reference.weight_lb)):
                chosen[_condition_key(pm)][axis] = pm
    based: dict[int, AnchorModel] = {}
    for pm in {id(p): p for c in chosen.values() for p in c.values()}.values():
        try:
            based[id(pm)] = baseline(pm, reference, h_ref)
        except FlightIdError as err:
            if err.code not in ("stitch.trim_singular", "stitch.trim_failed"):
                raise
            raise refused(f"cannot stitch: {pm.axis_id('longitudinal')} does not trim at the "
                          f"reference loading ({err.problem.message}); reject it or fix its "
                          "longitudinal derivatives") from None
    # the breakpoint of a condition is its longitudinal anchor (whose trim the table holds)
    def rep_of(c: Mapping[str, StitchPointModel]) -> StitchPointModel:
        return c["longitudinal"] if "longitudinal" in c else c["lateral"]

    pieces = sorted(chosen.values(), key=lambda c: rep_of(c).vtas_ftps)
    reps = [based[id(rep_of(c))] for c in pieces]
    names = [a.test_point for a in reps]
    v_a = np.array([a.vtas_ftps for a in reps])
    if np.any(np.diff(v_a) <= 1e-6):
        raise FlightIdError("stitch.duplicate_airspeed", "two anchors share one true airspeed",
                            field="point_models")
    rows = np.array([anchor_row(a) for a in reps])
    cells: list[dict[str, Any]] = [{"test_point": n, "vtas_ftps": float(v)}
                                   for n, v in zip(names, v_a)]
    for axis in AXES:
        cols = [TABLE_NAMES.index(n) for n in AXIS_COLUMNS[axis]]
        have = [i for i, c in enumerate(pieces) if axis in c]
        for i in have:  # an axis from another loading's model at this condition
            if based[id(pieces[i][axis])] is not reps[i]:
                rows[i, cols] = anchor_row(based[id(pieces[i][axis])])[cols]
        sub = rows[np.ix_(have, cols)]
        if smooth_order is not None and len(have) > smooth_order + 1:
            x = (v_a[have] - v_a[have].mean()) / max(np.ptp(v_a[have]), 1.0)
            V = np.vander(x, smooth_order + 1)
            sub = V @ np.linalg.lstsq(V, sub, rcond=None)[0]
            rows[np.ix_(have, cols)] = sub
        gaps = [i for i in range(len(pieces)) if i not in have]
        if gaps:  # np.interp: linear between, the end anchor's value exactly beyond it
            rows[np.ix_(gaps, cols)] = np.column_stack(
                [np.interp(v_a[gaps], v_a[have], f) for f in sub.T])
        for i, cell in enumerate(cells):
            cell[axis] = _cell(axis, i, v_a, have, pieces, names)
    lon = [a for a, c in zip(reps, pieces) if "longitudinal" in c]
    v_lon = np.array([a.vtas_ftps for a in lon])
    points: list[dict[str, float]] = []
    for a in lon:
        points += [p for p in repurpose_lss(a, lss_offsets_kt)
                   if abs(p["vtas_ftps"] - a.vtas_ftps) > 1e-9]
    points += [_trim_shot_at_reference(s, v_a, rows, reference, h_ref, i)
               for i, s in enumerate(trim_shots)]
    through = [{"vtas_ftps": a.vtas_ftps, **a.trim} for a in lon]
    slopes = [anchor_trim_gradient(a) for a in lon] if trim_gradients else []
    try:
        fits = fit_trim(points, v_lon, trim_degree, through=through, slopes=slopes,
                        variable=trim_variable)
    except FlightIdError as err:
        if err.code != "stitch.trim_data":
            raise
        ids = ", ".join(c["longitudinal"].axis_id("longitudinal") for c in pieces
                        if "longitudinal" in c)
        raise refused(f"cannot stitch: the trim table cannot be fitted from the longitudinal "
                      f"anchors {ids} ({err.problem.message})") from None
    v_all = np.array([p["vtas_ftps"] for p in (*points, *through)])
    step = trim_step_kt * KT_TO_FTPS
    n = max(2, int(math.ceil((v_all.max() - v_all.min()) / step)) + 1)
    v_grid = np.linspace(v_all.min(), v_all.max(), n)
    # the anchors are grid points, so the tabulated trim equals each anchor's trim exactly
    v_grid = np.union1d(v_grid[np.min(np.abs(v_grid[:, None] - v_a[None, :]), axis=1) > 0.1],
                        v_a)
    trim = np.column_stack([fits[k](v_grid) for k in TRIM_KEYS])
    trim[:, TRIM_KEYS.index("theta_deg")] = trim[:, TRIM_KEYS.index("alpha_deg")]
    used = {id(p) for c in chosen.values() for p in c.values()}
    provenance = {
        "reference_loading": reference.name, "ref_alt_ft": h_ref,
        "anchors": [{"test_point": a.test_point, "vtas_ftps": a.vtas_ftps,
                     "axes": [ax for ax in AXES if ax in c], "source": jsonable(a.source)}
                    for a, c in zip(reps, pieces)],
        "point_models": [{"test_point": pm.test_point, "loading": pm.loading.name,
                          "alt_ft": pm.alt_ft, "axes": list(pm.axes),
                          "kias": pm.kias if math.isfinite(pm.kias) else None,
                          "role": ("anchor" if id(pm) in used
                                   else "not stitched (same condition, other loading)"),
                          "source": jsonable(pm.source)} for pm in point_models],
        "cells": cells,
        "cell_columns": {**{a: list(AXIS_COLUMNS[a]) for a in AXES},
                         "cross_coupling (zero in Eqs. 7/8)": [
                             n for n in TABLE_NAMES if column_axis(n) is None]},
        "bridged": [f"{c['test_point']}/{a}: {c[a]['status']}" for c in cells for a in AXES
                    if c[a]["status"] != "anchor"],
        "trim_fits": {k: f.to_dict() for k, f in fits.items()},
        "trim_data": {"lss_points": len(lon) * len(lss_offsets_kt),
                      "trim_shots": len(trim_shots)},
        "smooth_order": smooth_order,
    }
    return StitchTables(reference=reference, ref_alt_ft=h_ref,
                        anchor_names=tuple(names), anchor_vtas_ftps=v_a,
                        derivatives=rows, trim_vtas_ftps=v_grid, trim=trim,
                        provenance=provenance)
