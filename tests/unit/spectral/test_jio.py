"""JIO on an unstable plant under feedback with noise inside the loop (docs/method.md §5; 16)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal
from synth import DT_S, errors_db_deg, simulate, sweep, tf_eval

from flightid.errors import FlightIdError
from flightid.spectral.composite import composite_responses, window_lengths
from flightid.spectral.jio import jio_responses
from flightid.spectral.spectra import SpectralMatrix, spectral_matrices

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


def _exact_spectra(T_ur: np.ndarray, T_yu: np.ndarray, w: np.ndarray, noise: float = 0.0
                   ) -> SpectralMatrix:
    """Spectral matrix of z = [r; u; y] with u = T_ur r, y = T_yu u (+ independent noise on u and
    y), references of unit density, mutually uncorrelated: G = conj(A) G_rr A^T, A = [I; T_ur;
    T_yu T_ur] (G[i, j] = E[Z_i* Z_j], docs/method.md §2.5)."""
    n_r = T_ur.shape[2]
    A = np.concatenate([np.broadcast_to(np.eye(n_r), (w.size, n_r, n_r)), T_ur, T_yu @ T_ur], axis=1)
    G = np.conj(A) @ np.swapaxes(A, 1, 2)
    n_z = A.shape[1]
    G = G + noise * np.diag([0.0] * n_r + [1.0] * (n_z - n_r))
    names = tuple(f"r{i + 1}" for i in range(n_r)) + tuple(
        f"u{i + 1}" for i in range(T_ur.shape[1])) + tuple(f"y{i + 1}" for i in range(T_yu.shape[1]))
    return SpectralMatrix(w, 20.0, G, names, 50, 40.0, np.ones(w.size, bool))


def test_mimo_jio_algebra_is_exact_on_exact_spectra() -> None:
    """T_yu = T_yr T_ur^-1 (square) and T_yr T_ur^+ (three references) reproduce a dynamic 2x2
    T_yu to 1e-10 from exact spectral matrices, with noise on the outputs and surfaces (it is
    uncorrelated with the references, so it only lowers the coherence); a rank-deficient T_ur is
    flagged."""
    w = np.geomspace(0.3, 20.0, 60)
    s = 1j * w[:, None, None]
    T_yu = np.concatenate([2.0 / (s + 2.0), 16.0 / (s * s + 4.0 * s + 16.0)], axis=2)  # (f, 1, 2)
    mix2 = np.array([[1.0, 0.8], [0.7, -0.5]])
    T_ur2 = mix2 * (20.0 / (s + 20.0))  # actuator dynamics on every path
    T_ur3 = np.concatenate([T_ur2, np.array([[0.3], [0.2]]) / (s + 5.0)], axis=2)
    for T_ur, n_r in ((T_ur2, 2), (T_ur3, 3)):
        spec = _exact_spectra(T_ur, T_yu, w, noise=0.05)
        refs = [f"r{i + 1}" for i in range(n_r)]
        res = jio_responses([spec], refs, ["u1", "u2"], ["y1"])
        for j, u in enumerate(("u1", "u2")):
            err = np.max(np.abs(res[("y1", u)].response / T_yu[:, 0, j] - 1.0))
            print(f"{n_r} references, y1/{u}: max relative error {err:.1e}; coherence "
                  f"{res[('y1', u)].coherence.min():.3f}-{res[('y1', u)].coherence.max():.3f}")
            assert err < 1e-10
            assert not res[("y1", u)].flagged.any()
            assert 0.0 < res[("y1", u)].coherence.min() < 1.0
    singular = _exact_spectra(np.broadcast_to(np.array([[1.0, 2.0], [0.5, 1.0]]), (w.size, 2, 2)),
                              T_yu, w, noise=0.05)
    assert jio_responses([singular], ["r1", "r2"], ["u1", "u2"], ["y1"])[("y1", "u1")].flagged.all()


def test_mimo_jio_and_pseudo_inverse() -> None:
    """Two references, two surfaces (static mixing), two first/second-order paths, noise-free:
    JIO within 0.3 dB and 2 deg of T_yu over 0.5-15 rad/s; a third reference that excites nothing
    goes through the pseudo-inverse and gives the same answer.

    As in flight, each reference is swept in its own record (120 s, 1 dwell period), so the
    references are uncorrelated (docs/method.md §5.1). Measured: 0.20 dB / 1.42 deg max over the
    four cases. Two designs that do NOT meet 0.3 dB / 2 deg, for the spectral estimate and not for
    the JIO algebra (which the test above checks exactly): a forward and a time-reversed sweep in
    one record cross at 3.2 rad/s, where the references are coherent (gamma^2 up to 0.95 in the
    25 s window): 3.9 dB there, and the crossing is flagged (asserted below); and a zeta = 0.25
    resonance at 2 rad/s is smoothed by the short windows' resolution (-3.1 dB in the 8.4 s
    window, -0.6 dB in the 25 s one, 1.2 dB in the composite)."""
    rng = np.random.default_rng(3)
    t_rec = 120.0
    n = int(t_rec / DT_S)
    g11, g12 = ([2.0], [1.0, 2.0]), ([16.0], [1.0, 4.0, 16.0])
    recs = []
    for k in range(2):
        sw = sweep(t_rec, seed=k, dwell_periods=1)
        refs = [sw, 0.0 * sw] if k == 0 else [0.0 * sw, sw]
        refs.append(rng.standard_normal(n))  # r3 excites nothing: its T_ur column is ~0
        u1 = refs[0] + 0.8 * refs[1]
        u2 = 0.7 * refs[0] - 0.5 * refs[1]
        y = simulate(signal.TransferFunction(*g11), u1) + simulate(signal.TransferFunction(*g12), u2)
        recs.append(np.stack(refs + [u1, u2, y], 1))
    sp = spectral_matrices(recs, DT_S, window_lengths([t_rec] * 2, (0.3, 20.0)),
                           channels=["r1", "r2", "r3", "u1", "u2", "y"], band_radps=(0.3, 20.0))
    sq = jio_responses(sp, ["r1", "r2"], ["u1", "u2"], ["y"])
    fat = jio_responses(sp, ["r1", "r2", "r3"], ["u1", "u2"], ["y"])
    w = sq[("y", "u1")].freq_radps
    band = (w >= 0.5) & (w <= 15.0)
    for key, (num, den) in ((("y", "u1"), g11), (("y", "u2"), g12)):
        for res in (sq, fat):
            e_db, e_deg = errors_db_deg(res[key].response[band], tf_eval(num, den, w[band]))
            print(key, len(res[key].conditioned_on), f"max {np.abs(e_db).max():.3f} dB {np.abs(e_deg).max():.2f} deg")
            assert np.abs(e_db).max() < 0.3 and np.abs(e_deg).max() < 2.0
            assert not res[key].flagged[band].any()
    with pytest.raises(FlightIdError):
        jio_responses(sp, ["r1"], ["u1", "u2"], ["y"])

    # crossing sweeps in one record: coherent references near 3.2 rad/s are flagged
    r1 = sweep(90.0, seed=0)
    r2 = sweep(90.0, seed=1)[::-1].copy()
    u1, u2 = r1 + 0.8 * r2, 0.7 * r1 - 0.5 * r2
    y = simulate(signal.TransferFunction(*g11), u1) + simulate(signal.TransferFunction(*g12), u2)
    sp = spectral_matrices([np.stack([r1, r2, u1, u2, y], 1)], DT_S, window_lengths([90.0], (0.5, 15.0)),
                           channels=["r1", "r2", "u1", "u2", "y"], band_radps=(0.5, 15.0))
    flagged = jio_responses(sp, ["r1", "r2"], ["u1", "u2"], ["y"])[("y", "u1")]
    f_w = flagged.freq_radps[flagged.flagged]
    print(f"crossing sweeps: flagged {f_w.size} points, {f_w.min():.2f}-{f_w.max():.2f} rad/s")
    assert f_w.size > 0 and np.all((f_w > 2.0) & (f_w < 5.0))
