"""JIO on an unstable plant under feedback with noise inside the loop (methods.md 5; 16.3)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal
from synth import DT_S, errors_db_deg, simulate, sweep, tf_eval

from flightid.errors import FlightIdError
from flightid.spectral.composite import composite_responses, window_lengths
from flightid.spectral.jio import jio_responses
from flightid.spectral.spectra import spectral_matrices

KP, WA = 10.0, 20.0  # proportional controller, first-order actuator 20/(s+20)
P_NUM, P_DEN = [1.0], [1.0, -1.0]  # bare plant 1/(s-1): unstable
T_REC, N_REC = 120.0, 12


def _closed_loop() -> signal.StateSpace:
    """States (x, surface); inputs (r, sensor noise n, disturbance d); outputs (y, u).

    x' = x + u + d,  u' = WA (-u + KP (r - x - n)); the measured y is x + n (noise fed back)."""
    A = np.array([[1.0, 1.0], [-WA * KP, -WA]])
    B = np.array([[0.0, 0.0, 1.0], [WA * KP, -WA * KP, 0.0]])
    return signal.StateSpace(A, B, np.eye(2), np.zeros((2, 3)))


def _spectra():
    cl = _closed_loop()
    band_pass = signal.bilinear([1.5, 0.0], [1.0, 1.5, 6.25], fs=1 / DT_S)  # disturbance near 2.5 rad/s
    recs = []
    for s in range(N_REC):
        r = sweep(T_REC, seed=s, dwell_periods=1)
        rng = np.random.default_rng(70 + s)
        n = 0.02 * rng.standard_normal(r.size)
        d = signal.lfilter(*band_pass, rng.standard_normal(r.size))
        d = 0.8 * d / np.std(d)
        yu = simulate(cl, np.stack([r, n, d], 1))
        recs.append(np.stack([r, yu[:, 1], yu[:, 0] + n], 1))
    return spectral_matrices(recs, DT_S, window_lengths([T_REC] * N_REC, (0.3, 20.0)),
                             channels=["r", "u", "y"])


SPECTRA = _spectra()


def test_jio_recovers_unstable_plant_where_direct_is_biased() -> None:
    """12 sweeps of 120 s. Over 0.5-15 rad/s: JIO within 1 dB / 5 deg of 1/(s-1); the direct u->y
    estimate off by more than 3 dB somewhere. Measured over 4 independent seed sets (this one is
    the worst): JIO max 0.90 dB / 4.56 deg, direct min-of-max 3.95 dB."""
    j = jio_responses(SPECTRA, ["r"], ["u"], ["y"])[("y", "u")]
    d = composite_responses(SPECTRA, ["u"], ["y"])[("y", "u")]
    w = j.freq_radps
    truth = tf_eval(P_NUM, P_DEN, w)
    j_db, j_deg = errors_db_deg(j.response, truth)
    d_db, d_deg = errors_db_deg(d.response, truth)
    band = (w >= 0.5) & (w <= 15.0)
    print(" w_radps  jio_dB jio_deg  coh_jio  direct_dB direct_deg")
    for i in range(0, w.size, 15):
        print(f"{w[i]:7.2f}  {j_db[i]:+6.2f} {j_deg[i]:+6.2f}   {j.coherence[i]:.3f}   {d_db[i]:+6.2f}  {d_deg[i]:+6.2f}")
    print(f"JIO max {np.abs(j_db[band]).max():.2f} dB {np.abs(j_deg[band]).max():.2f} deg; "
          f"direct max {np.abs(d_db[band]).max():.2f} dB")
    assert np.abs(j_db[band]).max() < 1.0 and np.abs(j_deg[band]).max() < 5.0
    assert np.abs(d_db[band]).max() > 3.0
    assert j.method == "jio" and j.coherence_method == "error-propagation" and j.conditioned_on == ("r",)


def test_jio_coherence_options() -> None:
    c = composite_responses(SPECTRA, ["r"], ["y", "u"])
    g_yr, g_ur = c[("y", "r")].coherence, c[("u", "r")].coherence
    ep = jio_responses(SPECTRA, ["r"], ["u"], ["y"])[("y", "u")]
    prod = jio_responses(SPECTRA, ["r"], ["u"], ["y"], coherence_method="product")[("y", "u")]
    mult = jio_responses(SPECTRA, ["r"], ["u"], ["y"], coherence_method="multiple")[("y", "u")]
    np.testing.assert_allclose(ep.coherence, g_yr * g_ur / (g_yr + g_ur - g_yr * g_ur), rtol=1e-9)
    np.testing.assert_allclose(prod.coherence, g_yr * g_ur, rtol=1e-12)
    # one reference: the multiple coherence is the ordinary one, composited with its own weights
    print(f"max |multiple - composite ordinary| = {np.abs(mult.coherence - g_yr).max():.4f}")
    np.testing.assert_allclose(mult.coherence, g_yr, atol=0.02)
    e_yr, e_ur = c[("y", "r")].random_error, c[("u", "r")].random_error
    np.testing.assert_allclose(ep.random_error, np.hypot(e_yr, e_ur), rtol=1e-9)
    assert np.all(prod.coherence <= ep.coherence + 1e-12)
    assert prod.coherence_method == "product" and mult.coherence_method == "multiple"


def test_mimo_jio_and_pseudo_inverse() -> None:
    """Two references, two surfaces, static mixing plus dynamics: exact T_yu from noise-free data;
    a third reference uses the pseudo-inverse and gives the same answer."""
    rng = np.random.default_rng(3)
    n = int(90 / DT_S)
    refs = [sweep(90.0, seed=k) for k in range(2)] + [rng.standard_normal(n)]
    refs[1] = refs[1][::-1].copy()
    u1 = refs[0] + 0.8 * refs[1]  # r3 excites nothing: its T_ur column is ~0
    u2 = 0.7 * refs[0] - 0.5 * refs[1]
    g11, g12 = ([2.0], [1.0, 2.0]), ([1.0], [1.0, 1.0, 4.0])
    y = simulate(signal.TransferFunction(*g11), u1) + simulate(signal.TransferFunction(*g12), u2)
    rec = np.stack(refs + [u1, u2, y], 1)
    sp = spectral_matrices([rec], DT_S, window_lengths([90.0], (0.5, 15.0)),
                           channels=["r1", "r2", "r3", "u1", "u2", "y"], band_radps=(0.5, 15.0))
    sq = jio_responses(sp, ["r1", "r2"], ["u1", "u2"], ["y"])
    fat = jio_responses(sp, ["r1", "r2", "r3"], ["u1", "u2"], ["y"])
    w = sq[("y", "u1")].freq_radps
    for key, (num, den) in ((("y", "u1"), g11), (("y", "u2"), g12)):
        for res in (sq, fat):
            e_db, e_deg = errors_db_deg(res[key].response, tf_eval(num, den, w))
            print(key, len(res[key].conditioned_on), f"max {np.abs(e_db).max():.3f} dB {np.abs(e_deg).max():.2f} deg")
            assert np.abs(e_db).max() < 0.3 and np.abs(e_deg).max() < 2.0
    with pytest.raises(FlightIdError):
        jio_responses(sp, ["r1"], ["u1", "u2"], ["y"])
