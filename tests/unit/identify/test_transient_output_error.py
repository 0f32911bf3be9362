"""T3 and T4 against truth on transient maneuvers of the synthetic airframe (issue 19).

TP3 (300 KIAS heavy), 20 s 3-2-1-1s and doublets flown in closed loop with the campaign's
sensors (noise, biases, skews, the 1.02 alpha-vane scale factor), in calm air. The sensor
errors a data-compatibility check would find (channel skews, the vane scale factor) are
corrected at their true values here, as the sweep path's ``SensorCorrections`` does with
estimated ones; the speed derivatives Xu, Zu, Mu and the thrust derivatives are fixed at truth
(the LSS / engine-data values a manifest gives), all other Eq. 7/8 derivatives and the vane's
Pade delay are free except Xq, Zq, Xde, Xdf (eliminated, as the sweep path's structure
determination does at TP3) and Yp, Yda (0 in the truth; ``AXIS_SETUP`` says why Yr and Ydh stay
free).

Graded derivatives: those of ``tests/integration/test_identification_campaign.py``, with the
sweep test's grading (10 % and 3 bounds; here corrected bounds). The issue's goal of 5 % and 2
corrected bounds is printed (``pytest -s``) and reported, not asserted: at seed 0 it is met by
T3 on the longitudinal axis only (see the report table).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flightid.flightsim.transient import AXIS_SETUP, corrected_records, fly_transients, identification_setup
from flightid.identify.output_error import cost_at, fourier_output_error, output_error, start_from
from flightid.identify.structures import parameter_set

PRIMARY = {"longitudinal": ("Zw", "Mq", "Zde", "Mde", "Zdf", "Mdf"),
           "lateral": ("Yv", "Lv", "Nv", "Lp", "Nr", "Lda", "Nda", "Ldr", "Ndr")}
MAX_ERR_PERCENT, MAX_N_BOUNDS = 10.0, 3.0
GOAL_ERR_PERCENT, GOAL_N_BOUNDS = 5.0, 2.0


@pytest.fixture(scope="module")
def flight():
    return fly_transients("TP3", seed=0, turbulence=None)


@pytest.fixture(scope="module")
def fits(flight):
    out = {}
    for axis in AXIS_SETUP:
        structure, ps = identification_setup(flight, axis)
        recs = corrected_records(flight, axis, AXIS_SETUP[axis]["fit"])
        val = corrected_records(flight, axis, AXIS_SETUP[axis]["validation"])
        r3 = fourier_output_error(structure, recs, ps, validation=val)
        r4 = output_error(structure, recs, start_from(r3), validation=val)
        out[axis] = (recs, r3, r4)
    return out


def _grade(result, truth: dict, axis: str) -> tuple[list[str], list[str]]:
    bad, goal = [], []
    print(f"\n{result.method} {axis}: {'param':6s} {'estimate':>11s} {'truth':>11s} "
          f"{'err %':>7s} {'CRc %':>6s} {'|err|/CRc':>9s}")
    for name in PRIMARY[axis]:
        p = result.estimate(name)
        assert p.status == "free", name
        err = 100.0 * (p.value - truth[name]) / abs(truth[name])
        nb = abs(p.value - truth[name]) / p.cr
        print(f"  {name:6s} {p.value:11.5g} {truth[name]:11.5g} {err:7.2f} "
              f"{p.cr_percent:6.2f} {nb:9.2f}")
        if not (abs(err) <= MAX_ERR_PERCENT and nb <= MAX_N_BOUNDS):
            bad.append(f"{name}: {err:+.1f} %, {nb:.1f} bounds")
        if not (abs(err) <= GOAL_ERR_PERCENT and nb <= GOAL_N_BOUNDS):
            goal.append(name)
    print(f"  outside 5 % / 2 bounds: {goal or 'none'}")
    return bad, goal


@pytest.mark.parametrize("axis", ["longitudinal", pytest.param("lateral", marks=pytest.mark.xfail(
    strict=True, reason="Nr +4.3 % but 4.3 corrected bounds off by T3 (4.2 %, 3.5 bounds by "
    "T4) at seed 0 in calm air: not the structure (noise-free records: 0.4 %; seeds 1-3 at TP4 "
    "within 2 %), this realization's scatter beyond the corrected bound (GOAL_MISSES)"))])
@pytest.mark.parametrize("method", ["fourier_output_error", "output_error"])
def test_graded_derivatives_against_truth(flight, fits, axis: str, method: str) -> None:
    _, r3, r4 = fits[axis]
    result = r3 if method == "fourier_output_error" else r4
    assert result.method == method
    bad, _ = _grade(result, flight.truth[axis], axis)
    assert not bad, bad


@pytest.mark.parametrize("axis", list(AXIS_SETUP))
def test_result_has_the_sweep_path_shape_and_diagnostics(fits, axis: str) -> None:
    _, r3, r4 = fits[axis]
    for r in (r3, r4):
        d = r.to_dict()
        assert d["method"] == r.method
        for key in ("correlated_pairs", "condition_number", "correction_factors", "whiteness",
                    "prediction", "input_band_radps", "modes_outside_band", "inadequate"):
            assert key in d["diagnostics"], key
        free = [p for p in r.parameters if p.status == "free"]
        assert all(p.cr_colored_percent == p.cr_percent for p in free)
        assert all(math.isfinite(p.cr_scaled_percent) for p in free)
        # the colored-residual correction only ever widens the bounds here (factor >= ~1)
        assert min(d["diagnostics"]["correction_factors"].values()) > 0.8
        pred = d["diagnostics"]["prediction"]
        assert len(pred) == 1 and next(iter(pred.values()))["jrms"] < 1.0
        assert r.modes and not any(m.name[-1].isdigit() for m in r.modes)


@pytest.mark.parametrize("axis", list(AXIS_SETUP))
def test_cost_at_optimum_not_above_truth_from_five_starts(flight, fits, axis: str) -> None:
    """T3 and T4 each from five perturbed starts (+-30 % of every free parameter): J at the
    estimate never above J at the truth parameters on the same data and weighting, and one
    minimum from every start (J within 1e-3)."""
    structure, ps = identification_setup(flight, axis)
    recs = fits[axis][0]
    tau = AXIS_SETUP[axis]["tau"]
    truth = {**flight.truth[axis], tau: flight.truth["trim"].get(tau, 0.045)}
    costs: dict[str, list[float]] = {"T3": [], "T4": []}
    for k in range(5):
        rng = np.random.default_rng(100 + k)
        start = {n: ps.values[n] * (1 + 0.3 * rng.uniform(-1, 1)) for n in ps.free}
        ps_k = parameter_set(structure, {**ps.values, **start},
                             {"fixed": {n: ps.values[n] for n in ps.names
                                        if ps.status[n] == "fixed"},
                              "eliminated": list(AXIS_SETUP[axis]["eliminated"])})
        ps_k = ps_k.with_status(tau, "free")
        for tag, fit in (("T3", fourier_output_error), ("T4", output_error)):
            r = fit(structure, recs, ps_k)
            j_hat, j_truth = cost_at(r, recs, truth)
            costs[tag].append(j_hat)
            assert j_hat <= j_truth * (1 + 1e-6), (axis, tag, k, j_hat, j_truth)
    for tag, c in costs.items():
        assert max(c) - min(c) <= 1e-3 * min(c), (tag, c)  # one minimum from every start
    _, r3, r4 = fits[axis]
    for r in (r3, r4):
        j_hat, j_truth = cost_at(r, recs, truth)
        assert j_hat <= j_truth * (1 + 1e-6), (r.method, j_hat, j_truth)


# --- every test point the sweep tests grade, at the goal (slow) -------------------------
POINTS = ("TP1", "TP2", "TP3", "TP4", "TP5", "TP3L")
GOAL_MISSES: dict[tuple[str, str, str], tuple[str, ...]] = {
    ("TP1", "longitudinal", "fourier_output_error"): ("Mq",),
    ("TP1", "longitudinal", "output_error"): ("Mq", "Mde"),
    ("TP2", "longitudinal", "fourier_output_error"): ("Zde", "Mdf"),
    ("TP2", "longitudinal", "output_error"): ("Mq", "Zde"),
    ("TP3", "longitudinal", "fourier_output_error"): ("Zde", "Mdf"),
    ("TP3", "longitudinal", "output_error"): ("Zde",),
    ("TP3", "lateral", "fourier_output_error"): ("Nr",),
    ("TP3", "lateral", "output_error"): ("Nr", "Nda", "Ldr"),
    ("TP4", "longitudinal", "fourier_output_error"): ("Zde",),
    ("TP4", "longitudinal", "output_error"): ("Zw", "Zde"),
    ("TP4", "lateral", "fourier_output_error"): ("Nv", "Nr", "Ndr"),
    ("TP4", "lateral", "output_error"): ("Nv", "Nr", "Nda", "Ldr", "Ndr"),
    ("TP5", "longitudinal", "fourier_output_error"): ("Zde", "Mde"),
    ("TP5", "longitudinal", "output_error"): ("Zw", "Zde", "Mdf"),
    ("TP5", "lateral", "fourier_output_error"): ("Nv", "Nr"),
    ("TP5", "lateral", "output_error"): ("Nv", "Nr", "Ndr"),
    ("TP3L", "longitudinal", "fourier_output_error"): ("Zde", "Mde"),
    ("TP3L", "longitudinal", "output_error"): ("Zde",),
    ("TP3L", "lateral", "fourier_output_error"): ("Nr", "Ldr"),
    ("TP3L", "lateral", "output_error"): ("Nr", "Nda", "Ldr"),
}
"""The derivatives outside 5 % and 2 corrected bounds at seed 0 in calm air (measured; the test
fails when this list is no longer exact, in either direction). Why, as far as measured:

* Zde, growing with airspeed (T3 +1.4 % at TP1 to +9.9 % at TP5; T4 to +25 %): the same
  records without any sensor noise still give +2.2 % at TP4, +1.3 % with the maneuver
  amplitudes halved: a model error that shrinks with amplitude (the aerodynamic nonlinearity
  over the maneuver), which T4 weighs more through the low frequencies; freeing the eliminated
  Xq, Zq, Xde, Xdf does not change it.
* Nr (+3 to +6 %, 3-6 bounds at TP3-TP5, TP3L) and the other lateral misses: not a bias of the
  structure or the optimizer. Noise-free records give Nr within 0.4 %; seeds 1-3 at TP4 give
  Nr within 2 % and 1.6 bounds, with misses on other derivatives instead; seed 0 misses at
  every test point because ``fly_transients`` draws the same noise and off-axis streams at each
  of them. The corrected bounds understate the scatter of some derivatives (Lp, Lda, Ndr:
  scatter/bound 2-4 over the Monte Carlo of ``bench/bench_transient.py``): the bound does not
  carry the surfaces' measurement noise (errors in the inputs), which output error ignores.
"""


@pytest.fixture(scope="module")
def point_fits():
    cache: dict[tuple[str, str], tuple] = {}

    def get(tp: str, axis: str):
        if (tp, axis) not in cache:
            fl = fly_transients(tp, seed=0, turbulence=None)
            for ax in AXIS_SETUP:
                structure, ps = identification_setup(fl, ax)
                recs = corrected_records(fl, ax, AXIS_SETUP[ax]["fit"])
                r3 = fourier_output_error(structure, recs, ps)
                cache[(tp, ax)] = (fl.truth[ax], r3, output_error(structure, recs, start_from(r3)))
        return cache[(tp, axis)]
    return get


@pytest.mark.slow
@pytest.mark.parametrize("method", ["fourier_output_error", "output_error"])
@pytest.mark.parametrize("axis", list(AXIS_SETUP))
@pytest.mark.parametrize("tp", POINTS)
def test_goal_at_every_graded_point(point_fits, tp: str, axis: str, method: str) -> None:
    truth, r3, r4 = point_fits(tp, axis)
    result = r3 if method == "fourier_output_error" else r4
    _, goal = _grade(result, truth, axis)
    expected = GOAL_MISSES.get((tp, axis, method), ())
    assert tuple(goal) == expected, (f"misses changed: {goal} (expected {expected}); update "
                                     "GOAL_MISSES with the reason")
    if expected:
        pytest.xfail(f"{tp} {axis} {method}: {', '.join(expected)} outside 5 % / 2 corrected "
                     "bounds (GOAL_MISSES says why)")
