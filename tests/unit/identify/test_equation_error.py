"""T2, equation error in the frequency domain (docs/method.md §T2), against truth: the Table 2
longitudinal model (Eq. 7, elevator and flaperon, Mw = -0.004 for a stable short period) flown
with 3-2-1-1 and doublet inputs, its states recorded (u, w ft/s; q deg/s; theta deg).

Noise-free: the transforms of whole records satisfy the state equations up to the O((w dt)^2)
error of the plain Fourier sum of sampled, continuously moving signals, so every derivative
comes back within 1 % (Mq, Mdf 0.4-0.5 % at 64 Hz). Noisy states (0.1 ft/s, 0.05 deg/s, 0.02 deg, 0.05 deg/s offsets on
q): the estimates stay within 3 corrected bounds and 10 % on the well-excited derivatives
(equation error is biased by noisy regressors, which is why it only starts T3/T4), the
offsets are absorbed, and used as the start of T3 the fit reaches the same minimum as from the
truth.
"""

from __future__ import annotations

import numpy as np
import pytest

from flightid.flightsim.maneuvers import multistep
from flightid.identify.equation_error import equation_error
from flightid.identify.fourier import TransientRecord
from flightid.identify.output_error import fourier_output_error, transient_fit
from flightid.identify.structures import (
    TABLE2_LONGITUDINAL,
    TABLE2_TRIM,
    longitudinal_structure,
    parameter_set,
)

STATES = ("u", "w", "q", "theta")
FREE = ("Xw", "Zw", "Mw", "Mq", "Zde", "Mde", "Zdf", "Mdf")
"""Free; the speed derivatives are fixed at truth (a 16 s record hardly moves the speed; the
manifest gives them from LSS, as in the transient studies)."""
GRADED = ("Zw", "Mw", "Mq", "Zde", "Mde", "Zdf", "Mdf")
TRUTH = {**TABLE2_LONGITUDINAL, "Mw": -0.004}


def _records(noise: float, seed: int = 3) -> tuple[list[TransientRecord], list[TransientRecord]]:
    """(state records, output records) of three 16 s maneuvers of the truth model."""
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de", "df"),
                               outputs=("u", "w", "q", "theta", "q", "alpha", "az")[:4])
    so = longitudinal_structure(TABLE2_TRIM, inputs=("de", "df"), outputs=("q", "alpha", "az"))
    model, model_o = s.build(TRUTH), so.build(TRUTH)
    t = np.arange(0, 16, 1 / 64)
    over = 16
    tf = np.arange((t.size - 1) * over + 1) * (t[1] / over)
    rng = np.random.default_rng(seed)
    sig = {"u": 0.1, "w": 0.1, "q": 0.05, "theta": 0.02}
    states, outs = [], []
    for k, (a_de, a_df, unit) in enumerate(((1.0, 0.0, 0.5), (0.0, 2.0, 0.6), (1.5, 1.0, 0.8))):
        u = {"de": multistep(16.0, a_de, unit, start_s=1.0)[: t.size],
             "df": multistep(16.0, a_df, 0.7, (1, 1), start_s=2.0 + k)[: t.size]}
        uf = {i: np.interp(tf, t, v) for i, v in u.items()}
        y = model.simulate(tf, uf)[::over]
        yo = model_o.simulate(tf, uf)[::over]
        xs = {o: y[:, model.output_index(o)] + noise * sig[o] * rng.standard_normal(t.size)
              for o in STATES}
        if noise:
            xs["q"] = xs["q"] + 0.05  # a gyro offset: absorbed by the per-equation offset
        states.append(TransientRecord(f"s{k}", t, u, xs))
        outs.append(TransientRecord(f"o{k}", t, u, {o: yo[:, model_o.output_index(o)]
                                                   for o in model_o.outputs}))
    return states, outs


def _structure_and_start():
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de", "df"), outputs=("q", "alpha", "az"))
    start = {**TRUTH, **{k: TRUTH[k] * 1.4 + 1e-4 for k in FREE}}
    ps = parameter_set(s, start, {"free": list(FREE)})
    return s, ps


def test_noise_free_records_give_the_truth() -> None:
    states, _ = _records(0.0)
    s, ps = _structure_and_start()
    r = equation_error(s, states, ps)
    assert set(r.estimated) == set(FREE) and set(r.rows) == {"u", "w", "q"}
    for k in GRADED + ("Xw",):
        assert abs(r.values[k] / TRUTH[k] - 1) < 1e-2, (k, r.values[k], TRUTH[k])
    assert all(v > 0 for v in r.cr.values()) and all(v > 0 for v in r.cr_ordinary.values())


@pytest.mark.parametrize("seed", [3, 4])
def test_noisy_records_within_bounds_and_start_t3(seed: int) -> None:
    states, outs = _records(1.0, seed)
    s, ps = _structure_and_start()
    r = equation_error(s, states, ps)
    for k in GRADED:
        if k == "Mw":  # tiny and poorly excited: graded by its bound only
            assert abs(r.values[k] - TRUTH[k]) <= 3 * r.cr[k], k
            continue
        err = abs(r.values[k] / TRUTH[k] - 1)
        assert err < 0.10 and abs(r.values[k] - TRUTH[k]) <= 3 * r.cr[k], \
            (k, r.values[k], TRUTH[k], r.cr[k])
    assert abs(r.offsets["q"][0]) > 0  # the gyro offset went somewhere harmless
    # as the start of T3 on the (noise-free) outputs: the truth comes back
    t3 = fourier_output_error(s, outs, r.parameter_set)
    for k in GRADED:
        assert abs(t3.estimate(k).value / TRUTH[k] - 1) < 5e-3, k


def test_transient_fit_starts_t3_from_equation_error_when_it_is_better() -> None:
    states, outs = _records(1.0, 5)
    s, ps = _structure_and_start()
    r3, r4 = transient_fit(s, outs, ps, state_records=states)
    note = r3.diagnostics["equation_error_start"]
    assert note["used"] and note["j_equation_error"] < note["j_start"]
    assert r4 is not None and r4.diagnostics["equation_error_start"] == note
    for k in GRADED:
        assert abs(r3.estimate(k).value / TRUTH[k] - 1) < 5e-3, k
