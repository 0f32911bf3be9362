"""Window-wise spectra against scipy.signal and basic invariants (docs/method.md §2)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from flightid.errors import FlightIdError
from flightid.spectral.spectra import (
    siso_response,
    spectral_matrices,
    welch_equivalent_averages,
    window_samples,
)

FS = 64.0


def _signals(n: int = 64 * 120, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n)
    y = signal.lfilter([0.2, 0.1], [1.0, -0.7], x) + 0.3 * rng.standard_normal(n)
    return x, y


def test_matches_scipy_csd_and_coherence_at_fft_bins() -> None:
    """Single window, single record: our DFT-matrix path equals scipy.signal.csd/coherence.

    Same symmetric Hann window, same overlap (80 %: noverlap = L - S), detrend='constant'. Scaling:
    ours is one-sided per Hz exactly like scipy's density scaling (per rad/s = ours / (2 pi))."""
    x, y = _signals()
    L, S = 1024, int(round(0.2 * 1024))
    win = window_samples("hann", L)
    f, pxy = signal.csd(x, y, fs=FS, window=win, nperseg=L, noverlap=L - S, detrend="constant")
    _, pxx = signal.csd(x, x, fs=FS, window=win, nperseg=L, noverlap=L - S, detrend="constant")
    _, cxy = signal.coherence(x, y, fs=FS, window=win, nperseg=L, noverlap=L - S, detrend="constant")
    bins = slice(1, L // 2)  # interior bins: scipy does not double DC and Nyquist
    w = 2 * np.pi * f[bins]
    spec = spectral_matrices([np.stack([x, y], 1)], 1 / FS, [L / FS], channels=["x", "y"],
                             freq_radps=w, compute_invalid=True)[0]
    gxy, gxx = spec.G[:, 0, 1], spec.G[:, 0, 0].real
    r = siso_response(spec, "x", "y", valid_only=False)
    err_xy = np.max(np.abs(gxy - pxy[bins])) / np.max(np.abs(pxy[bins]))
    err_xx = np.max(np.abs(gxx - pxx[bins].real)) / np.max(pxx[bins].real)
    err_c = np.max(np.abs(r.coherence - cxy[bins]))
    print(f"K={spec.K} rel err Gxy {err_xy:.2e} Gxx {err_xx:.2e} coherence abs err {err_c:.2e}")
    assert spec.K == (x.size - L) // S + 1
    assert err_xy < 1e-10 and err_xx < 1e-10 and err_c < 1e-10


def test_records_are_averaged_without_crossing_joints() -> None:
    """Two records give the segment-count weighted mean of their separate spectra (docs/method.md §2.8)."""
    x1, y1 = _signals(64 * 60, seed=2)
    x2, y2 = _signals(64 * 90, seed=3)
    r1, r2 = np.stack([x1, y1], 1), np.stack([x2, y2], 1)
    kw = dict(channels=["x", "y"], band_radps=(0.5, 20.0), n_freq=50)
    a = spectral_matrices([r1], 1 / FS, [10.0], **kw)[0]
    b = spectral_matrices([r2], 1 / FS, [10.0], **kw)[0]
    ab = spectral_matrices([r1, r2], 1 / FS, [10.0], **kw)[0]
    assert ab.K == a.K + b.K
    np.testing.assert_allclose(ab.G, (a.K * a.G + b.K * b.G) / (a.K + b.K), rtol=1e-12, atol=1e-15)
    assert ab.K_eq == pytest.approx(a.K_eq + b.K_eq)


def test_welch_equivalent_number_for_hann_80_percent() -> None:
    """K_eq ~ 2.05 T_rec/T_win for Hann at 80 % overlap on long records (docs/method.md §2.7)."""
    L = 640
    S = int(round(0.2 * L))
    K = 500
    k_eq = welch_equivalent_averages(window_samples("hann", L), S, K)
    t_ratio = ((K - 1) * S + L) / L
    print(f"K={K}, K_eq={k_eq:.1f}, K_eq/(T_rec/T_win)={k_eq / t_ratio:.3f}")
    assert k_eq / t_ratio == pytest.approx(2.05, abs=0.03)


def test_valid_mask_and_bad_input() -> None:
    x, y = _signals(64 * 60)
    spec = spectral_matrices([{"x": x, "y": y}], 1 / FS, [20.0], channels=["x", "y"])[0]
    assert np.all(spec.valid == (spec.freq_radps >= 4 * np.pi / 20.0))
    with pytest.raises(FlightIdError) as err:
        spectral_matrices([{"x": x}], 1 / FS, [20.0], channels=["x", "y"])
    assert err.value.code == "missing_channel" and err.value.problem.channel == "y"
    with pytest.raises(FlightIdError):
        spectral_matrices([{"x": x, "y": y}], 1 / FS, [100.0], channels=["x", "y"])
    with pytest.raises(FlightIdError):
        spectral_matrices([{"x": x, "y": y}], 1 / FS, [20.0], channels=["x", "y"], window="nope")
    x_bad = x.copy()
    x_bad[5] = np.nan
    with pytest.raises(FlightIdError) as err:
        spectral_matrices([{"x": x_bad, "y": y}], 1 / FS, [20.0], channels=["x", "y"])
    assert err.value.problem.channel == "x"


@pytest.mark.parametrize("n", [8, 9, 720, 5761])
def test_hann_is_scipys_symmetric_hann(n: int) -> None:
    """numpy's Hann stands in for scipy.signal.get_window('hann', fftbins=False) (docs/method.md §2.1)."""
    np.testing.assert_allclose(window_samples("hann", n),
                               signal.get_window("hann", n, fftbins=False), rtol=0, atol=1e-15)
    np.testing.assert_allclose(window_samples("hamming", n),
                               signal.get_window("hamming", n, fftbins=False), rtol=0, atol=0)


@pytest.mark.parametrize("L", [9, 720, 1211, 5760])
def test_half_dft_by_angle_sums_equals_direct_trigonometry(L: int) -> None:
    """The block angle sums of half_dft equal cos/sin of every angle to rounding: an angle of
    up to 900 rad is itself rounded to 1e-13 rad, so the tolerance scales with the largest."""
    from flightid.spectral.spectra import half_dft

    freq = np.geomspace(0.3, 20.0, 300)
    c, s = half_dft(L, 1 / FS, tuple(freq.tolist()))
    t = (np.arange(L // 2, L) - (L - 1) / 2.0) / FS
    angle = np.outer(freq, t)
    tol = 4e-16 * max(1.0, float(np.abs(angle).max()))
    np.testing.assert_allclose(c, np.cos(angle), rtol=0, atol=tol)
    np.testing.assert_allclose(s, np.sin(angle), rtol=0, atol=tol)
    assert c.shape == (300, (L + 1) // 2) and not c.flags.writeable
