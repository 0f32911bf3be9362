"""SISO composite on a known 2nd-order system with output noise (docs/method.md §2, 4; 16)."""

from __future__ import annotations

import numpy as np
from scipy import signal
from synth import DT_S, errors_db_deg, simulate, sweep, tf_eval

from flightid.spectral.composite import combine, composite_responses, window_lengths
from flightid.spectral.conditioning import condition
from flightid.spectral.spectra import siso_response, spectral_matrices

NUM, DEN = [16.0], [1.0, 4.0, 16.0]  # omega_n = 4 rad/s, zeta = 0.5
T_REC, N_REC, NOISE = 150.0, 8, 0.1


def _spectra():
    recs = []
    for s in range(N_REC):
        x = sweep(T_REC, seed=s, dwell_periods=2)
        y = simulate(signal.TransferFunction(NUM, DEN), x)
        y = y + NOISE * np.random.default_rng(1000 + s).standard_normal(y.size)
        recs.append(np.stack([x, y], 1))
    wins = window_lengths([T_REC] * N_REC, (0.3, 20.0))
    return spectral_matrices(recs, DT_S, wins, channels=["x", "y"], band_radps=(0.3, 20.0))


SPECTRA = _spectra()


def test_second_order_composite_within_half_db_three_deg_where_coherent() -> None:
    """8 sweeps of 150 s (docs/method.md §12.1, 2 dwell periods) through 16/(s^2+4s+16), white output
    noise: composite within 0.5 dB and 3 deg of truth wherever coherence >= 0.8.

    Measured over 10 independent seed sets: max 0.43 dB, 2.9 deg (mean of maxima 0.31 dB, 1.9 deg).
    With 4 records of 90 s the random error alone (eps ~ 0.03 at gamma^2 = 0.8) exceeds this."""
    r = composite_responses(SPECTRA, ["x"], ["y"])[("y", "x")]
    d_db, d_deg = errors_db_deg(r.response, tf_eval(NUM, DEN, r.freq_radps))
    ok = r.coherence >= 0.8
    print(" w_radps  coh    eps    err_dB  err_deg")
    for i in range(0, r.freq_radps.size, 15):
        print(f"{r.freq_radps[i]:7.3f} {r.coherence[i]:.3f} {r.random_error[i]:.4f} {d_db[i]:+.3f} {d_deg[i]:+.2f}")
    print(f"coherent fraction {ok.mean():.2f}; max |err| {np.abs(d_db[ok]).max():.3f} dB "
          f"{np.abs(d_deg[ok]).max():.2f} deg")
    assert ok.mean() > 0.6 and (~ok).any()
    assert np.abs(d_db[ok]).max() < 0.5
    assert np.abs(d_deg[ok]).max() < 3.0
    assert r.method == "direct" and r.is_composite and len(r.windows_s) == 5


def test_composite_error_never_worse_than_best_window_and_band_is_union() -> None:
    r = composite_responses(SPECTRA, ["x"], ["y"])[("y", "x")]
    windows = [siso_response(s, "x", "y", valid_only=False) for s in SPECTRA]
    np.testing.assert_allclose(  # the composite's per-window errors are the SISO ones
        condition(SPECTRA[0], ["x"], ["y"]).random_error[:, 0, 0], windows[0].random_error, rtol=1e-6)
    windows_eps = [condition(s, ["x"], ["y"]).random_error[:, 0, 0] for s in SPECTRA]
    valid = np.stack([s.valid for s in SPECTRA])
    union = valid.any(axis=0)
    np.testing.assert_array_equal(r.freq_radps, SPECTRA[0].freq_radps[union])
    eps = np.where(valid, np.stack(windows_eps), np.inf)[:, union]
    best = eps.min(axis=0)
    print(f"max (eps_c - best window eps) = {np.max(r.random_error - best):.2e}")
    assert np.all(r.random_error <= best)
    assert r.freq_radps[0] == SPECTRA[0].freq_radps[SPECTRA[-1].valid][0]


def test_combine_single_window_is_identity_and_windows_follow_rules() -> None:
    s = SPECTRA[2]
    g = s.G
    eps = np.full(s.freq_radps.shape, 0.1)
    gxx, gyy, gxy, h, g2, e = combine(g[None, :, 0, 0].real, g[None, :, 1, 1].real, g[None, :, 0, 1],
                                      eps[None], s.valid[None])
    np.testing.assert_allclose(h[s.valid], (g[:, 0, 1] / g[:, 0, 0])[s.valid], rtol=1e-12)
    assert np.all(np.isnan(h[~s.valid]))
    wins = window_lengths([90.0, 120.0], (0.3, 20.0))
    print("windows for 90 s records, 0.3-20 rad/s:", np.round(wins, 2))
    assert max(wins) <= 45.0 and max(wins) <= 4 * np.pi / 0.3 + 1e-9
    assert min(wins) == np.clip(40 * np.pi / 20.0, max(wins) / 8, max(wins))
    assert len(wins) == 5
