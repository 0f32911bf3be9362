"""Batch closed-loop simulation of the synthetic flight test.

Many records at once: the leading batch dimension holds every record (its own trim, loading,
gains, inputs, turbulence and noise), so each Runge-Kutta stage is one call of the vectorized
``state_derivative`` of one airframe for the whole batch (``Airframe.stacked`` when loadings
differ). Time stepping:

* the FCS (``flightsim/control_laws.py``) runs at its frame rate (64 Hz): it reads the vane
  readings (Pade-filtered, scaled, biased, noisy), rate gyros and attitudes (truth plus the FCS
  sensors' own noise) at the frame instant and sends commands that act after the transport delay;
* between frames, ``substeps`` fixed RK4 steps (default 1: 64 Hz) integrate the airframe (14
  states), the first-order rate- and position-limited actuators (5) and the two vane filters;
  commands, throttle and the Dryden gusts (``physics/turbulence.py``, sampled at the internal
  rate) are held over each step. One step per frame is accurate enough: against 4 substeps
  (256 Hz), quiet-sensor, calm-air records differ by at most 2e-3 deg/s in p and 2.4e-4 deg in
  beta (SHSS pedal steps), 2e-4 ft/s^2 in az and 5e-5 deg/s in q (sweeps, doublets), 80 to
  1000 times below the sensor noise (``tests/unit/flightsim/test_campaign_parts.py``); more
  substeps multiply the cost for nothing the data can show;
* the states are stored at the frame instants and the sensors (``flightsim/sensors.py``) turn them
  into the 64 Hz record channels afterwards (sample and hold).

LSS and SHSS records, and the roll and yaw sweeps (speed and attitude hold), close pilot loops
(:class:`PilotGains`) on the stick at the frame rate.
Deterministic for given seeds: each record draws from ``numpy.random.SeedSequence`` children.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from flightid.conventions import DEG
from flightid.errors import FlightIdError
from flightid.flightsim.airframe import Airframe, AirframeTrim
from flightid.flightsim.control_laws import (
    SURFACES,
    FcsConfig,
    FcsGains,
    actuator_rates,
    fcs_step,
    initial_state,
)
from flightid.flightsim.maneuvers import Maneuver
from flightid.flightsim.sensors import SensorSpec, log_channels, vane_reading
from flightid.physics.rigidbody import acceleration_at_point, rk4_step
from flightid.physics.turbulence import DrydenSpec, dryden_gusts

FCS_SENSOR_NOISE: dict[str, float] = {"p": 0.1, "q": 0.1, "r": 0.1, "phi": 0.05, "theta": 0.05}
"""1-sigma noise of the FCS's own rate gyros (deg/s) and attitude reference (deg)."""


@dataclass(frozen=True)
class PilotGains:
    """Pilot loops. Speed and attitude (LSS records, and the roll and yaw sweeps): stick (in) per
    ft/s of airspeed above the target and per deg of pitch attitude above the target; SHSS:
    lateral stick (in) per deg of bank error and bank command (deg) per deg of heading error."""

    k_vtas_in_per_ftps: float = 0.02
    k_theta_in_per_deg: float = 0.6
    k_phi_in_per_deg: float = 0.05
    k_psi_deg_per_deg: float = 1.5


@dataclass(frozen=True)
class SimCase:
    """One record to simulate: airframe (loading), trim, FCS gains (scalars), inputs, turbulence
    (``None`` = calm) and the record's seed ``(campaign_seed, record_index)``: its turbulence,
    vane/FCS-sensor noise and instrumentation noise come from the independent streams
    ``SeedSequence(campaign_seed, spawn_key=(record_index, 2 + k))``, k = 0, 1, 2."""

    name: str
    airframe: Airframe
    trim: AirframeTrim
    gains: FcsGains
    maneuver: Maneuver
    turbulence: DrydenSpec | None
    seed: tuple[int, int]


@dataclass(frozen=True)
class SimResult:
    """A simulated record: logged channels (record units, ``sensors.RECORD_UNITS``), the truth at
    the frame instants (airframe outputs in record units, plus the true vane angles before the
    filter ``alpha_vane_true``/``beta_vane_true`` and gust velocities), time (s)."""

    name: str
    time_s: NDArray[np.float64]
    channels: dict[str, NDArray[np.float64]]
    truth: dict[str, NDArray[np.float64]] = field(repr=False)


def _air_angles_deg(x: NDArray[np.float64], wind: NDArray[np.float64]
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Air-relative alpha, beta (deg) as the airframe defines them."""
    u, v, w = x[:, 0] - wind[:, 0], x[:, 1] - wind[:, 1], x[:, 2] - wind[:, 2]
    return np.arctan(w / u) / DEG, np.arctan(v / np.sqrt(u * u + w * w)) / DEG


def simulate_batch(cases: Sequence[SimCase], fcs: FcsConfig = FcsConfig(),
                   sensors: SensorSpec = SensorSpec(), substeps: int = 1,
                   pilot: PilotGains = PilotGains()) -> list[SimResult]:
    """Simulate every case together (see the module docstring); returns one result per case,
    each cut to its own maneuver length."""
    if not cases:
        return []
    if abs(fcs.frame_rate_hz - sensors.rate_hz) > 1e-9:
        raise FlightIdError("sim_rates", "the FCS frame rate and the logging rate must be equal",
                            field="rate_hz")
    B = len(cases)
    n_frames = max(c.maneuver.n_frames for c in cases)
    dt_frame = fcs.frame_s
    h = dt_frame / substeps
    # --- per-record constants and input tables (B, n_frames) ----------------------------
    # one airframe for the whole batch (per-record loadings): one call per Runge-Kutta stage
    first = cases[0].airframe
    batch_af = first if all(c.airframe is first for c in cases) else Airframe.stacked(
        [c.airframe for c in cases])
    refs = {name: np.zeros((B, n_frames)) for name in cases[0].maneuver.inputs}
    for i, c in enumerate(cases):
        for name, sig in c.maneuver.inputs.items():
            refs[name][i, :sig.size] = sig
    gains = FcsGains(*[np.array([getattr(c.gains, f) for c in cases], dtype=float)
                       for f in FcsGains.__dataclass_fields__])
    x0 = np.array([c.trim.x0 for c in cases])
    u0 = np.array([c.trim.controls0 for c in cases])
    streams = [[np.random.SeedSequence(c.seed[0], spawn_key=(c.seed[1], 2 + k)) for k in range(3)]
               for c in cases]
    gusts = np.zeros((B, n_frames * substeps, 6))
    for i, c in enumerate(cases):
        if c.turbulence is not None:
            gusts[i] = dryden_gusts(c.turbulence, c.trim.vtas_ftps, h, n_frames * substeps,
                                    np.random.default_rng(streams[i][0]))
    noise_rng = [np.random.default_rng(s[1]) for s in streams]
    vane_noise = np.array([r.standard_normal((2, n_frames)) for r in noise_rng])  # (B, 2, n)
    fcs_noise = np.array([r.standard_normal((5, n_frames)) for r in noise_rng])   # p q r phi theta
    fcs_sigma = np.array([FCS_SENSOR_NOISE[k] for k in ("p", "q", "r", "phi", "theta")])
    scale = np.array([sensors.alpha_scale, sensors.beta_scale])
    pade_a = np.array([2.0 / fcs.tau_alpha_s, 2.0 / fcs.tau_beta_s])
    lss = np.array([c.maneuver.pilot.vtas_ftps is not None for c in cases])
    shss = np.array([c.maneuver.pilot.heading_hold for c in cases])
    v_ref = np.zeros((B, n_frames))
    th_ref = np.zeros((B, n_frames))
    for i, c in enumerate(cases):
        if lss[i]:
            n = c.maneuver.n_frames
            v_ref[i, :n], th_ref[i, :n] = c.maneuver.pilot.vtas_ftps, c.maneuver.pilot.theta_deg
            v_ref[i, n:], th_ref[i, n:] = v_ref[i, n - 1], th_ref[i, n - 1]
    psi0 = x0[:, 8] / DEG

    # --- initial state: trim, actuators at trim, vane filters at rest --------------------
    alpha0, beta0 = _air_angles_deg(x0, gusts[:, 0, :3])
    Z = np.concatenate([x0, u0[:, :5], (scale * np.stack([alpha0, beta0], -1))], axis=1)
    trim_surfaces = u0[:, :5]
    trim_ref = {"de0": u0[:, 0], "df0": u0[:, 1], "theta0": x0[:, 7] / DEG,
                "alpha_f0": scale[0] * np.array([c.trim.alpha_deg for c in cases])
                + sensors.bias.get("alpha", 0.0),
                "beta_f0": np.full(B, sensors.bias.get("beta", 0.0))}
    state = initial_state(B, trim_surfaces, fcs)
    throttle = (u0[:, 5:6] + refs["dthrt"]).T[:, :, None]              # (n_frames, B, 1), deg

    def deriv(z: NDArray[np.float64], cmd: NDArray[np.float64], thr: NDArray[np.float64],
              wind: NDArray[np.float64]) -> NDArray[np.float64]:
        x, act = z[:, :14], z[:, 14:19]
        controls = np.concatenate([act, thr], axis=1)
        dz = np.empty_like(z)
        dz[:, :14] = batch_af.state_derivative(x, controls, wind[:, :3], wind[:, 3:])
        dz[:, 14:19] = actuator_rates(act, cmd, fcs)
        a, b = _air_angles_deg(x, wind)
        dz[:, 19] = pade_a[0] * (scale[0] * a - z[:, 19])
        dz[:, 20] = pade_a[1] * (scale[1] * b - z[:, 20])
        return dz

    X = np.empty((n_frames, B, 21))
    vanes = np.empty((n_frames, B, 2))
    sticks = np.empty((n_frames, B, 2))          # dlon, dlat actually flown (pilot loops added)
    for k in range(n_frames):
        X[k] = Z
        x = Z[:, :14]
        wind0 = gusts[:, k * substeps]
        a, b = _air_angles_deg(x, wind0)
        filt = 2.0 * Z[:, 19:21] - scale * np.stack([a, b], -1)
        vane = np.stack([vane_reading(filt[:, 0], "alpha", sensors, vane_noise[:, 0, k]),
                         vane_reading(filt[:, 1], "beta", sensors, vane_noise[:, 1, k])], -1)
        vanes[k] = vane
        sensed = x[:, [3, 4, 5, 6, 7]] / DEG + fcs_sigma * fcs_noise[:, :, k]  # p q r phi theta
        dlon = refs["dlon"][:, k].copy()
        dlat = refs["dlat"][:, k].copy()
        if lss.any():
            vt = np.sqrt(np.sum((x[:, :3] - wind0[:, :3]) ** 2, axis=1))
            dlon += lss * (pilot.k_vtas_in_per_ftps * (vt - v_ref[:, k])
                           - pilot.k_theta_in_per_deg * (sensed[:, 4] - th_ref[:, k]))
        if shss.any():
            phi_cmd = -pilot.k_psi_deg_per_deg * (x[:, 8] / DEG - psi0)
            dlat += shss * pilot.k_phi_in_per_deg * (phi_cmd - sensed[:, 3])
        sticks[k] = np.stack([dlon, dlat], -1)
        frame_refs = {name: refs[name][:, k] for name in refs}
        frame_refs["dlon"], frame_refs["dlat"] = dlon, dlat
        cmd = fcs_step(gains, fcs, state, alpha_f_deg=vane[:, 0], beta_f_deg=vane[:, 1],
                       p_degps=sensed[:, 0], q_degps=sensed[:, 1], r_degps=sensed[:, 2],
                       phi_deg=sensed[:, 3], theta_deg=sensed[:, 4], refs=frame_refs,
                       trim=trim_ref)
        for j in range(substeps):
            Z = rk4_step(deriv, Z, h, cmd, throttle[k], gusts[:, k * substeps + j])
        if not np.all(np.isfinite(Z)):
            bad = [cases[int(i)].name for i in np.flatnonzero(~np.all(np.isfinite(Z), axis=1))]
            raise FlightIdError("sim_diverged", f"simulation diverged at t = {k * dt_frame:.2f} s "
                                f"in records {bad}", field="records")
    # --- sensors ------------------------------------------------------------------------
    results = []
    for i, c in enumerate(cases):
        n = c.maneuver.n_frames
        xs, us = X[:n, i, :14], np.concatenate([X[:n, i, 14:19], throttle[:n, i]], axis=1)
        wind = gusts[i, : n * substeps : substeps]
        truth = c.airframe.outputs(xs, us, wind[:, :3], wind[:, 3:])
        omega, omega_dot = xs[:, 3:6], np.stack([truth[k] for k in ("pdot", "qdot", "rdot")],
                                                -1) * DEG
        a_cg = np.stack([truth["ax"], truth["ay"], truth["az"]], -1)
        a1 = acceleration_at_point(a_cg, omega, omega_dot, sensors.accel_location_ft)
        a2 = acceleration_at_point(a_cg, omega, omega_dot, sensors.accel2_location_ft)
        truth_at_sensor = dict(truth, ax=a1[:, 0], ay=a1[:, 1], az=a1[:, 2])
        ref_log = {name: refs[name][i, :n] for name in refs}
        ref_log["dlon"], ref_log["dlat"] = sticks[:n, i, 0], sticks[:n, i, 1]
        ref_log["dthrt"] = throttle[:n, i, 0]
        surfaces = {s: X[:n, i, 14 + j] for j, s in enumerate(SURFACES)}
        vane_log = {"alpha": vanes[:n, i, 0], "beta": vanes[:n, i, 1]}
        channels = log_channels(truth_at_sensor, vane_log, ref_log, surfaces, a2, sensors,
                                np.random.default_rng(streams[i][2]))
        truth = dict(truth)
        a_true, b_true = _air_angles_deg(xs, wind)
        truth.update(alpha_vane_true=a_true, beta_vane_true=b_true,
                     **{f"{g}_gust": wind[:, j] for j, g in enumerate("uvw")})
        results.append(SimResult(c.name, dt_frame * np.arange(n, dtype=np.float64), channels, truth))
    return results
