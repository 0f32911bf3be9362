"""The bare truth airframe of the synthetic flight test: 6-DOF dynamics, trim, exact linearization.

State (14, :data:`STATE_NAMES`): the rigid body of ``physics/rigidbody.py`` (u, v, w ft/s; p, q, r
rad/s; phi, theta, psi rad; north, east, h ft) plus the engine: thrust (lbf) and its rate (lbf/s),
from the throttle through the second-order lag of the paper's Eq. 9. Controls (6,
:data:`CONTROL_NAMES`): de, df, da, dh, dr (deg, signs of ``flightid.conventions``) and throttle
dthrt (deg). Aerodynamics: ``flightsim/aero.py`` about the reference point, driven by the air
velocity of the reference point (``v + omega x r_ref``) and moved to the cg with
``M_cg = M_ref + r_ref x F``; the thrust acts along body x on the water line
``AeroParams.thrust_z_in``. So the aerodynamics belong to the airframe, only mass, inertia and cg
change with the loading, and the light, forward loading is more stable than the heavy, aft one.
Turbulence: aero from air-relative velocity and rates (wind in body axes), kinematics inertial
(docs/method.md §11.4).

The linear models are the exact Jacobians of :meth:`Airframe.state_derivative` about a trim, in
the structures of the paper's Eqs. 7 (u, w, q, theta; de, df, dT) and 8 (v, p, r, phi; da, dh, dr)
at constant altitude, in the units of Table 2 (u, v, w ft/s; p, q, r rad/s; angles rad; surfaces
deg; thrust lbf).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from flightid.aircraft import F16_GEOMETRY, HEAVY, Geometry, Loading, Trim
from flightid.conventions import DEG, G_FTPS2
from flightid.errors import FlightIdError
from flightid.flightsim.aero import AeroCoefficients, AeroParams, aero_coefficients, thrust_gain_lbf_per_deg
from flightid.linear.modes import Mode, name_modes
from flightid.physics.atmosphere import isa, kias_to_vtas, vtas_to_kias
from flightid.physics.rigidbody import acceleration_at_point, rigid_body_derivative

STATE_NAMES: tuple[str, ...] = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "north",
                                "east", "h", "thrust", "thrust_dot")
"""Airframe state; units ft/s, rad/s, rad, ft, lbf, lbf/s."""
CONTROL_NAMES: tuple[str, ...] = ("de", "df", "da", "dh", "dr", "dthrt")
"""Airframe controls; surfaces in deg, throttle in deg."""
RIGID_INPUT_NAMES: tuple[str, ...] = ("de", "df", "dT", "da", "dh", "dr")
"""Inputs of the 12-state rigid-body linear model: surfaces in deg, thrust dT in lbf."""
LON_STATES: tuple[str, ...] = ("u", "w", "q", "theta")
LON_INPUTS: tuple[str, ...] = ("de", "df", "dT")
LAT_STATES: tuple[str, ...] = ("v", "p", "r", "phi")
LAT_INPUTS: tuple[str, ...] = ("da", "dh", "dr")
LON_OUTPUTS: tuple[str, ...] = ("q", "alpha", "ax", "az", "udot", "wdot", "theta")
LAT_OUTPUTS: tuple[str, ...] = ("p", "r", "ay", "beta", "phi", "vdot")

MACH_MAX: float = 0.97
"""Upper Mach limit of the truth model (subsonic airspeed relation and drag rise)."""

_IX = {name: i for i, name in enumerate(STATE_NAMES)}
_IU = {name: i for i, name in enumerate(CONTROL_NAMES)}
# Scale of each state and control for the finite-difference steps (ft/s, rad/s, rad, ft, lbf, deg).
_STATE_SCALE = np.array([1e3, 1e3, 1e3, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1e4, 1e4, 1e4, 1e4, 1e4])
_CONTROL_SCALE = np.array([10.0, 10.0, 10.0, 10.0, 10.0, 10.0])


_TRIM_JSON_KEYS = ("alt_ft", "kias", "vtas_ftps", "mach", "qbar_psf", "alpha_deg", "theta_deg",
                   "gamma_deg", "de_deg", "df_deg", "da_deg", "dh_deg", "dr_deg", "throttle_deg",
                   "thrust_lbf", "u0_ftps", "w0_ftps", "residual_max")


@dataclass(frozen=True, kw_only=True)
class AirframeTrim(Trim):
    """A trimmed straight flight of the synthetic airframe (wings level, no sideslip): a
    :class:`~flightid.aircraft.Trim` with Mach, ``qbar_psf`` (lbf/ft^2), the throttle (deg), the
    trim body velocities (ft/s), ``x0`` (14, :data:`STATE_NAMES`) and ``controls0`` (6,
    :data:`CONTROL_NAMES`) in engine units; ``residual_max`` = largest |acceleration| left
    (ft/s^2, rad/s^2, lbf/s^2)."""

    mach: float
    qbar_psf: float
    throttle_deg: float
    u0_ftps: float
    w0_ftps: float
    x0: NDArray[np.float64] = field(repr=False)
    controls0: NDArray[np.float64] = field(repr=False)
    residual_max: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the scalars above, the loading name and weight (lb), x0 and controls0
        by name."""
        d: dict[str, Any] = {k: getattr(self, k) for k in _TRIM_JSON_KEYS}
        d["loading"] = self.loading.name
        d["weight_lb"] = self.loading.weight_lb
        d["x0"] = dict(zip(STATE_NAMES, map(float, self.x0)))
        d["controls0"] = dict(zip(CONTROL_NAMES, map(float, self.controls0)))
        return d


@dataclass(frozen=True)
class LinearAirframe:
    """Exact linearization of the airframe about a trim.

    ``A`` (14x14, :data:`STATE_NAMES`) and ``B`` (14x6, :data:`CONTROL_NAMES`, throttle in deg) are
    the full model including the engine lag. ``A_rigid`` (12x12) and ``B_rigid`` (12x6,
    :data:`RIGID_INPUT_NAMES`: de, df, dT, da, dh, dr) are the rigid body with the thrust dT (lbf)
    as an input, the form of Eqs. 7 and 8.

    ``longitudinal`` holds the Eq. 7 derivatives (Xu ... Mdt, u/w ft/s, q rad/s, theta rad,
    surfaces deg, dT lbf, so Mde is rad/s^2 per deg) with ``Xq``, ``Zq`` the aerodynamic parts:
    ``d udot/dq = Xq - W0`` and ``d wdot/dq = Zq + U0``; plus "U0", "W0" (ft/s), "Theta0" (rad),
    "g" (ft/s^2). ``lateral`` holds the Eq. 8 derivatives, with ``d vdot/dp = Yp + W0``,
    ``d vdot/dr = Yr - U0``; its L and N are the primed derivatives (the Ixz coupling solved for
    pdot and rdot), because Eq. 8 has no inertia-coupling matrix.
    """

    trim: AirframeTrim
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    A_rigid: NDArray[np.float64]
    B_rigid: NDArray[np.float64]
    longitudinal: dict[str, float]
    lateral: dict[str, float]

    def longitudinal_matrices(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(F, G) of Eq. 7: states u, w, q, theta; inputs de, df, dT."""
        d = self.longitudinal
        ct, st = np.cos(d["Theta0"]), np.sin(d["Theta0"])
        f = np.array([[d["Xu"], d["Xw"], d["Xq"] - d["W0"], -d["g"] * ct],
                      [d["Zu"], d["Zw"], d["Zq"] + d["U0"], -d["g"] * st],
                      [d["Mu"], d["Mw"], d["Mq"], 0.0],
                      [0.0, 0.0, 1.0, 0.0]])
        g = np.array([[d["Xde"], d["Xdf"], d["Xdt"]], [d["Zde"], d["Zdf"], d["Zdt"]],
                      [d["Mde"], d["Mdf"], d["Mdt"]], [0.0, 0.0, 0.0]])
        return f, g

    def lateral_matrices(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(F, G) of Eq. 8: states v, p, r, phi; inputs da, dh, dr."""
        d = self.lateral
        f = np.array([[d["Yv"], d["Yp"] + d["W0"], d["Yr"] - d["U0"], d["g"] * np.cos(d["Theta0"])],
                      [d["Lv"], d["Lp"], d["Lr"], 0.0],
                      [d["Nv"], d["Np"], d["Nr"], 0.0],
                      [0.0, 1.0, np.tan(d["Theta0"]), 0.0]])
        g = np.array([[d["Yda"], d["Ydh"], d["Ydr"]], [d["Lda"], d["Ldh"], d["Ldr"]],
                      [d["Nda"], d["Ndh"], d["Ndr"]], [0.0, 0.0, 0.0]])
        return f, g

    def longitudinal_outputs(self) -> tuple[tuple[str, ...], NDArray[np.float64],
                                            NDArray[np.float64]]:
        """Output matrices (names, C (7x4), D (7x3)) of Eq. 7 for q, alpha, ax, az, udot, wdot,
        theta. Units: q rad/s, alpha rad (the paper's ``w/U0``, not ``U0/V0^2``), ax/az ft/s^2
        (specific force at the cg), udot/wdot ft/s^2, theta rad."""
        d = self.longitudinal
        f, g = self.longitudinal_matrices()
        c = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 1.0 / d["U0"], 0.0, 0.0],
                      [d["Xu"], d["Xw"], d["Xq"], 0.0], [d["Zu"], d["Zw"], d["Zq"], 0.0],
                      f[0], f[1], [0.0, 0.0, 0.0, 1.0]])
        dd = np.vstack([np.zeros((2, 3)), g[0], g[1], g[0], g[1], np.zeros((1, 3))])
        return LON_OUTPUTS, c, dd

    def lateral_outputs(self) -> tuple[tuple[str, ...], NDArray[np.float64], NDArray[np.float64]]:
        """Output matrices (names, C (6x4), D (6x3)) of Eq. 8 for p, r, ay, beta, phi, vdot.
        Units: rad/s, ft/s^2, beta rad (``v/Vtot``), phi rad."""
        d = self.lateral
        f, g = self.lateral_matrices()
        c = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0],
                      [d["Yv"], d["Yp"], d["Yr"], 0.0], [1.0 / d["Vtot"], 0.0, 0.0, 0.0],
                      [0.0, 0.0, 0.0, 1.0], f[0]])
        dd = np.vstack([np.zeros((2, 3)), g[0], np.zeros((2, 3)), g[0]])
        return LAT_OUTPUTS, c, dd

    def modes(self) -> tuple[Mode, ...]:
        """Modes of the 4-state Eq. 7 and Eq. 8 models, named by
        :func:`flightid.linear.modes.name_modes` (longitudinal first)."""
        return (name_modes(None, "longitudinal", matrix=self.longitudinal_matrices()[0])
                + name_modes(None, "lateral", matrix=self.lateral_matrices()[0]))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: trim, Eq. 7/8 derivatives, modes (name, the upper root of a pair
        ``eigenvalue_real``/``eigenvalue_imag`` in rad/s, ``damping`` zeta, ``frequency_radps``
        omega; a real root has damping -sign(lambda) and frequency |lambda|)."""
        return {
            "trim": self.trim.to_dict(),
            "longitudinal": {k: float(v) for k, v in self.longitudinal.items()},
            "lateral": {k: float(v) for k, v in self.lateral.items()},
            "modes": [{"name": m.name, "eigenvalue_real": float(m.roots[0].real),
                       "eigenvalue_imag": float(m.roots[0].imag), "damping": float(m.zeta),
                       "frequency_radps": float(m.omega_radps)} for m in self.modes()],
        }


def air_angles(vel_air_ftps: Any) -> tuple[Any, Any, Any]:
    """Airspeed (ft/s), alpha = atan(w/u) and beta = atan(v/sqrt(u^2 + w^2)) (= asin(v/V)), rad,
    of an air-relative body velocity (...,3); complex-step safe."""
    u, v, w = vel_air_ftps[..., 0], vel_air_ftps[..., 1], vel_air_ftps[..., 2]
    return np.sqrt(u * u + v * v + w * w), np.arctan(w / u), np.arctan(v / np.sqrt(u * u + w * w))


class _Evaluation(NamedTuple):
    force_lbf: Any
    moment_ftlbf: Any
    coefficients: AeroCoefficients
    thrust_command_lbf: Any


class Airframe:
    """The nonlinear truth airframe: a loading, the geometry and the aerodynamic model.

    Everything is vectorized over a leading batch dimension and complex-step safe.
    """

    def __init__(self, loading: Loading = HEAVY, geometry: Geometry = F16_GEOMETRY,
                 aero: AeroParams = AeroParams()) -> None:
        self.loading = loading
        self.geometry = geometry
        self.aero = aero
        self.mass_slug = loading.mass_slug
        self.inertia_slugft2 = loading.inertia_slugft2
        # Body-axis vectors from the cg (ft): x forward (station grows aft), z down (water line up).
        self.r_ref_ft = np.array([(loading.xcg_in - geometry.xref_in) / 12.0, 0.0,
                                  (loading.zcg_in - geometry.zref_in) / 12.0])
        self.r_thrust_ft = np.array([self.r_ref_ft[0], 0.0,
                                     (loading.zcg_in - aero.thrust_z_in) / 12.0])
        self._inertia_inv = np.linalg.inv(self.inertia_slugft2)
        self._ref_offset = bool(np.any(self.r_ref_ft != 0.0))

    @classmethod
    def stacked(cls, airframes: list[Airframe] | tuple[Airframe, ...]) -> Airframe:
        """One airframe for a batch of records with different loadings (same geometry and
        aerodynamics): mass, inertia and cg vectors become per-record arrays along the leading
        batch axis, so :meth:`state_derivative`, :meth:`forces_moments` and :meth:`outputs` take
        states of shape (len(airframes), 14) and give each record its own loading's dynamics in
        one call. ``loading`` is the tuple of loadings; :meth:`trim` needs a single loading."""
        if not airframes:
            raise FlightIdError("bad_shape", "stacked() needs at least one airframe",
                                field="airframes")
        first = airframes[0]
        if any(a.geometry != first.geometry or a.aero != first.aero for a in airframes):
            raise FlightIdError("bad_shape", "stacked airframes must share geometry and "
                                "aerodynamics", field="airframes")
        out = cls.__new__(cls)
        out.loading = tuple(a.loading for a in airframes)  # type: ignore[assignment]
        out.geometry, out.aero = first.geometry, first.aero
        # stacked: one mass per airframe where a single airframe has a float
        out.mass_slug = np.array([a.mass_slug for a in airframes])  # type: ignore[assignment]
        out.inertia_slugft2 = np.array([a.inertia_slugft2 for a in airframes])
        out._inertia_inv = np.array([a._inertia_inv for a in airframes])
        out.r_ref_ft = np.array([a.r_ref_ft for a in airframes])
        out.r_thrust_ft = np.array([a.r_thrust_ft for a in airframes])
        out._ref_offset = bool(np.any(out.r_ref_ft != 0.0))
        return out

    # --- dynamics ---------------------------------------------------------------------------
    def _evaluate(self, x: Any, controls: Any, wind_ftps: Any, wind_rates_radps: Any
                  ) -> _Evaluation:
        """Air data, aerodynamic coefficients, force and moment at the cg, in one pass.

        The aerodynamics see the air velocity at the aerodynamic reference point,
        ``v - v_wind + (omega - omega_wind) x r_ref``, so they belong to the airframe and do not
        change when the cg moves (only the moment transfer and the inertia do). Written component
        by component (few numpy calls: the batch simulation's cost is per call, not per record).
        """
        x, controls = np.asarray(x), np.asarray(controls)
        if x.shape[-1:] != (14,) or controls.shape[-1:] != (6,):
            raise FlightIdError("bad_shape", f"airframe states must end in 14 entries {STATE_NAMES}"
                                f" and controls in 6 {CONTROL_NAMES}, got shapes {x.shape} and "
                                f"{controls.shape}", field="x")
        u, v, w, p, q, r = (x[..., i] for i in range(6))
        if wind_ftps is not None:
            wind = np.asarray(wind_ftps)
            u, v, w = u - wind[..., 0], v - wind[..., 1], w - wind[..., 2]
        if wind_rates_radps is not None:
            wr = np.asarray(wind_rates_radps)
            p, q, r = p - wr[..., 0], q - wr[..., 1], r - wr[..., 2]
        rx, ry, rz = (self.r_ref_ft[..., k] for k in range(3))
        if self._ref_offset:  # v + omega x r_ref
            u, v, w = u + (q * rz - r * ry), v + (r * rx - p * rz), w + (p * ry - q * rx)
        uw2 = u * u + w * w
        vt = np.sqrt(uw2 + v * v)
        alpha, beta = np.arctan(w / u), np.arctan(v / np.sqrt(uw2))
        atm = isa(x[..., 11])
        mach = vt / atm.speed_of_sound_ftps
        g = self.geometry
        half_b, half_c = 0.5 * g.span_ft / vt, 0.5 * g.chord_ft / vt
        c = aero_coefficients(alpha, beta, mach, p * half_b, q * half_c, r * half_b,
                              controls[..., 0], controls[..., 1], controls[..., 2],
                              controls[..., 3], controls[..., 4], self.aero)
        qs = 0.5 * g.wing_area_ft2 * atm.density_slugft3 * vt * vt
        fx, fy, fz = qs * c.CX, qs * c.CY, qs * c.CZ
        thrust = x[..., 12]
        # M_cg = M_ref + r_ref x F_aero + r_thrust x (T, 0, 0)
        ty, tz = self.r_thrust_ft[..., 1], self.r_thrust_ft[..., 2]
        moment = np.stack([qs * (g.span_ft * c.Cl) + (ry * fz - rz * fy),
                           qs * (g.chord_ft * c.Cm) + (rz * fx - rx * fz) + tz * thrust,
                           qs * (g.span_ft * c.Cn) + (rx * fy - ry * fx) - ty * thrust], axis=-1)
        force = np.stack([fx + thrust, fy, fz], axis=-1)
        t_cmd = controls[..., 5] * thrust_gain_lbf_per_deg(mach, atm.density_slugft3, self.aero)
        return _Evaluation(force, moment, c, t_cmd)

    def aero_coefficients(self, x: Any, controls: Any, wind_ftps: Any = None,
                          wind_rates_radps: Any = None) -> AeroCoefficients:
        """The aerodynamic coefficients at states ``x`` (...,14) and ``controls`` (...,6)."""
        return self._evaluate(x, controls, wind_ftps, wind_rates_radps).coefficients

    def forces_moments(self, x: Any, controls: Any, wind_ftps: Any = None,
                       wind_rates_radps: Any = None) -> tuple[Any, Any]:
        """Aerodynamic + thrust force (lbf, body axes, (...,3)) and moment about the cg (ft*lbf,
        (...,3)); no gravity. Aero from air-relative velocity and rates (wind in body axes)."""
        e = self._evaluate(x, controls, wind_ftps, wind_rates_radps)
        return e.force_lbf, e.moment_ftlbf

    def thrust_command_lbf(self, throttle_deg: Any, vtas_ftps: Any, alt_ft: Any) -> Any:
        """Steady thrust (lbf) of a throttle setting (deg) at a true airspeed and altitude."""
        atm = isa(alt_ft)
        return np.asarray(throttle_deg) * thrust_gain_lbf_per_deg(
            np.asarray(vtas_ftps) / atm.speed_of_sound_ftps, atm.density_slugft3, self.aero)

    def _derivative(self, x: Any, e: _Evaluation) -> Any:
        rb = rigid_body_derivative(x[..., :12], e.force_lbf, e.moment_ftlbf, self.mass_slug,
                                   self.inertia_slugft2, inertia_inv=self._inertia_inv)
        wt, zt = self.aero.omega_T_radps, self.aero.zeta_T
        out = np.empty(rb.shape[:-1] + (14,), dtype=np.result_type(rb, e.thrust_command_lbf))
        out[..., :12] = rb
        out[..., 12] = x[..., 13]
        out[..., 13] = wt * wt * (e.thrust_command_lbf - x[..., 12]) - 2.0 * zt * wt * x[..., 13]
        return out

    def state_derivative(self, x: Any, controls: Any, wind_ftps: Any = None,
                         wind_rates_radps: Any = None) -> Any:
        """dx/dt (...,14): rigid body (docs/method.md §11.4) plus the engine lag of Eq. 9,
        ``thrust'' = omega_T^2 (T_cmd - thrust) - 2 zeta_T omega_T thrust'``, with
        ``T_cmd = dthrt * gain(Mach, density)`` (air-relative Mach)."""
        x = np.asarray(x)
        return self._derivative(x, self._evaluate(x, controls, wind_ftps, wind_rates_radps))

    def outputs(self, x: Any, controls: Any, wind_ftps: Any = None,
                wind_rates_radps: Any = None) -> dict[str, Any]:
        """Truth signals in record units: alpha, beta (deg), vtas (ft/s), mach, qbar (lbf/ft^2)
        of the air-relative velocity at the cg; h (ft), phi/theta/psi (deg), p/q/r (deg/s),
        pdot/qdot/rdot (deg/s^2), ax/ay/az (ft/s^2, specific force at the cg, body axes:
        az ~ -32.2 in level flight), u/v/w (ft/s), udot/vdot/wdot (ft/s^2), dT (thrust, lbf),
        dlef (deg)."""
        x = np.asarray(x)
        e = self._evaluate(x, controls, wind_ftps, wind_rates_radps)
        xdot = self._derivative(x, e)
        acc = e.force_lbf / np.asarray(self.mass_slug)[..., None]
        vel = x[..., 0:3] if wind_ftps is None else x[..., 0:3] - np.asarray(wind_ftps)
        vt, alpha, beta = air_angles(vel)
        atm = isa(x[..., 11])
        out = {"alpha": alpha / DEG, "beta": beta / DEG, "vtas": vt,
               "mach": vt / atm.speed_of_sound_ftps, "qbar": 0.5 * atm.density_slugft3 * vt * vt,
               "h": x[..., 11], "dT": x[..., 12], "dlef": e.coefficients.dlef_deg}
        for i, name in enumerate(("phi", "theta", "psi")):
            out[name] = x[..., 6 + i] / DEG
        for i, name in enumerate(("p", "q", "r")):
            out[name] = x[..., 3 + i] / DEG
            out[name + "dot"] = xdot[..., 3 + i] / DEG
        for i, name in enumerate(("u", "v", "w")):
            out[name] = x[..., i]
            out[name + "dot"] = xdot[..., i]
            out["a" + "xyz"[i]] = acc[..., i]
        return out

    def acceleration_at(self, x: Any, controls: Any, r_sensor_ft: Any, wind_ftps: Any = None,
                        wind_rates_radps: Any = None) -> Any:
        """Specific force (ft/s^2, body axes, (...,3)) at a sensor ``r_sensor_ft`` (body axes, ft
        from the cg: x forward, y right, z down): ``a_s = a_cg + wdot x r + w x (w x r)``."""
        x = np.asarray(x)
        e = self._evaluate(x, controls, wind_ftps, wind_rates_radps)
        xdot = self._derivative(x, e)
        return acceleration_at_point(e.force_lbf / np.asarray(self.mass_slug)[..., None], x[..., 3:6], xdot[..., 3:6],
                                     r_sensor_ft)

    # --- trim -------------------------------------------------------------------------------
    def _trim_point(self, z: Any, alt_ft: float, vtas: float, gamma_rad: Any, throttle: Any,
                    df_deg: float, fixed_throttle: bool) -> tuple[Any, Any]:
        """States and controls of a wings-level trim candidate ``z``."""
        if fixed_throttle:
            alpha, de, gamma_rad = z[0], z[1], z[2]
        else:
            alpha, de, thrust = z[0], z[1], z[2]
        x = np.zeros(14, dtype=np.result_type(z, float))
        x[0], x[2] = vtas * np.cos(alpha), vtas * np.sin(alpha)
        x[7], x[11] = alpha + gamma_rad, alt_ft
        if fixed_throttle:
            x[12] = self.thrust_command_lbf(throttle, vtas, alt_ft)
            dthrt = throttle + 0.0 * alpha
        else:
            x[12] = thrust
            dthrt = thrust / self.thrust_command_lbf(1.0, vtas, alt_ft)
        u = np.zeros(6, dtype=x.dtype)
        u[0], u[1], u[5] = de, df_deg, dthrt
        return x, u

    def trim(self, alt_ft: float, kias: float | None = None, *, vtas_ftps: float | None = None,
             gamma_deg: float = 0.0, throttle_deg: float | None = None,
             df_deg: float = 0.0) -> AirframeTrim:
        """Wings-level, zero-sideslip trim at ``alt_ft`` and ``kias`` (or ``vtas_ftps``).

        Default: flight-path angle ``gamma_deg`` given (level), solve alpha, de and thrust
        (throttle). With ``throttle_deg`` given (fixed): solve alpha, de and gamma instead (the
        stabilized points of the LSS test, docs/method.md §10). df, da, dh, dr are held at
        ``df_deg``, 0, 0, 0. Least squares, then Newton steps with the complex-step Jacobian;
        raises FlightIdError ``trim_failed`` if the accelerations do not vanish (< 1e-6).
        """
        if not isinstance(self.loading, Loading):
            raise FlightIdError("bad_trim_request", "a stacked airframe has no single loading "
                                "to trim", field="loading")
        if (kias is None) == (vtas_ftps is None):
            raise FlightIdError("bad_trim_request", "give exactly one of kias and vtas_ftps",
                                field="kias")
        if not (-2000.0 <= alt_ft <= 50000.0):
            raise FlightIdError("bad_trim_request", f"altitude {alt_ft} ft outside the ISA "
                                "range -2,000..50,000 ft", field="alt_ft")
        vtas = float(kias_to_vtas(kias, alt_ft)) if vtas_ftps is None else float(vtas_ftps)
        if not vtas > 0.0:
            raise FlightIdError("bad_trim_request", f"airspeed must be positive, got {vtas}",
                                field="kias" if kias is not None else "vtas_ftps")
        mach0 = vtas / float(isa(alt_ft).speed_of_sound_ftps)
        if not mach0 < MACH_MAX:
            raise FlightIdError("trim_failed", f"Mach {mach0:.3f} at {alt_ft:.0f} ft is outside "
                                f"the subsonic model envelope (Mach < {MACH_MAX})", field="kias")
        fixed = throttle_deg is not None
        gamma0 = gamma_deg * DEG
        rows = [0, 2, 4]

        def residual(z: Any) -> Any:
            x, u = self._trim_point(z, alt_ft, vtas, gamma0, throttle_deg, df_deg, fixed)
            return self.state_derivative(x, u)[rows]

        atm = isa(alt_ft)
        qs = 0.5 * float(atm.density_slugft3) * vtas**2 * self.geometry.wing_area_ft2
        cl_needed = self.loading.weight_lb / qs
        alpha_guess = (cl_needed - self.aero.CL0) / (self.aero.CL_alpha0 * 1.2)
        z0 = np.array([alpha_guess, 0.0, 0.0 if fixed else 0.15 * cl_needed * qs])
        scale = np.array([0.1, 5.0, 0.05 if fixed else 5000.0])
        sol = least_squares(lambda s: residual(s * scale), z0 / scale, xtol=1e-15, ftol=1e-15,
                            gtol=1e-15, max_nfev=2000)
        z = sol.x * scale
        for _ in range(8):
            r = residual(z)
            if np.max(np.abs(r)) < 1e-12:
                break
            h = 1e-30
            jac = np.array([residual(z + 1j * h * e).imag / h for e in np.eye(3)]).T
            z = z - np.linalg.solve(jac, r)
        x0, u0 = self._trim_point(z, alt_ft, vtas, gamma0, throttle_deg, df_deg, fixed)
        x0, u0 = np.real(x0).astype(float), np.real(u0).astype(float)
        xdot = self.state_derivative(x0, u0)
        res = float(np.max(np.abs(np.delete(xdot, [6, 8, 9, 10, 11]))))  # accelerations only
        if not res < 1e-6:
            raise FlightIdError("trim_failed", f"no trim at {alt_ft:.0f} ft, {vtas:.1f} ft/s "
                                f"(residual {res:.3g})", field="kias")
        alpha = float(np.arctan(x0[2] / x0[0]))
        gamma = float(x0[7] - alpha)
        return AirframeTrim(alt_ft=float(alt_ft), kias=float(vtas_to_kias(vtas, alt_ft)),
                    vtas_ftps=vtas, mach=float(vtas / atm.speed_of_sound_ftps),
                    qbar_psf=qs / self.geometry.wing_area_ft2, alpha_deg=alpha / DEG,
                    theta_deg=float(x0[7]) / DEG, gamma_deg=gamma / DEG, de_deg=float(u0[0]),
                    df_deg=float(u0[1]), da_deg=0.0, dh_deg=0.0, dr_deg=0.0,
                    throttle_deg=float(u0[5]), thrust_lbf=float(x0[12]), u0_ftps=float(x0[0]),
                    w0_ftps=float(x0[2]), loading=self.loading, x0=x0, controls0=u0,
                    residual_max=res)

    # --- linearization ----------------------------------------------------------------------
    def jacobians(self, x0: Any, u0: Any, step: float | None = None,
                  method: str = "central") -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(A, B) = (df/dx, df/du) of :meth:`state_derivative` at ``x0`` (14), ``u0`` (6).

        ``method="central"``: central differences with steps ``step`` (default 1e-5) times a
        per-variable scale (1000 ft/s, 1 rad/s, 1 rad, 10^4 ft or lbf, 10 deg), one batched call.
        ``method="complex"``: complex step (default 1e-20 times the scale), exact to rounding.
        """
        x0, u0 = np.asarray(x0, dtype=float), np.asarray(u0, dtype=float)
        n, m = x0.size, u0.size
        scales = np.concatenate([_STATE_SCALE, _CONTROL_SCALE])
        if method == "central":
            h = (1e-5 if step is None else step) * scales
            pert = np.diag(h)
            xs = np.concatenate([x0 + pert[:, :n], x0 - pert[:, :n]])
            us = np.concatenate([u0 + pert[:, n:], u0 - pert[:, n:]])
            f = self.state_derivative(xs, us)
            jac = (f[: n + m] - f[n + m:]).T / (2.0 * h)
        elif method == "complex":
            h = (1e-20 if step is None else step) * scales
            pert = 1j * np.diag(h)
            f = self.state_derivative(x0 + pert[:, :n], u0 + pert[:, n:])
            jac = f.imag.T / h
        else:
            raise FlightIdError("bad_method", f"unknown linearization method {method!r} "
                                "(central or complex)", field="method")
        return jac[:, :n], jac[:, n:]

    def linearize(self, trim: AirframeTrim, step: float | None = None,
                  method: str = "central") -> LinearAirframe:
        """Exact linearization about ``trim`` in the forms of Eqs. 7 and 8 (see
        :class:`LinearAirframe`)."""
        a, b = self.jacobians(trim.x0, trim.controls0, step, method)
        it = _IX["thrust"]
        a_rigid = a[:12, :12].copy()
        b_rigid = np.column_stack([b[:12, _IU["de"]], b[:12, _IU["df"]], a[:12, it],
                                   b[:12, _IU["da"]], b[:12, _IU["dh"]], b[:12, _IU["dr"]]])
        u0, w0 = trim.u0_ftps, trim.w0_ftps
        theta0 = trim.theta_deg * DEG
        kin = {"U0": u0, "W0": w0, "Theta0": theta0, "g": G_FTPS2}

        def d(row: str, col: str) -> float:
            j = RIGID_INPUT_NAMES.index(col) if col in RIGID_INPUT_NAMES else None
            return float(b_rigid[_IX[row], j] if j is not None else a_rigid[_IX[row], _IX[col]])

        lon = {"Xu": d("u", "u"), "Xw": d("u", "w"), "Xq": d("u", "q") + w0,
               "Zu": d("w", "u"), "Zw": d("w", "w"), "Zq": d("w", "q") - u0,
               "Mu": d("q", "u"), "Mw": d("q", "w"), "Mq": d("q", "q")}
        lat = {"Yv": d("v", "v"), "Yp": d("v", "p") - w0, "Yr": d("v", "r") + u0,
               "Lv": d("p", "v"), "Lp": d("p", "p"), "Lr": d("p", "r"),
               "Nv": d("r", "v"), "Np": d("r", "p"), "Nr": d("r", "r")}
        for axis, row in (("X", "u"), ("Z", "w"), ("M", "q")):
            for inp, col in (("de", "de"), ("df", "df"), ("dt", "dT")):
                lon[axis + inp] = d(row, col)
        for axis, row in (("Y", "v"), ("L", "p"), ("N", "r")):
            for inp in ("da", "dh", "dr"):
                lat[axis + inp] = d(row, inp)
        lon.update(kin)
        lat.update(kin)
        lat["Vtot"] = trim.vtas_ftps
        return LinearAirframe(trim=trim, A=a, B=b, A_rigid=a_rigid, B_rigid=b_rigid,
                              longitudinal=lon, lateral=lat)
