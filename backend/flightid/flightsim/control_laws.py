"""A VSS-like flight control system for the synthetic F-16 (always engaged: the airframe is
unstable at speed). Section II.C and Fig. 8 of the paper; sign conventions of
:mod:`flightid.conventions`.

Structure (all angles deg, rates deg/s, stick in):

* pitch (to the symmetric tail ``de``): alpha and pitch-rate feedback plus stick gearing,
  ``de = de0 + K_alpha (alpha_f - alpha_f0) + K_q q + K_theta (theta - theta0) - K_lon dlon
  + de_inj`` (stick aft = dlon > 0 -> trailing edge up -> nose up). The weak attitude term damps
  the phugoid so that records stay near trim without a pilot loop. The symmetric flaperon is not driven by
  the pitch loop: ``df = df0 + df_inj`` (an automated-sweep injection outside the loop).
* roll (asymmetric flaperon ``da``, ganged share to the asymmetric tail ``dh``): roll-rate command,
  ``p_cmd = K_lat dlat - K_phi phi`` (a weak bank-angle hold against the spiral),
  ``da = K_p (p - p_cmd)``, ``dh = dh_share da + dh_inj`` (Lda < 0, so
  da < 0 rolls right).
* yaw (rudder ``dr``): beta feedback, yaw-rate washout ``s/(s + 1/tau_wo)`` and pedal,
  ``dr = -K_beta beta_f + K_r r_wo - K_ped dped (+ K_ari da if the ARI is on; off by default, as
  in the paper)``. The K_beta path makes ``dr`` coherent with ``da`` during roll sweeps (Fig. 10).

``alpha_f``, ``beta_f`` are the vane signals after the sensor filter of Eq. 4 (first-order Pade,
tau ~ 45 ms): the filtered angles are fed back and logged. The law runs at ``frame_rate_hz`` with
a transport delay of ``transport_delay_frames`` frames; commands go to first-order actuators with
rate and position limits. Throttle is not part of the law (held by the pilot).

Gains are scheduled with dynamic pressure: :func:`design_gains` places the closed-loop modes of
the Eq. 7/8 linear airframe augmented with actuators, vane filters, washout and a first-order Pade
model of the frame delay (1.5 frames: transport delay plus half a frame of zero-order hold);
:func:`closed_loop` is that augmented linear model, used for the stability checks and for sizing
the maneuver amplitudes.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

import numpy as np
import scipy.optimize
from numpy.typing import NDArray

from flightid.conventions import DEG, G_FTPS2
from flightid.errors import FlightIdError

SURFACES: tuple[str, ...] = ("de", "df", "da", "dh", "dr")
"""Surface order of every surface array (deg)."""
REFERENCES: tuple[str, ...] = ("dlon", "dlat", "dped", "de_inj", "df_inj", "dh_inj")
"""Inputs outside the loop (pilot in, injections deg): the JIO references."""
PLANT_STATES: tuple[str, ...] = ("u", "w", "q", "theta", "v", "p", "r", "phi")
"""States of the Eq. 7/8 linear airframe (ft/s, rad/s, rad)."""


@dataclass(frozen=True)
class FcsConfig:
    """Fixed structure of the FCS (not scheduled).

    ``actuator_bandwidth_radps``, ``rate_limit_degps``, ``position_limit_deg`` are per surface in
    ``SURFACES`` order; ``tau_alpha_s``/``tau_beta_s`` are the Eq. 4 Pade time constants of the
    vane filters (s); ``washout_tau_s`` the yaw-rate washout time constant (s).
    """

    frame_rate_hz: float = 64.0
    transport_delay_frames: int = 1
    tau_alpha_s: float = 0.045
    tau_beta_s: float = 0.045
    actuator_bandwidth_radps: tuple[float, ...] = (20.2, 20.2, 20.2, 20.2, 20.2)
    rate_limit_degps: tuple[float, ...] = (60.0, 60.0, 60.0, 60.0, 120.0)
    position_limit_deg: tuple[float, ...] = (25.0, 20.0, 20.0, 10.0, 30.0)
    washout_tau_s: float = 1.0
    dh_share: float = 0.3
    ari_enabled: bool = False

    @property
    def frame_s(self) -> float:
        return 1.0 / self.frame_rate_hz

    @property
    def loop_delay_s(self) -> float:
        """Effective computational delay: transport delay plus half a frame of hold (s)."""
        return (self.transport_delay_frames + 0.5) / self.frame_rate_hz


@dataclass(frozen=True)
class FcsGains:
    """Gains at one flight condition (fields may also be arrays, one value per record).

    K_alpha deg/deg, K_q deg/(deg/s), K_theta deg/deg, K_lon deg/in, K_p deg/(deg/s),
    K_phi (deg/s)/deg, K_lat (deg/s)/in, K_beta deg/deg, K_r deg/(deg/s), K_ped deg/in,
    K_ari deg/deg.
    """

    K_alpha: Any
    K_q: Any
    K_theta: Any
    K_lon: Any
    K_p: Any
    K_phi: Any
    K_lat: Any
    K_beta: Any
    K_r: Any
    K_ped: Any
    K_ari: Any = 0.0

    def as_dict(self) -> dict[str, Any]:
        return {k: (np.asarray(v).tolist()) for k, v in asdict(self).items()}


GAIN_NAMES: tuple[str, ...] = tuple(f.name for f in fields(FcsGains))


@dataclass(frozen=True)
class DesignTargets:
    """Closed-loop targets of :func:`design_gains`.

    Short period and phugoid: frequency (rad/s) and damping; roll mode: ``roll_speedup`` times
    the bare roll damping ``Lp``; spiral: time constant (s); Dutch roll: damping and frequency as a multiple of the bare airframe's (the
    beta feedback adds directional stiffness at every speed, which is what couples ``dr`` to
    ``da`` in roll sweeps); responses at 0.5 rad/s per unit input: alpha (deg) per inch of aft
    stick, roll rate (deg/s) per inch, beta (deg) per inch of pedal. ``regularization`` weighs
    the log-distance of the refined gains from the analytic first guesses.
    """

    omega_sp_radps: float = 3.0
    zeta_sp: float = 0.7
    omega_ph_radps: float = 0.1
    zeta_ph: float = 0.5
    roll_speedup: float = 1.6
    tau_spiral_s: float = 8.0
    zeta_dr: float = 0.45
    omega_dr_ratio: float = 1.3
    alpha_per_in: float = 1.0
    p_per_in: float = 20.0
    beta_per_in: float = 1.0
    regularization: float = 0.1


# ---------------------------------------------------------------------------- linear models
def plant_matrices(longitudinal: Mapping[str, float], lateral: Mapping[str, float]
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Eq. 7/8 linear airframe, states ``PLANT_STATES``, inputs ``SURFACES`` (deg).

    ``longitudinal`` holds Xu..Mdf and U0, W0 (ft/s), Theta0 (rad); ``lateral`` Yv..Ndr (L and N
    are the inertia-coupled derivatives). Thrust is held, so the thrust column is left out.
    """
    lo, la = longitudinal, lateral
    U0, W0, th0 = lo["U0"], lo["W0"], lo["Theta0"]
    g = G_FTPS2
    A = np.zeros((8, 8))
    B = np.zeros((8, 5))
    A[0, :4] = [lo["Xu"], lo["Xw"], lo["Xq"] - W0, -g * np.cos(th0)]
    A[1, :4] = [lo["Zu"], lo["Zw"], lo["Zq"] + U0, -g * np.sin(th0)]
    A[2, :4] = [lo["Mu"], lo["Mw"], lo["Mq"], 0.0]
    A[3, 2] = 1.0
    A[4, 4:] = [la["Yv"], la["Yp"] + W0, la["Yr"] - U0, g * np.cos(th0)]
    A[5, 4:] = [la["Lv"], la["Lp"], la["Lr"], 0.0]
    A[6, 4:] = [la["Nv"], la["Np"], la["Nr"], 0.0]
    A[7, 4:] = [0.0, 1.0, np.tan(th0), 0.0]
    for i, ax in enumerate("XZM"):
        B[i, 0], B[i, 1] = lo[f"{ax}de"], lo[f"{ax}df"]
    for i, ax in enumerate("YLN"):
        B[4 + i, 2], B[4 + i, 3], B[4 + i, 4] = la[f"{ax}da"], la[f"{ax}dh"], la[f"{ax}dr"]
    return A, B


@dataclass(frozen=True)
class ClosedLoop:
    """Linear closed loop ``x' = A x + B r``, ``y = C x + D r`` (references ``REFERENCES``).

    States: the plant (``PLANT_STATES``), actuator positions (deg), delay Pade states, the two
    vane-filter states, the washout state. Outputs ``outputs`` in record units (deg, deg/s).
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    states: tuple[str, ...]
    outputs: tuple[str, ...]
    inputs: tuple[str, ...] = REFERENCES

    def eigenvalues(self) -> NDArray[np.inexact[Any]]:
        """Closed-loop eigenvalues (rad/s): a real array when every root is real."""
        return np.linalg.eigvals(self.A)

    def frequency_response(self, freq_radps: NDArray[np.float64], output: str, input: str
                           ) -> NDArray[np.complex128]:
        """Output/input response at ``freq_radps`` (rad/s)."""
        i, j = self.outputs.index(output), self.inputs.index(input)
        n = self.A.shape[0]
        return np.array([self.C[i] @ np.linalg.solve(1j * w * np.eye(n) - self.A, self.B[:, j])
                         + self.D[i, j] for w in np.atleast_1d(freq_radps)])

    def dc_gain(self, output: str, input: str) -> float:
        i, j = self.outputs.index(output), self.inputs.index(input)
        return float(self.D[i, j] - self.C[i] @ np.linalg.solve(self.A, self.B[:, j]))


CL_OUTPUTS: tuple[str, ...] = ("alpha", "q", "theta", "beta", "p", "r", "phi", "u") + SURFACES


def closed_loop(longitudinal: Mapping[str, float], lateral: Mapping[str, float],
                gains: FcsGains, config: FcsConfig = FcsConfig(),
                alpha_scale: float = 1.0) -> ClosedLoop:
    """The FCS closed around the Eq. 7/8 airframe, actuators, vane filters, washout and the
    frame delay (first-order Pade of ``config.loop_delay_s`` on each command); rate and position
    limits are not in the linear model. ``alpha_scale`` is the vane scale factor."""
    Ap, Bp = plant_matrices(longitudinal, lateral)
    U0, W0 = longitudinal["U0"], longitudinal["W0"]
    V0 = float(np.hypot(U0, W0))
    na, nd = 5, 5
    ip, ia, idl, ifl, iw = 0, 8, 13, 18, 20
    n = 21
    # sensed vector s = [alpha_f, q, p, beta_f, r_wo, theta, phi] = Cs x  (deg, deg/s)
    Cs = np.zeros((7, n))
    alpha_deg = np.zeros(n)
    alpha_deg[ip + 1] = alpha_scale / U0 / DEG
    beta_deg = np.zeros(n)
    beta_deg[ip + 4] = 1.0 / V0 / DEG
    Cs[0] = -alpha_deg
    Cs[0, ifl] += 2.0
    Cs[1, ip + 2] = 1.0 / DEG
    Cs[2, ip + 5] = 1.0 / DEG
    Cs[3] = -beta_deg
    Cs[3, ifl + 1] += 2.0
    Cs[4, ip + 6] = 1.0 / DEG
    Cs[4, iw] = -1.0
    Cs[5, ip + 3] = 1.0 / DEG
    Cs[6, ip + 7] = 1.0 / DEG
    # commands c = Kc s + Kr r  (deg), SURFACES order
    g = gains
    Kc = np.zeros((5, 7))
    Kr = np.zeros((5, len(REFERENCES)))
    Kc[0, 0], Kc[0, 1], Kc[0, 5] = g.K_alpha, g.K_q, g.K_theta
    Kr[0, 0], Kr[0, 3] = -g.K_lon, 1.0
    Kr[1, 4] = 1.0
    Kc[2, 2], Kc[2, 6] = g.K_p, g.K_p * g.K_phi
    Kr[2, 1] = -g.K_p * g.K_lat
    Kc[3] = config.dh_share * Kc[2]
    Kr[3] = config.dh_share * Kr[2]
    Kr[3, 5] = 1.0
    Kc[4, 3], Kc[4, 4] = -g.K_beta, g.K_r
    Kr[4, 2] = -g.K_ped
    if config.ari_enabled:
        Kc[4] += g.K_ari * Kc[2]
        Kr[4] += g.K_ari * Kr[2]
    Cc, Dc = Kc @ Cs, Kr
    A = np.zeros((n, n))
    B = np.zeros((n, len(REFERENCES)))
    w_act = np.diag(config.actuator_bandwidth_radps)
    A[ip:ip + 8, ia:ia + na] = Bp
    A[ip:ip + 8, ip:ip + 8] += Ap
    a_d = 2.0 / config.loop_delay_s
    # delayed command c_del = 2 xd - c ; xd' = a_d (c - xd)
    A[idl:idl + nd] += a_d * Cc
    A[idl:idl + nd, idl:idl + nd] -= a_d * np.eye(nd)
    B[idl:idl + nd] += a_d * Dc
    A[ia:ia + na] += w_act @ (-Cc)
    A[ia:ia + na, idl:idl + nd] += 2.0 * w_act
    A[ia:ia + na, ia:ia + na] -= w_act
    B[ia:ia + na] += w_act @ (-Dc)
    for k, (sig, tau) in enumerate(((alpha_deg, config.tau_alpha_s), (beta_deg, config.tau_beta_s))):
        A[ifl + k] += (2.0 / tau) * sig
        A[ifl + k, ifl + k] -= 2.0 / tau
    A[iw, ip + 6] = 1.0 / DEG / config.washout_tau_s
    A[iw, iw] = -1.0 / config.washout_tau_s
    # outputs
    rows = {
        "alpha": Cs[0], "q": Cs[1], "p": Cs[2], "beta": Cs[3],
        "theta": np.eye(n)[ip + 3] / DEG, "r": np.eye(n)[ip + 6] / DEG,
        "phi": np.eye(n)[ip + 7] / DEG, "u": np.eye(n)[ip + 0],
    }
    for k, s in enumerate(SURFACES):
        rows[s] = np.eye(n)[ia + k]
    C = np.array([rows[o] for o in CL_OUTPUTS])
    D = np.zeros((len(CL_OUTPUTS), len(REFERENCES)))
    states = (PLANT_STATES + tuple(f"act_{s}" for s in SURFACES)
              + tuple(f"delay_{s}" for s in SURFACES) + ("filt_alpha", "filt_beta", "washout_r"))
    return ClosedLoop(A, B, C, D, states, CL_OUTPUTS)


# ---------------------------------------------------------------------------- design
def _poles(zeta: float, omega: float) -> complex:
    return complex(-zeta * omega, omega * np.sqrt(max(1.0 - zeta * zeta, 0.0)))


def first_guess(longitudinal: Mapping[str, float], lateral: Mapping[str, float],
                config: FcsConfig = FcsConfig(), targets: DesignTargets = DesignTargets()
                ) -> FcsGains:
    """Analytic gains from the short-period, roll and Dutch-roll approximations (no actuator,
    filter or delay dynamics): e.g. ``Mq + Mde K_q/DEG = -2 zeta w - Zw`` and
    ``Mw U0 + Mde K_alpha/DEG = Zw (Mq + Mde K_q/DEG) - w^2`` for the short period; roll mode
    ``Lp + Lda' K_p/DEG = roll_speedup Lp`` with ``Lda' = Lda + dh_share Ldh``; Dutch roll
    ``Nv V - Ndr K_beta/DEG = (ratio w_dr)^2`` and ``Nr + Ndr K_r/DEG = -2 zeta w - Yv``. Gains
    that come out negative are floored at small positive values."""
    lo, la = longitudinal, lateral
    w, z = targets.omega_sp_radps, targets.zeta_sp
    mq_cl = -2.0 * z * w - lo["Zw"]
    ma_cl = lo["Zw"] * mq_cl - w * w
    K_q = (mq_cl - lo["Mq"]) * DEG / lo["Mde"]
    K_alpha = (ma_cl - lo["Mw"] * lo["U0"]) * DEG / lo["Mde"]
    lda = la["Lda"] + config.dh_share * la["Ldh"]
    K_p = (targets.roll_speedup - 1.0) * la["Lp"] * DEG / lda
    roll_gain = K_p * lda / DEG / (targets.roll_speedup * la["Lp"])   # closed-loop p/p_cmd, DC
    K_phi = 1.0 / (targets.tau_spiral_s * max(roll_gain, 0.1))
    n_beta = la["Nv"] * la["Vtot"]
    w_dr_bare = np.sqrt(max(n_beta, 1e-3))
    w_dr = targets.omega_dr_ratio * w_dr_bare
    K_beta = (w_dr**2 - n_beta) * DEG / (-la["Ndr"])
    K_r = (-2.0 * targets.zeta_dr * w_dr - la["Yv"] - la["Nr"]) * DEG / la["Ndr"]
    floor = 1e-3
    return FcsGains(K_alpha=max(K_alpha, floor), K_q=max(K_q, floor), K_theta=0.1 * max(K_alpha, floor),
                    K_lon=1.0, K_p=max(K_p, floor), K_phi=K_phi, K_lat=1.0,
                    K_beta=max(K_beta, floor), K_r=max(K_r, floor), K_ped=1.0)


_DESIGNED: tuple[str, ...] = ("K_alpha", "K_q", "K_theta", "K_p", "K_phi", "K_beta", "K_r")


def design_gains(longitudinal: Mapping[str, float], lateral: Mapping[str, float],
                 config: FcsConfig = FcsConfig(), targets: DesignTargets = DesignTargets()
                 ) -> FcsGains:
    """Gains at one flight condition: the analytic :func:`first_guess`, refined on the augmented
    linear model of :func:`closed_loop` (actuators, vane filters, washout, delay) by least squares
    on the distance of each target pole (short period, phugoid, roll, spiral, Dutch roll) to the
    nearest eigenvalue, a floor of 0.35 on the damping of every mode, and a regularization
    towards the first guess (keeps the schedule smooth); then the stick and pedal gearings for
    the target responses at 0.5 rad/s."""
    guess = first_guess(longitudinal, lateral, config, targets)
    n_beta = lateral["Nv"] * lateral["Vtot"]
    wanted = (_poles(targets.zeta_sp, targets.omega_sp_radps),
              _poles(targets.zeta_ph, targets.omega_ph_radps),
              complex(targets.roll_speedup * lateral["Lp"], 0.0),
              complex(-1.0 / targets.tau_spiral_s, 0.0),
              _poles(targets.zeta_dr, targets.omega_dr_ratio * np.sqrt(max(n_beta, 1e-3))))
    x0 = np.log([getattr(guess, n) for n in _DESIGNED])

    def gains_of(x: NDArray[np.float64]) -> FcsGains:
        return replace(guess, **dict(zip(_DESIGNED, map(float, np.exp(x)))))

    def residuals(x: NDArray[np.float64]) -> NDArray[np.float64]:
        lam = closed_loop(longitudinal, lateral, gains_of(x), config).eigenvalues()
        zeta = -lam.real / np.maximum(np.abs(lam), 1e-9)
        miss = [float(np.min(np.abs(lam - t))) / abs(t) for t in wanted]
        damping = 5.0 * float(np.clip(0.35 - zeta, 0.0, None).sum())
        return np.concatenate([miss, [damping], targets.regularization * (x - x0)])

    fit = scipy.optimize.least_squares(residuals, x0, bounds=(x0 - 2.0, x0 + 2.0))
    g = gains_of(fit.x)
    cl = closed_loop(longitudinal, lateral, g, config)
    if np.max(cl.eigenvalues().real) >= 0.0:
        raise FlightIdError("fcs_design_unstable", "no stabilizing FCS gains found at this "
                            "flight condition", field="gains")
    w_ref = np.array([0.5])
    a = abs(cl.frequency_response(w_ref, "alpha", "dlon")[0])
    p = abs(cl.frequency_response(w_ref, "p", "dlat")[0])
    b = abs(cl.frequency_response(w_ref, "beta", "dped")[0])
    return replace(g, K_lon=targets.alpha_per_in / a, K_lat=targets.p_per_in / p,
                   K_ped=targets.beta_per_in / b)


@dataclass(frozen=True)
class GainSchedule:
    """Gains versus dynamic pressure (lbf/ft^2), interpolated linearly, held at the ends."""

    qbar_psf: NDArray[np.float64]
    table: NDArray[np.float64]   # (n_points, len(GAIN_NAMES))

    def at(self, qbar_psf: Any) -> FcsGains:
        q = np.asarray(qbar_psf, dtype=float)
        vals = [np.interp(q, self.qbar_psf, self.table[:, k]) for k in range(len(GAIN_NAMES))]
        return FcsGains(*[(float(v) if v.ndim == 0 else v) for v in vals])

    def to_dict(self) -> dict[str, Any]:
        return {"qbar_psf": self.qbar_psf.tolist(),
                **{n: self.table[:, k].tolist() for k, n in enumerate(GAIN_NAMES)}}


def make_schedule(qbar_psf: Sequence[float], gains: Sequence[FcsGains]) -> GainSchedule:
    """A :class:`GainSchedule` from gains designed at several dynamic pressures."""
    order = np.argsort(qbar_psf)
    q = np.asarray(qbar_psf, dtype=float)[order]
    table = np.array([[float(getattr(gains[i], n)) for n in GAIN_NAMES] for i in order])
    return GainSchedule(q, table)


# ---------------------------------------------------------------------------- discrete law
@dataclass
class FcsState:
    """Discrete FCS memory per record: washout state (deg/s), previous r (deg/s), the command
    queue of the transport delay (frames, B, 5) in deg."""

    washout_r: NDArray[np.float64]
    r_prev: NDArray[np.float64]
    queue: list[NDArray[np.float64]] = field(default_factory=list)


def initial_state(n_records: int, surfaces_trim_deg: NDArray[np.float64], config: FcsConfig
                  ) -> FcsState:
    """FCS memory at trim: washout at rest, delay queue filled with the trim commands."""
    return FcsState(np.zeros(n_records), np.zeros(n_records),
                    [surfaces_trim_deg.copy() for _ in range(config.transport_delay_frames)])


def fcs_step(gains: FcsGains, config: FcsConfig, state: FcsState, *,
             alpha_f_deg: NDArray[np.float64], beta_f_deg: NDArray[np.float64],
             p_degps: NDArray[np.float64], q_degps: NDArray[np.float64],
             r_degps: NDArray[np.float64], theta_deg: NDArray[np.float64],
             phi_deg: NDArray[np.float64], refs: Mapping[str, NDArray[np.float64]],
             trim: Mapping[str, NDArray[np.float64]]) -> NDArray[np.float64]:
    """One controller frame for a batch of records; returns the surface commands (B, 5), deg,
    that reach the actuators during this frame (the commands computed ``transport_delay_frames``
    frames earlier). ``refs`` holds ``REFERENCES`` (B,); ``trim`` holds ``de0, df0, alpha_f0,
    beta_f0, theta0`` (B,): the trim surfaces, the trim vane readings and pitch attitude."""
    g = gains
    a = np.exp(-config.frame_s / config.washout_tau_s)
    state.washout_r = a * (state.washout_r + r_degps - state.r_prev)
    state.r_prev = r_degps.copy()
    de = trim["de0"] + g.K_alpha * (alpha_f_deg - trim["alpha_f0"]) + g.K_q * q_degps \
        + g.K_theta * (theta_deg - trim["theta0"]) - g.K_lon * refs["dlon"] + refs["de_inj"]
    df = trim["df0"] + refs["df_inj"]
    da = g.K_p * (p_degps + g.K_phi * phi_deg - g.K_lat * refs["dlat"])
    dh = config.dh_share * da + refs["dh_inj"]
    dr = -g.K_beta * (beta_f_deg - trim["beta_f0"]) + g.K_r * state.washout_r \
        - g.K_ped * refs["dped"]
    if config.ari_enabled:
        dr = dr + g.K_ari * da
    cmd = np.stack([de, df, da, dh, dr], axis=-1)
    if config.transport_delay_frames == 0:
        return cmd
    state.queue.append(cmd)
    return state.queue.pop(0)


def actuator_rates(position_deg: NDArray[np.float64], command_deg: NDArray[np.float64],
                   config: FcsConfig) -> NDArray[np.float64]:
    """First-order actuators with position and rate limits: d(position)/dt in deg/s, (B, 5)."""
    lim, bw, rl = _actuator_arrays(config)
    rate = bw * (np.minimum(np.maximum(command_deg, -lim), lim) - position_deg)
    return np.minimum(np.maximum(rate, -rl), rl)


@functools.lru_cache(maxsize=16)
def _actuator_arrays(config: FcsConfig) -> tuple[NDArray[np.float64], ...]:
    """Position limits (deg), bandwidths (rad/s), rate limits (deg/s) as arrays (called at every
    Runge-Kutta stage, so converted once)."""
    return (np.asarray(config.position_limit_deg, dtype=float),
            np.asarray(config.actuator_bandwidth_radps, dtype=float),
            np.asarray(config.rate_limit_degps, dtype=float))
