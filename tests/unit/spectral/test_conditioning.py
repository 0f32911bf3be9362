"""Multi-input conditioning with two partially correlated inputs (docs/method.md §3; 16)."""

from __future__ import annotations

import numpy as np
from scipy import signal
from synth import DT_S, errors_db_deg, simulate, sweep, tf_eval

from flightid.spectral.composite import composite_responses, window_lengths
from flightid.spectral.conditioning import condition
from flightid.spectral.spectra import spectral_matrices

N1, D1 = [8.0], [1.0, 2.0]
N2, D2 = [-10.0, 0.0], [1.0, 3.0, 9.0]


def _spectra():
    recs = []
    for s in range(4):
        x1 = sweep(120.0, seed=s, dwell_periods=1)
        rng = np.random.default_rng(50 + s)
        ind = signal.lfilter(*signal.bilinear([20.0], [1.0, 20.0], fs=64), rng.standard_normal(x1.size))
        x2 = 0.9 * simulate(signal.TransferFunction([1.0], [0.2, 1.0]), x1) + 0.5 * ind / np.std(ind)
        y = (simulate(signal.TransferFunction(N1, D1), x1) + simulate(signal.TransferFunction(N2, D2), x2)
             + 0.1 * rng.standard_normal(x1.size))
        recs.append(np.stack([x1, x2, y], 1))
    return spectral_matrices(recs, DT_S, window_lengths([120.0] * 4, (0.3, 20.0)),
                             channels=["x1", "x2", "y"])


SPECTRA = _spectra()


def test_conditioned_responses_recover_truth_where_siso_is_biased() -> None:
    c = composite_responses(SPECTRA, ["x1", "x2"], ["y"])
    siso = composite_responses(SPECTRA, ["x1"], ["y", "x2"])
    w = c[("y", "x1")].freq_radps
    in_coh = siso[("x2", "x1")].coherence
    s_db, _ = errors_db_deg(siso[("y", "x1")].response, tf_eval(N1, D1, w))
    c_db, c_deg = errors_db_deg(c[("y", "x1")].response, tf_eval(N1, D1, w))
    bad = np.abs(s_db) > 3.0
    print(f"band-average input coherence {in_coh.mean():.2f}; SISO off > 3 dB at {bad.sum()} points")
    print(" w_radps  in_coh  siso_dB  cond_dB cond_deg  partial_coh")
    for i in range(0, w.size, 20):
        print(f"{w[i]:7.2f}  {in_coh[i]:.2f}  {s_db[i]:+7.2f}  {c_db[i]:+6.2f}  {c_deg[i]:+6.2f}  "
              f"{c[('y', 'x1')].coherence[i]:.3f}")
    print(f"conditioned max err where SISO bad: {np.abs(c_db[bad]).max():.2f} dB {np.abs(c_deg[bad]).max():.2f} deg")
    assert 0.5 < in_coh.mean() < 0.75
    assert bad.sum() > 10
    assert np.abs(c_db[bad]).max() < 1.0 and np.abs(c_deg[bad]).max() < 5.0
    assert c[("y", "x1")].method == "conditioned" and c[("y", "x1")].conditioned_on == ("x2",)


def test_augmented_inverse_matches_explicit_schur_complements() -> None:
    """Closed form vs the definitions G_ab.r = G_ab - G_ar G_rr^-1 G_rb, gamma^2 = |G_iy.r|^2/(..)."""
    s = SPECTRA[2]
    cs = condition(s, ["x1", "x2"], ["y"])
    G = s.G
    for i, r in ((0, 1), (1, 0)):
        gii = G[:, i, i] - G[:, i, r] * G[:, r, i] / G[:, r, r]
        gyy = G[:, 2, 2] - G[:, 2, r] * G[:, r, 2] / G[:, r, r]
        giy = G[:, i, 2] - G[:, i, r] * G[:, r, 2] / G[:, r, r]
        np.testing.assert_allclose(cs.Gii_r[:, 0, i], gii.real, rtol=1e-8)
        np.testing.assert_allclose(cs.Gyy_r[:, 0, i], gyy.real, rtol=1e-8)
        np.testing.assert_allclose(cs.Giy_r[:, 0, i], giy, rtol=1e-8)
        np.testing.assert_allclose(cs.H[:, 0, i], giy / gii, rtol=1e-8)
        np.testing.assert_allclose(cs.partial_coherence[:, 0, i],
                                   np.abs(giy) ** 2 / (gii.real * gyy.real), rtol=1e-8, atol=1e-12)
    # the augmented-matrix closed form: gamma^2_iy.r = |P_iy|^2 / (P_ii P_yy), P = inv(G_aug)
    P = np.linalg.inv(G)
    for i in range(2):
        pc = np.abs(P[:, i, 2]) ** 2 / (P[:, i, i].real * P[:, 2, 2].real)
        np.testing.assert_allclose(cs.partial_coherence[:, 0, i], pc, rtol=1e-7, atol=1e-10)
    h = np.linalg.solve(G[:, :2, :2], G[:, :2, 2:3])[:, :, 0]
    mult = np.real(np.sum(np.conj(G[:, :2, 2]) * h, axis=1)) / G[:, 2, 2].real
    np.testing.assert_allclose(cs.multiple_coherence[:, 0], mult, rtol=1e-10)
    assert cs.n_d == s.K_eq - 1
    print(f"cond range {cs.cond.min():.1f}-{cs.cond.max():.1f}; flagged {cs.ill_conditioned.mean():.2f}")


def test_one_input_conditioning_is_siso() -> None:
    s = SPECTRA[1]
    cs = condition(s, ["x1"], ["y"])
    np.testing.assert_allclose(cs.H[:, 0, 0], s.G[:, 0, 2] / s.G[:, 0, 0].real, rtol=1e-10)
    np.testing.assert_allclose(cs.partial_coherence[:, 0, 0],
                               np.abs(s.G[:, 0, 2]) ** 2 / (s.G[:, 0, 0] * s.G[:, 2, 2]).real, rtol=1e-8)
