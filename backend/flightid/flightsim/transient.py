"""Transient maneuvers of the synthetic flight test: doublets and 3-2-1-1s of 8-20 s, flown in
closed loop at the campaign's test points with its sensors, noise and turbulence
(docs/method.md §T1-T8; Klein & Morelli ch. 9 for the inputs).

Per test point (:data:`TRANSIENT_SET`): pitch-stick 3-2-1-1 and doublet, a flaperon-injection
3-2-1-1 (the symmetric flaperon is outside the pitch loop, so only an injection moves it), roll
and yaw 3-2-1-1s and doublets, and a differential-tail injection 3-2-1-1 (the roll loop gangs
``dh`` to ``da``; the injection separates them). Amplitudes are sized on the closed-loop linear
model as for the campaign's doublets (:data:`flightid.flightsim.campaign.DOUBLET_LIMITS`, the
injections by ``SWEEP_LIMITS``); every record starts and ends at trim and is its own window.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from flightid.aircraft import F16_GEOMETRY
from flightid.errors import FlightIdError
from flightid.flightsim import campaign as cp
from flightid.flightsim import maneuvers as mv
from flightid.flightsim.airframe import Airframe
from flightid.flightsim.control_laws import FcsConfig, closed_loop
from flightid.flightsim.sensors import SensorSpec
from flightid.flightsim.simulate import SimCase, SimResult, simulate_batch
from flightid.interpolation import delayed
from flightid.physics.turbulence import mil8785c_spec


@dataclass(frozen=True)
class TransientSpec:
    """One transient record: its kind (``doublet`` or ``3211``), axis, excited reference,
    time unit of the steps (s) and the response limits that size its amplitude."""

    maneuver: str
    axis: str
    excited_input: str
    unit_s: float


TRANSIENT_SET: tuple[TransientSpec, ...] = (
    TransientSpec("3211", "pitch", "dlon", 0.6),
    TransientSpec("doublet", "pitch", "dlon", 0.8),
    TransientSpec("3211", "flaperon", "df_inj", 0.6),
    TransientSpec("3211", "roll", "dlat", 0.7),
    TransientSpec("doublet", "roll", "dlat", 1.0),
    TransientSpec("3211", "yaw", "dped", 0.8),
    TransientSpec("doublet", "yaw", "dped", 1.0),
    TransientSpec("3211", "roll", "dh_inj", 0.6),
)
TRANSIENT_LIMITS: dict[str, dict[str, float]] = {
    "dlon": {"alpha": 2.0}, "dlat": {"p": 8.0}, "dped": {"beta": 1.5, "phi": 6.0},
    "df_inj": {"alpha": 1.5, "df": 4.0}, "dh_inj": {"p": 8.0, "beta": 1.0, "dh": 3.0},
}
"""Peak responses (record units) the amplitudes are sized for on the closed-loop model (a 3-2-1-1
overshoots them by about 2x). Smaller in roll than the campaign's doublets: sized at p = 15
deg/s, a 3-2-1-1 reached 25 deg of bank, where the linear Eq. 8 (``g phi`` for ``g sin phi``)
is 3 % off and Lp, Lda came out 2-4 % low."""


@dataclass(frozen=True, eq=False)
class TransientFlight:
    """Simulated transient records of one test point, their specs and the truth of the
    condition (``LinearAirframe.to_dict()``: trim, Eq. 7/8 derivatives, modes)."""

    test_point: str
    records: tuple[SimResult, ...]
    specs: tuple[TransientSpec, ...]
    truth: dict[str, Any]

    def record(self, maneuver: str, excited_input: str) -> SimResult:
        for r, s in zip(self.records, self.specs):
            if s.maneuver == maneuver and s.excited_input == excited_input:
                return r
        raise KeyError((maneuver, excited_input))


def fly_transients(test_point: str = "TP3", *, seed: int = 0, duration_s: float = 20.0,
                   specs: tuple[TransientSpec, ...] = TRANSIENT_SET,
                   sensors: SensorSpec = SensorSpec(), turbulence: str | None = "light",
                   fcs: FcsConfig = FcsConfig()) -> TransientFlight:
    """Fly ``specs`` at ``test_point`` (one of ``campaign.TEST_POINTS``), each ``duration_s``
    long, in closed loop; deterministic for ``seed`` (record k draws from the streams of
    ``(seed, k)`` as in the campaign)."""
    points = {tp: (kias, loading) for tp, kias, loading in cp.TEST_POINTS}
    if test_point not in points:
        raise FlightIdError("unknown_test_point", f"test point {test_point!r} is not one of "
                            f"{sorted(points)}", field="test_point")
    kias, loading = points[test_point]
    af = Airframe(cp.LOADINGS[loading])
    trim = af.trim(cp.ALT_FT, kias)
    lin = af.linearize(trim)
    gains = cp._schedule(Airframe(cp.LOADINGS["heavy"]), fcs).at(trim.qbar_psf)
    cl = closed_loop(lin.longitudinal, lin.lateral, gains, fcs, sensors.alpha_scale)
    turb = None if turbulence is None else mil8785c_spec(cp.ALT_FT, turbulence,
                                                         F16_GEOMETRY.span_ft)
    cases = []
    for k, spec in enumerate(specs):
        _, rng_off = cp._seed_streams(seed, k)
        m = _maneuver(test_point, spec, cl, duration_s, rng_off)
        cases.append(SimCase(m.name, af, trim, gains, m, turb, (seed, k)))
    results = simulate_batch(cases, fcs, sensors)
    return TransientFlight(test_point, tuple(results), tuple(specs), lin.to_dict())


# --------------------------------------------------------------------------- synthetic studies
AXIS_SETUP: dict[str, dict[str, Any]] = {
    "longitudinal": dict(inputs=("de", "df", "dT"), outputs=("q", "alpha", "ax", "az"),
                         fit=(("3211", "dlon"), ("3211", "df_inj"), ("doublet", "dlon")),
                         validation=(("doublet", "dlon"),),
                         eliminated=("Xq", "Zq", "Xde", "Xdf"), tau="tau_alpha",
                         fixed_at_truth=("Xu", "Zu", "Mu", "Xdt", "Zdt", "Mdt")),
    "lateral": dict(inputs=("da", "dh", "dr"), outputs=("p", "r", "ay", "beta"),
                    fit=(("3211", "dlat"), ("3211", "dped"), ("3211", "dh_inj"),
                         ("doublet", "dlat")),
                    validation=(("doublet", "dped"),),
                    eliminated=("Yp", "Yda"), tau="tau_beta", fixed_at_truth=()),
}
"""The identification set-up of the transient studies (tests and ``bench/bench_transient.py``):
records fitted and held out, Eq. 7/8 inputs and outputs, parameters eliminated (as the sweep
path's structure determination ends at TP3), the vane delay free, and the parameters fixed at
their truth (speed derivatives from LSS, thrust derivatives from engine data in a manifest).
Lateral: only Yp and Yda are eliminated (both 0 in the truth); Yr (1.07 ft/s per rad/s at TP3)
and Ydh (-0.043, 14 % of Ydr) are not, since with them eliminated the truth parameters fit the
records better than the estimate (J 1527.2 against 1530.0 at TP3, seed 0, calm): the
elimination, not the optimizer, kept the fit from the truth's cost."""


def _maneuver(test_point: str, spec: TransientSpec, cl: Any, duration_s: float, rng_off: Any,
              **extra: Any) -> mv.Maneuver:
    """One doublet or 3-2-1-1 of ``spec`` at the amplitude the closed loop ``cl`` allows
    (:data:`TRANSIENT_LIMITS`), with the campaign's off-axis inputs; ``extra`` joins its
    metadata after ``amplitude``."""
    t = mv.frame_time(duration_s)
    pattern = (1, 1) if spec.maneuver == "doublet" else (3, 2, 1, 1)
    w = np.geomspace(0.3, 2.0 * np.pi / spec.unit_s, 30)
    amp = cp._amplitude(cl, spec.excited_input, TRANSIENT_LIMITS[spec.excited_input], w,
                        np.ones_like(w))
    ins = mv.zero_inputs(t.size)
    for name, sigma in cp.OFF_AXIS_SIGMA.items():
        if name != spec.excited_input:
            ins[name] = mv.off_axis(t.size, sigma, rng_off)
    ins[spec.excited_input] = mv.multistep(duration_s, amp, spec.unit_s, pattern)
    name = f"{test_point.lower()}_{spec.maneuver}_{spec.excited_input}"
    return mv.Maneuver(name, spec.maneuver, spec.axis, spec.excited_input, t, ins,
                       extra={"amplitude": amp, **extra})


def corrected_records(flight: TransientFlight, axis: str, which: Any,
                      sensors: SensorSpec = SensorSpec()) -> list[Any]:
    """:class:`~flightid.identify.fourier.TransientRecord` of ``which`` ((maneuver, excited
    input) pairs) with the sensor errors a compatibility check finds corrected at their true
    values: channel skews and the alpha-vane scale factor."""
    from flightid.identify.fourier import transient_record

    spec = AXIS_SETUP[axis]
    out = []
    for kind, inp in which:
        r = flight.record(kind, inp)
        t, ch = r.time_s, dict(r.channels)
        for k, s in sensors.skew_s.items():
            ch[k] = delayed(t, ch[k], -s)
        ch["alpha"] = ch["alpha"] / sensors.alpha_scale
        ch["beta"] = ch["beta"] / sensors.beta_scale
        out.append(transient_record(r.name, t, ch, spec["inputs"], spec["outputs"],
                                    maneuver=kind))
    return out


def identification_setup(flight: TransientFlight, axis: str) -> tuple[Any, Any]:
    """(structure, parameter set) of :data:`AXIS_SETUP` for ``flight``: a priori start values
    (:func:`flightid.identify.structures.a_priori_start`), vane delay free from 0.03 s."""
    from flightid.conventions import G_FTPS2
    from flightid.identify import structures as st

    spec = AXIS_SETUP[axis]
    truth = flight.truth[axis]
    loading = cp.LOADINGS[flight.truth["trim"]["loading"]]
    build = st.longitudinal_structure if axis == "longitudinal" else st.lateral_structure
    structure = build(truth, inputs=spec["inputs"], outputs=spec["outputs"])
    start = st.a_priori_start(axis, truth, flight.truth["trim"]["qbar_psf"],
                              loading.weight_lb / G_FTPS2,
                              (loading.ixx_slugft2, loading.iyy_slugft2, loading.izz_slugft2),
                              F16_GEOMETRY.wing_area_ft2, F16_GEOMETRY.span_ft,
                              F16_GEOMETRY.chord_ft, spec["inputs"])
    start[spec["tau"]] = 0.03
    ps = st.parameter_set(structure, start, {
        "fixed": {k: truth[k] for k in spec["fixed_at_truth"]},
        "eliminated": list(spec["eliminated"])})
    return structure, ps.with_status(spec["tau"], "free")


# --------------------------------------------------------------------------- campaign
CAMPAIGN_DURATION_S: dict[str, float] = {"3211": 20.0, "doublet": 12.0}
"""Record lengths of the transient campaign: 20 s 3-2-1-1s and 12 s doublets (the 8-20 s of
real transient tests; a doublet has settled well within 12 s at every test point)."""


def _plan_point(test_point: str, seed: int, index0: int, sensors: SensorSpec,
                turbulence: str | None, fcs: FcsConfig, specs: tuple[TransientSpec, ...],
                durations_s: dict[str, float], schedule: Any
                ) -> tuple[list[SimCase], list[Any], dict[str, Any]]:
    """Cases, planned records and the truth condition of one test point of the transient
    campaign; record ``index0 + k`` draws from the streams of ``(seed, index0 + k)``."""
    points = {tp: (kias, loading) for tp, kias, loading in cp.TEST_POINTS}
    kias, loading = points[test_point]
    af = Airframe(cp.LOADINGS[loading])
    trim = af.trim(cp.ALT_FT, kias)
    lin = af.linearize(trim)
    gains = schedule.at(trim.qbar_psf)
    cl = closed_loop(lin.longitudinal, lin.lateral, gains, fcs, sensors.alpha_scale)
    turb = None if turbulence is None else mil8785c_spec(cp.ALT_FT, turbulence,
                                                         F16_GEOMETRY.span_ft)
    cond = cp.Condition(test_point, cp.ALT_FT, kias, loading, "identification")
    cases, plan = [], []
    for k, spec in enumerate(specs):
        index = index0 + k
        _, rng_off = cp._seed_streams(seed, index)
        m = _maneuver(test_point, spec, cl, durations_s[spec.maneuver], rng_off, unit_s=spec.unit_s)
        cases.append(SimCase(m.name, af, trim, gains, m, turb, (seed, index)))
        plan.append(cp.PlannedRecord(m.name, cond, spec.maneuver, spec.axis, spec.excited_input))
    truth = {"id": test_point, "role": "identification", "alt_ft": cp.ALT_FT, "kias": kias,
             "loading": loading, **lin.to_dict(), "gains": gains.as_dict(),
             "closed_loop_eigenvalues": [[float(z.real), float(z.imag)]
                                         for z in np.sort_complex(np.asarray(cl.eigenvalues(), dtype=complex))]}
    return cases, plan, truth


def generate_transient_campaign(out_dir: Any, *, seed: int = 0, quick: bool = False,
                                fmt: str = "csv", turbulence: str | None = "light",
                                sensors: SensorSpec = SensorSpec(), fcs: FcsConfig = FcsConfig()
                                ) -> cp.CampaignSummary:
    """The transient campaign: at every test point of ``campaign.TEST_POINTS`` (TP1, TP3,
    TP3L when ``quick``) the records of :data:`TRANSIENT_SET` (3-2-1-1s of 20 s and doublets of
    12 s in pitch, roll and yaw, the flaperon and differential-tail injection 3-2-1-1s), flown
    in closed loop with the campaign's sensors and turbulence, written as
    :func:`flightid.flightsim.campaign.generate_campaign` writes the sweep campaign
    (campaign.toml, records, truth.json with the Eq. 7/8 derivatives of every test point);
    deterministic for ``seed``."""
    import time

    from flightid.jsonutil import jsonable

    if fmt not in ("csv", "hdf5"):
        raise FlightIdError("bad_format", f"format {fmt!r} is not csv or hdf5", field="format")
    out = cp._output_dir(out_dir)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    points = [tp for tp, _, _ in cp.TEST_POINTS if not quick or tp in ("TP1", "TP3", "TP3L")]
    cases: list[SimCase] = []
    plan: list[Any] = []
    conditions: dict[str, Any] = {}
    schedule = cp._schedule(Airframe(cp.LOADINGS["heavy"]), fcs)  # one schedule for all points
    for tp in points:
        c, p, truth_tp = _plan_point(tp, seed, len(cases), sensors, turbulence, fcs,
                                     TRANSIENT_SET, CAMPAIGN_DURATION_S, schedule)
        cases += c
        plan += p
        conditions[tp] = truth_tp
    timings["design"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    results = simulate_batch(cases, fcs, sensors)
    timings["simulate"] = time.perf_counter() - t0
    turb = None if turbulence is None else mil8785c_spec(cp.ALT_FT, turbulence,
                                                         F16_GEOMETRY.span_ft)
    truth = {
        "seed": seed, "quick": quick, "maneuvers": "transient", "alt_ft": cp.ALT_FT,
        "sensors": {**sensors.to_dict(), "tau_alpha_s": fcs.tau_alpha_s,
                    "tau_beta_s": fcs.tau_beta_s},
        "turbulence": None if turb is None else asdict(turb),
        "conditions": conditions,
        "records": {r.name: {"condition": r.condition.id, "maneuver": r.maneuver,
                             "axis": r.axis, "excited_input": r.excited_input,
                             "duration_s": float(case.maneuver.time_s[-1]),
                             **jsonable(case.maneuver.extra)}
                    for r, case in zip(plan, cases)},
    }
    t0 = time.perf_counter()
    manifest, truth_path, files = cp.write_outputs(out, results, plan, cases, truth, seed, fmt)
    timings["write"] = time.perf_counter() - t0
    return cp.CampaignSummary(out, manifest, truth_path, tuple(files),
                              tuple(r.name for r in results), tuple(points), len(results),
                              timings)
