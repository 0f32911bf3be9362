"""The stitched nonlinear model: simulation, trim, linearization, validation (``docs/method.md`` §11.4).

Total aerodynamic + propulsive force and moment about the reference cg (paper Fig. 18)::

    [F; M]_ref = sigma(h) * (F0a(Vs) + A(Vs) dx + B_s(Vs) dd) + B_T(Vs) T
    F0a = F_trim - B_T T0,   F_trim = m_ref g [sin th0, 0, -cos th0, 0, 0, 0]
    dx = [U - U0(Vs), V, W - W0(Vs), P, Q, R] (air-relative),   dd = surfaces - trim surfaces(Vs)

with the tables of :mod:`flightid.stitch.tables` looked up at the scheduling speed ``Vs``, the
true airspeed through a first-order filter ``Vs' = (Vt - Vs)/tau_f`` (11.5, default 1 s; a state).
The moment moves to the current cg, ``M_cg = M_ref + (r_ref - r_cg) x F``; the current mass and
inertia drive the rigid-body equations of :func:`flightid.physics.rigidbody.rigid_body_derivative`
(nonlinear gravity and kinematics). Forces, derivative and the RK4 loop run compiled in
:mod:`flightid.stitch.kernel` (one aircraft at 100 Hz: ~1000-5000x real time). ``sigma = rho(h)/rho_ref`` (11.3) from a 250-ft ISA table. Fixed-step RK4;
inputs (de, df, da, dh, dr in deg, thrust dT in lbf) linear between samples; wind (body axes,
ft/s and rad/s, e.g. :func:`flightid.physics.turbulence.dryden_gusts`) enters the aero terms only.
Input delays (tables ``tau_*``) are applied as time shifts of the input histories, with the delays
of the initial scheduling speed.

State (13, :data:`STATE_NAMES`): the 12 rigid-body states and ``vs`` (ft/s).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flightid.aircraft import Loading, Trim
from flightid.conventions import DEG, G_FTPS2
from flightid.errors import FlightIdError
from flightid.interpolation import delayed
from flightid.physics.atmosphere import isa, kias_to_vtas, vtas_to_kias
from flightid.physics.rigidbody import RB_STATE_NAMES
from flightid.physics.turbulence import DrydenSpec, dryden_gusts
from flightid.stitch import kernel
from flightid.stitch.baseline import (
    CONTROLS,
    LAT_DERIVATIVES,
    LON_DERIVATIVES,
    TRIM_KEYS,
    cg_position_ft,
    transfer_matrix,
)
from flightid.stitch.tables import DERIVATIVE_NAMES, StitchTables

STATE_NAMES: tuple[str, ...] = RB_STATE_NAMES + ("vs",)
"""Stitched-model state: u v w (ft/s), p q r (rad/s), phi theta psi (rad), north east h (ft),
vs (ft/s, filtered true airspeed)."""
INPUT_NAMES: tuple[str, ...] = CONTROLS
"""Inputs: de df da dh dr (deg), dT (thrust, lbf)."""
_NK = 6 * 13  # force/moment table block per grid point: [F0a | A (6) | B_s (5) | B_T]
_IT = {k: i for i, k in enumerate(TRIM_KEYS)}


@dataclass(frozen=True, eq=False, kw_only=True)
class StitchedTrim(Trim):
    """A trim of the stitched model: a :class:`~flightid.aircraft.Trim` (condition, loading,
    trim values in deg and lbf) with the state ``x0`` (13, :data:`STATE_NAMES`), ``controls0``
    (6, :data:`INPUT_NAMES`) and the largest acceleration left (ft/s^2, rad/s^2)."""

    x0: NDArray[np.float64] = field(repr=False)
    controls0: NDArray[np.float64] = field(repr=False)
    residual_max: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        d = {k: getattr(self, k) for k in (
            "vtas_ftps", "kias", "alt_ft", "gamma_deg", "alpha_deg", "theta_deg", "phi_deg",
            "de_deg", "df_deg", "da_deg", "dh_deg", "dr_deg", "thrust_lbf", "residual_max")}
        d["loading"] = self.loading.name
        return {k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in d.items()}


@dataclass(frozen=True, eq=False)
class StitchedLinear:
    """Linearization of the stitched model about a trim (central differences).

    ``A`` (12x12, rigid-body states), ``B`` (12x6, :data:`INPUT_NAMES`); ``longitudinal`` and
    ``lateral`` the Eq. 7/8 dicts in the form of :class:`flightid.flightsim.airframe.
    LinearAirframe` (Xq, Zq, Yp, Yr aerodynamic parts; L, N primed; plus U0, W0, Theta0, g, and
    Vtot in ``lateral``); ``delays`` (s) per input.
    """

    trim: StitchedTrim
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    longitudinal: dict[str, float]
    lateral: dict[str, float]
    delays: dict[str, float]


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Time histories: ``states`` (n_t, n_batch, 13), ``controls`` (n_t, n_batch, 6) as applied
    (after delays), and ``outputs`` in record units (alpha, beta, phi, theta, psi deg; p, q, r
    deg/s; u, v, w, vtas, vs ft/s; ax, ay, az ft/s^2 specific force at the cg; h ft), each of
    shape (n_t,) for one aircraft or (n_t, n_batch)."""

    time_s: NDArray[np.float64]
    states: NDArray[np.float64]
    controls: NDArray[np.float64]
    outputs: dict[str, NDArray[np.float64]]


class _Run:
    """Per-loading constants of a simulation: tables moved to the cg, mass, inertia."""

    __slots__ = ("table", "slope", "mass", "inertia", "inertia_inv", "loading")

    def __init__(self, model: StitchedModel, loading: Loading) -> None:
        d = cg_position_ft(model.tables.reference) - cg_position_ft(loading)
        n = model._grid.size
        K = model._table[:, :_NK].reshape(n, 6, 13)
        K = np.einsum("ij,njk->nik", transfer_matrix(d), K).reshape(n, _NK)
        self.table = np.hstack([K, model._table[:, _NK:]])
        self.slope = np.zeros_like(self.table)
        self.slope[:-1] = np.diff(self.table, axis=0) / np.diff(model._grid)[:, None]
        self.mass = loading.mass_slug
        self.inertia = loading.inertia_slugft2
        self.inertia_inv = cast(NDArray[np.float64], np.linalg.inv(self.inertia))  # stubs: floating[Any]
        self.loading = loading


class StitchedModel:
    """A runnable stitched full-envelope model built from :class:`StitchTables` (docs/method.md §11).

    It trims (:meth:`trim`), linearizes (:meth:`linearize`) and simulates (:meth:`simulate`)
    anywhere in the tables' airspeed range, at any loading and altitude (module docstring).

    Parameters
    ----------
    tables : StitchTables
        From :func:`flightid.stitch.tables.build_tables`.
    tau_f_s : float, default 1.0
        Time constant (s) of the airspeed look-up filter (docs/method.md §11.5).

    Returns
    -------
    StitchedModel
        The model.

    Examples
    --------
    Three exact anchors at 250, 330 and 420 KIAS: between them the stitched model trims within
    0.05 deg of the truth and linearizes to the anchor at 330 KIAS.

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
    >>> model = fid.StitchedModel(fid.build_tables(anchors, HEAVY, trim_shots=shots))
    >>> trim = model.trim(kias=300.0, alt_ft=20000.0)
    >>> bool(abs(trim.alpha_deg - truth.trim(20000.0, 300.0).alpha_deg) < 0.05)
    True
    >>> lin = model.linearize(model.trim(kias=330.0, alt_ft=20000.0))
    >>> bool(abs(lin.longitudinal["Mq"] / anchors[1].longitudinal["Mq"] - 1.0) < 1e-3)
    True
    """

    def __init__(self, tables: StitchTables, tau_f_s: float = 1.0) -> None:
        if not tau_f_s > 0.0:
            raise FlightIdError("stitch.bad_filter", f"tau_f_s must be positive, got {tau_f_s}",
                                field="tau_f_s")
        self.tables = tables
        self.tau_f_s = float(tau_f_s)
        v = np.union1d(tables.anchor_vtas_ftps, tables.trim_vtas_ftps)
        D = tables.derivatives_at(v)
        tr = tables.trim_at(v)
        n = v.size
        AB = D[:, :len(DERIVATIVE_NAMES)].reshape(n, 6, 12)
        th = tr[:, _IT["theta_deg"]] * DEG
        al = tr[:, _IT["alpha_deg"]] * DEG
        w_ref = tables.reference.mass_slug * G_FTPS2
        F_trim = np.zeros((n, 6))
        F_trim[:, 0], F_trim[:, 2] = w_ref * np.sin(th), -w_ref * np.cos(th)
        K = np.empty((n, 6, 13))
        K[:, :, 0] = F_trim - AB[:, :, 11] * tr[:, _IT["thrust_lbf"], None]
        K[:, :, 1:] = AB
        trimvec = np.column_stack([v * np.cos(al), v * np.sin(al),
                                   tr[:, [_IT[k] for k in ("de_deg", "df_deg", "da_deg",
                                                           "dh_deg", "dr_deg")]]])
        self._grid = v
        self._table = np.hstack([K.reshape(n, _NK), trimvec])
        self._delays = D[:, len(DERIVATIVE_NAMES):]
        self._h_grid = np.arange(-2000.0, 50000.0 + 1.0, 250.0)
        rho_ref = float(isa(tables.ref_alt_ft).density_slugft3)
        self._sigma = np.asarray(isa(self._h_grid).density_slugft3) / rho_ref
        self._runs: dict[Loading, _Run] = {}

    # --- core ---------------------------------------------------------------------------------
    def _run(self, loading: Loading | None) -> _Run:
        loading = self.tables.reference if loading is None else loading
        run = self._runs.get(loading)
        if run is None:
            run = self._runs[loading] = _Run(self, loading)
        return run

    def _forces(self, run: _Run, x: NDArray[np.float64], u: NDArray[np.float64],
                wind: NDArray[np.float64] | None, quasi_static: bool = False
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(force, moment about the cg) (N, 6) and air-relative Vt (N,) at states ``x`` (N, 13)
        (:func:`flightid.stitch.kernel.forces_into`)."""
        n = x.shape[0]
        F, vt = np.empty((n, 6)), np.empty(n)
        kernel.forces_into(np.ascontiguousarray(x, dtype=float),
                           np.ascontiguousarray(u, dtype=float), self._wind(wind, n),
                           run.table, run.slope, self._grid, self._h_grid, self._sigma,
                           quasi_static, F, vt)
        return F, vt

    @staticmethod
    def _wind(wind: NDArray[np.float64] | None, n: int) -> NDArray[np.float64]:
        if wind is None:
            return np.zeros((n, 6))
        # a writable copy: a read-only broadcast view would type (and compile) another
        # specialization of the kernels
        return np.array(np.broadcast_to(wind, (n, 6)), dtype=float)

    def _derivative(self, run: _Run, x: NDArray[np.float64], u: NDArray[np.float64],
                    wind: NDArray[np.float64] | None, quasi_static: bool = False
                    ) -> NDArray[np.float64]:
        """dx/dt (N, 13) (:func:`flightid.stitch.kernel.derivative_into`)."""
        n = x.shape[0]
        out = np.empty((n, 13))
        kernel.derivative_into(np.ascontiguousarray(x, dtype=float),
                               np.ascontiguousarray(u, dtype=float), self._wind(wind, n),
                               run.table, run.slope, self._grid, self._h_grid, self._sigma,
                               run.mass, run.inertia, run.inertia_inv, self.tau_f_s,
                               quasi_static, np.empty((n, 6)), np.empty(n), out)
        return out

    def state_derivative(self, x: ArrayLike, controls: ArrayLike, loading: Loading | None = None,
                         wind: ArrayLike | None = None) -> NDArray[np.float64]:
        """dx/dt (N, 13) at states ``x`` (N, 13) and ``controls`` (N, 6, :data:`INPUT_NAMES`)."""
        x2 = np.atleast_2d(np.asarray(x, dtype=float))
        u2 = np.broadcast_to(np.atleast_2d(np.asarray(controls, dtype=float)), (x2.shape[0], 6))
        w2 = None if wind is None else np.broadcast_to(np.atleast_2d(wind), (x2.shape[0], 6))
        return self._derivative(self._run(loading), x2, np.ascontiguousarray(u2), w2)

    # --- trim ---------------------------------------------------------------------------------
    def trim(self, vtas_ftps: float | None = None, *, kias: float | None = None,
             alt_ft: float | None = None, loading: Loading | None = None,
             gamma_deg: float = 0.0) -> StitchedTrim:
        """Straight, zero-sideslip trim at a true (or indicated) airspeed, altitude and loading.

        Unknowns alpha, de, thrust, phi, da, dr (theta = alpha + gamma; df and dh from the trim
        table); Newton with a central-difference Jacobian until every acceleration is below
        1e-9 (raises FlightIdError ``stitch.trim_failed`` above 1e-6).
        """
        alt = self.tables.ref_alt_ft if alt_ft is None else float(alt_ft)
        if (vtas_ftps is None) == (kias is None):
            raise FlightIdError("stitch.bad_trim_request", "give exactly one of vtas_ftps, kias",
                                field="vtas_ftps")
        if not -2000.0 <= alt <= 50000.0:
            raise FlightIdError("stitch.bad_trim_request", f"altitude {alt} ft outside "
                                "-2,000..50,000 ft", field="alt_ft")
        v = float(kias_to_vtas(kias, alt)) if vtas_ftps is None else float(vtas_ftps)
        if not v > 0.0:
            raise FlightIdError("stitch.bad_trim_request", f"airspeed must be positive: {v}",
                                field="vtas_ftps")
        run = self._run(loading)
        gamma = gamma_deg * DEG
        t0 = self.tables.trim_at(v)[0]

        def states(z: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
            n = z.shape[0]
            x = np.zeros((n, 13))
            x[:, 0], x[:, 2] = v * np.cos(z[:, 0]), v * np.sin(z[:, 0])
            x[:, 6], x[:, 7], x[:, 11], x[:, 12] = z[:, 3], z[:, 0] + gamma, alt, v
            u = np.empty((n, 6))
            u[:, 0], u[:, 1], u[:, 2] = z[:, 1], t0[_IT["df_deg"]], z[:, 4]
            u[:, 3], u[:, 4], u[:, 5] = t0[_IT["dh_deg"]], z[:, 5], z[:, 2]
            return x, u

        def residual(z: NDArray[np.float64]) -> NDArray[np.float64]:
            x, u = states(z)
            return self._derivative(run, x, u, None)[:, :6]

        z = np.array([t0[_IT["alpha_deg"]] * DEG, t0[_IT["de_deg"]], t0[_IT["thrust_lbf"]], 0.0,
                      t0[_IT["da_deg"]], t0[_IT["dr_deg"]]])
        h = np.array([1e-5, 1e-3, 1.0, 1e-5, 1e-3, 1e-3])
        for _ in range(25):
            zz = np.vstack([z, z + np.diag(h), z - np.diag(h)])
            r = residual(zz)
            if np.max(np.abs(r[0])) < 1e-10:
                break
            J = ((r[1:7] - r[7:13]) / (2.0 * h[:, None])).T
            # least squares, not solve: a model without lateral control derivatives (an axis
            # not identified) has zero da/dr columns; wings-level symmetric trim still exists
            z = z - np.linalg.lstsq(J, r[0], rcond=1e-12)[0]
        x, u = states(z[None, :])
        res = float(np.max(np.abs(residual(z[None, :]))))
        if not res < 1e-6:
            raise FlightIdError("stitch.trim_failed", f"no trim at {v:.1f} ft/s, {alt:.0f} ft "
                                f"(residual {res:.3g})", field="vtas_ftps")
        return StitchedTrim(
            vtas_ftps=v, kias=float(vtas_to_kias(v, alt)), alt_ft=alt, gamma_deg=gamma_deg,
            loading=run.loading, alpha_deg=z[0] / DEG, theta_deg=(z[0] + gamma) / DEG,
            phi_deg=z[3] / DEG, de_deg=float(z[1]), df_deg=float(u[0, 1]), da_deg=float(z[4]),
            dh_deg=float(u[0, 3]), dr_deg=float(z[5]), thrust_lbf=float(z[2]), x0=x[0],
            controls0=u[0], residual_max=res)

    # --- linearization ------------------------------------------------------------------------
    def linearize(self, trim: StitchedTrim, schedule: str = "frozen") -> StitchedLinear:
        """Central-difference linearization about ``trim`` in the Eq. 7/8 forms.

        ``schedule="frozen"``: the scheduling speed ``vs`` held (the short-term model, which the
        point models are); ``"quasi_static"``: ``vs = Vt`` (tau_f -> 0; speed derivatives then
        include the trim-table gradients, equal to Xu, Zu, Mu when the tables are consistent).
        """
        if schedule not in ("frozen", "quasi_static"):
            raise FlightIdError("stitch.bad_schedule", f"schedule {schedule!r} (frozen or "
                                "quasi_static)", field="schedule")
        run = self._run(trim.loading)
        hx = np.array([1e-2, 1e-2, 1e-2, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1.0, 1.0, 1.0])
        hu = np.array([1e-2, 1e-2, 1e-2, 1e-2, 1e-2, 1.0])
        n = 18
        X = np.tile(trim.x0, (2 * n, 1))
        U = np.tile(trim.controls0, (2 * n, 1))
        X[np.arange(12), np.arange(12)] += hx
        X[n + np.arange(12), np.arange(12)] -= hx
        U[12 + np.arange(6), np.arange(6)] += hu
        U[n + 12 + np.arange(6), np.arange(6)] -= hu
        f = self._derivative(run, X, U, None, quasi_static=(schedule == "quasi_static"))[:, :12]
        jac = ((f[:n] - f[n:]) / (2.0 * np.concatenate([hx, hu]))[:, None]).T
        A, B = jac[:, :12], jac[:, 12:]
        ix = {s: i for i, s in enumerate(RB_STATE_NAMES)}
        iu = {c: i for i, c in enumerate(INPUT_NAMES)}
        u0, w0 = float(trim.x0[0]), float(trim.x0[2])

        def d(row: str, col: str) -> float:
            return float(B[ix[row], iu[col]] if col in iu else A[ix[row], ix[col]])

        rows = {"X": "u", "Y": "v", "Z": "w", "L": "p", "M": "q", "N": "r"}
        lon = {k: d(rows[k[0]], "dT" if k[1:] == "dt" else k[1:]) for k in LON_DERIVATIVES}
        lat = {k: d(rows[k[0]], k[1:]) for k in LAT_DERIVATIVES}
        lon["Xq"] += w0
        lon["Zq"] -= u0
        lat["Yp"] -= w0
        lat["Yr"] += u0
        kin = {"U0": u0, "W0": w0, "Theta0": trim.theta_deg * DEG, "g": G_FTPS2}
        lon.update(kin)
        lat.update(kin)
        lat["Vtot"] = trim.vtas_ftps
        tau = self._delays_at(trim.x0[12])
        return StitchedLinear(trim=trim, A=A, B=B, longitudinal=lon, lateral=lat,
                              delays=dict(zip(INPUT_NAMES, map(float, tau))))

    def _delays_at(self, vs: float) -> NDArray[np.float64]:
        g = self._grid
        return np.array([np.interp(vs, g, self._delays[:, j]) for j in range(6)])

    # --- simulation ---------------------------------------------------------------------------
    def simulate(self, time_s: ArrayLike, initial: StitchedTrim,
                 inputs: Mapping[str, ArrayLike] | None = None, perturbation: bool = False,
                 wind_body: ArrayLike | None = None, x0: ArrayLike | None = None,
                 turbulence: DrydenSpec | None = None, seed: int | None = None
                 ) -> SimulationResult:
        """Fixed-step RK4 from ``initial`` (its loading) over the uniform ``time_s`` (s).

        ``inputs``: {name: (n_t,) or (n_t, n_batch)} of :data:`INPUT_NAMES` (deg, lbf), absolute
        values, or perturbations from the trim with ``perturbation=True``; missing inputs hold
        their trim value. ``wind_body``: (n_t, 6) or (n_t, n_batch, 6) body-axis wind u, v, w
        (ft/s), p, q, r (rad/s), or (.., 3) velocities only. ``x0``: (n_batch, 13) initial states
        (default the trim state). A batch shares one loading. ``turbulence``: Dryden gusts
        (:func:`flightid.physics.turbulence.dryden_gusts` at the trim airspeed, one independent
        history per batch member from ``seed``) added to ``wind_body``.
        """
        t = np.asarray(time_s, dtype=float)
        if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)):
            raise FlightIdError("stitch.bad_time", "time_s must be a finite 1-D array of 2 or "
                                "more samples", field="time_s")
        dt = np.diff(t)
        if np.any(dt <= 0) or np.ptp(dt) > 0.01 * dt.mean():
            raise FlightIdError("stitch.bad_time", "time_s must be uniform and increasing",
                                field="time_s")
        h = float(dt.mean())
        nt = t.size
        batch = 1 if x0 is None else np.atleast_2d(x0).shape[0]
        for name, arr in (inputs or {}).items():
            if name not in INPUT_NAMES:
                raise FlightIdError("stitch.unknown_input", f"unknown input {name!r}; inputs are "
                                    f"{list(INPUT_NAMES)}", channel=name)
            a = np.asarray(arr, dtype=float)
            if a.shape[0] != nt or a.ndim > 2 or not np.all(np.isfinite(a)):
                raise FlightIdError("stitch.bad_input", f"input {name!r} must have {nt} finite "
                                    "samples (n_t or n_t x n_batch)", channel=name)
            if a.ndim == 2:
                batch = max(batch, a.shape[1])
        U = np.empty((nt, batch, 6))
        U[:] = initial.controls0
        tau = self._delays_at(initial.x0[12])
        for j, name in enumerate(INPUT_NAMES):
            if inputs is not None and name in inputs:
                a = np.asarray(inputs[name], dtype=float)
                a = a[:, None] if a.ndim == 1 else a
                U[:, :, j] = a + initial.controls0[j] if perturbation else a
            if tau[j] > 0.0:
                for b in range(batch):
                    U[:, b, j] = delayed(t, U[:, b, j], tau[j])
        W = None
        if wind_body is not None:
            w = np.asarray(wind_body, dtype=float)
            w = w[:, None, :] if w.ndim == 2 else w
            if w.shape[0] != nt or w.shape[-1] not in (3, 6):
                raise FlightIdError("stitch.bad_wind", f"wind_body must be (n_t, 3|6) or "
                                    f"(n_t, n_batch, 3|6) with n_t = {nt}", field="wind_body")
            W = np.zeros((nt, batch, 6))
            W[:, :, :w.shape[-1]] = w
        if turbulence is not None:
            rng = np.random.default_rng(seed)
            W = np.zeros((nt, batch, 6)) if W is None else W
            for b in range(batch):
                W[:, b] += dryden_gusts(turbulence, initial.vtas_ftps, h, nt, rng)
        X = np.empty((nt, batch, 13))
        X[0] = initial.x0 if x0 is None else np.atleast_2d(np.asarray(x0, dtype=float))
        run = self._run(initial.loading)
        Um = np.ascontiguousarray(0.5 * (U[1:] + U[:-1]))
        Wk = np.zeros((nt, batch, 6)) if W is None else np.ascontiguousarray(W)
        Wm = np.ascontiguousarray(0.5 * (Wk[1:] + Wk[:-1]))
        kernel.rk4_into(X, np.ascontiguousarray(U), Um, Wk, Wm, h, run.table, run.slope,
                        self._grid, self._h_grid, self._sigma, run.mass, run.inertia,
                        run.inertia_inv, self.tau_f_s)
        return SimulationResult(time_s=t, states=X, controls=U,
                                outputs=self.outputs(X, U, run.loading, W))

    def outputs(self, states: NDArray[np.float64], controls: NDArray[np.float64],
                loading: Loading | None = None, wind: NDArray[np.float64] | None = None
                ) -> dict[str, NDArray[np.float64]]:
        """Record-unit outputs (see :class:`SimulationResult`) of state/control histories."""
        shape = states.shape[:-1]
        x = states.reshape(-1, 13)
        u = controls.reshape(-1, 6)
        w = None if wind is None else wind.reshape(-1, 6)
        run = self._run(loading)
        F, vt = self._forces(run, x, u, w)
        vel = x[:, 0:3] if w is None else x[:, 0:3] - w[:, 0:3]
        out = {"alpha": np.arctan2(vel[:, 2], vel[:, 0]) / DEG,
               "beta": np.arcsin(np.clip(vel[:, 1] / vt, -1.0, 1.0)) / DEG, "vtas": vt,
               "vs": x[:, 12], "h": x[:, 11]}
        for i, name in enumerate(("u", "v", "w")):
            out[name] = x[:, i]
            out["a" + "xyz"[i]] = F[:, i] / run.mass
        for i, name in enumerate(("p", "q", "r")):
            out[name] = x[:, 3 + i] / DEG
        for i, name in enumerate(("phi", "theta", "psi")):
            out[name] = x[:, 6 + i] / DEG
        for j, name in enumerate(INPUT_NAMES):
            out[name] = u[:, j]
        squeeze = shape[-1] == 1
        return {k: (v.reshape(shape)[:, 0] if squeeze else v.reshape(shape))
                for k, v in out.items()}


# --- validation against a record ---------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class ValidationResult:
    """J_rms (docs/method.md §9), RMS error per output (record units), input biases (deg, lbf),
    output shifts (record units), the simulated outputs and the trim used."""

    jrms: float
    rms_per_output: dict[str, float]
    input_bias: dict[str, float]
    output_shift: dict[str, float]
    simulated: dict[str, NDArray[np.float64]]
    trim: StitchedTrim

    def to_dict(self) -> dict[str, Any]:
        return {"jrms": self.jrms, "rms_per_output": self.rms_per_output,
                "input_bias": self.input_bias, "output_shift": self.output_shift,
                "trim": self.trim.to_dict()}


VALIDATION_OUTPUTS: tuple[str, ...] = ("q", "alpha", "theta", "az", "ax", "p", "r", "phi", "beta",
                                       "ay", "u", "w", "vtas")


def jrms(measured: NDArray[np.float64], simulated: NDArray[np.float64]) -> float:
    """J_rms = sqrt(mean over time and outputs of the squared error), W = identity (docs/method.md §9;
    outputs in deg, deg/s, ft/s, ft/s^2). Same formula as :mod:`flightid.identify.verify`, which
    works on linear state-space models only."""
    return float(np.sqrt(np.mean((np.asarray(measured) - np.asarray(simulated)) ** 2)))


def validate_record(model: StitchedModel, time_s: ArrayLike, inputs: Mapping[str, ArrayLike],
                    outputs: Mapping[str, ArrayLike], loading: Loading, alt_ft: float,
                    vtas_ftps: float | None = None, kias: float | None = None,
                    estimate_bias: bool = True, bias_inputs: Sequence[str] | None = None,
                    settle_s: float = 0.5, bias_iterations: int = 8) -> ValidationResult:
    """Trim at the record's condition and loading, drive with its measured surfaces, JRMS.

    ``inputs``: measured de, df, da, dh, dr (deg) and dT (lbf); applied as perturbations from
    their mean over the first ``settle_s`` seconds, added to the model's trim (the record starts
    in trim). ``outputs``: any of :data:`VALIDATION_OUTPUTS` in record units. With
    ``estimate_bias``: constant input biases (of ``bias_inputs``, default the inputs given) and
    output shifts that minimize JRMS, as VERIFY does (docs/method.md §9): Gauss-Newton, at most
    ``bias_iterations`` steps, each a linear least-squares solve on bias sensitivities from a
    batch run with each bias stepped by 0.01 deg (1 lbf), then a re-simulation with the new
    biases (step halved while it does not lower JRMS). ``simulated`` is that re-simulated
    trajectory plus the shifts, not a linearized prediction.
    """
    t = np.asarray(time_s, dtype=float)
    names = [o for o in VALIDATION_OUTPUTS if o in outputs]
    if not names:
        raise FlightIdError("stitch.no_outputs", f"none of {list(outputs)} is a validation "
                            f"output {list(VALIDATION_OUTPUTS)}", field="outputs")
    z = np.column_stack([np.asarray(outputs[o], dtype=float) for o in names])
    if z.shape[0] != t.size:
        raise FlightIdError("stitch.bad_output", f"outputs have {z.shape[0]} samples, time has "
                            f"{t.size}", field="outputs")
    tr = model.trim(vtas_ftps, kias=kias, alt_ft=alt_ft, loading=loading)
    n0 = max(1, int(np.searchsorted(t, t[0] + settle_s)))
    pert = {}
    for k, a in inputs.items():
        a = np.asarray(a, dtype=float)
        if a.shape != t.shape:
            raise FlightIdError("stitch.bad_input", f"input {k!r} must have {t.size} samples",
                                channel=k)
        pert[k] = a - a[:n0].mean()
    bias_names = [b for b in (bias_inputs if bias_inputs is not None else pert)
                  if b in INPUT_NAMES] if estimate_bias else []
    steps = {b: (1.0 if b == "dT" else 0.01) for b in bias_names}
    nb = 1 + len(bias_names)
    p = len(names)
    x0 = np.tile(tr.x0, (nb, 1))
    bvec, rvec = np.zeros(len(bias_names)), np.zeros(p)

    def run(bias: NDArray[np.float64]) -> NDArray[np.float64]:
        """Outputs (n, p, nb): column 0 with ``bias``, column 1 + j with bias j stepped."""
        batch = {k: np.repeat(v[:, None], nb, axis=1) for k, v in pert.items()}
        for j, b in enumerate(bias_names):
            col = batch.setdefault(b, np.zeros((t.size, nb)))
            col += bias[j]
            col[:, 1 + j] += steps[b]
        sim = model.simulate(t, tr, batch, perturbation=True, x0=x0)
        return np.stack([np.asarray(sim.outputs[o]).reshape(t.size, nb) for o in names], axis=1)

    y = run(bvec)
    if estimate_bias:
        rvec = (z - y[:, :, 0]).mean(axis=0)
        cost = jrms(z, y[:, :, 0] + rvec)
        shifts = np.kron(np.eye(p), np.ones((t.size, 1)))
        # Gauss-Newton, each step re-simulated: where the airframe is unstable (330 KIAS heavy,
        # the tuck) the drift is so sensitive to a bias that one linearized solve from zero
        # bias, on 0.1 deg sensitivity steps, landed at JRMS 4.4 where the optimum is 0.75.
        # For given biases the best shifts are the mean errors.
        for _ in range(max(1, int(bias_iterations)) if bias_names else 0):
            y0 = y[:, :, 0]
            phi = [(y[:, :, 1 + j] - y0) / steps[b] for j, b in enumerate(bias_names)]
            A = np.hstack([np.column_stack([s.T.ravel() for s in phi]), shifts])
            sol = np.linalg.lstsq(A, (z - y0).T.ravel(), rcond=None)[0]
            for frac in (1.0, 0.5, 0.25, 0.125):  # step halving when the linearization overshoots
                b_new = bvec + frac * sol[:len(bias_names)]
                y_new = run(b_new)
                r_new = (z - y_new[:, :, 0]).mean(axis=0)
                c_new = jrms(z, y_new[:, :, 0] + r_new)
                if c_new < cost:
                    break
            if c_new >= cost:
                break
            bvec, y, rvec, done, cost = b_new, y_new, r_new, cost - c_new < 1e-4 * cost, c_new
            if done:
                break
    y0 = y[:, :, 0] + rvec
    err = z - y0
    return ValidationResult(
        jrms=jrms(z, y0), rms_per_output={o: float(np.sqrt(np.mean(err[:, j] ** 2)))
                                          for j, o in enumerate(names)},
        input_bias=dict(zip(bias_names, map(float, bvec))),
        output_shift=dict(zip(names, map(float, rvec))),
        simulated={o: y0[:, j] for j, o in enumerate(names)}, trim=tr)
