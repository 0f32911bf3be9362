"""FRESPID-like spectral matrices, one per window length (docs/method.md §2.1-2.9).

For a window of L = T_win/dt samples (Hann by default, docs/method.md §2.1), segments step by
S = round((1 - overlap) L) samples inside each record (never across a record joint, 2.8); each
segment has its mean removed, is windowed and transformed by a DFT matrix on one common
log-spaced grid (2.4)::

    X_k(w) = dt * sum_m w[m] x_k[m] exp(-j w m dt)
    G[i, j](w) = 2 / (U T_win) * (1/K) sum_k conj(X_k,i(w)) X_k,j(w),   U = mean(w^2)   (2.5)

so G is a ONE-SIDED DENSITY PER HZ (units^2/Hz), the same as scipy.signal.csd(scaling="density")
at its interior bins; divide by 2 pi for per rad/s. H and coherence do not depend on it. K is the
total segment count of all records of the flowpath; the number of averages n_d used in the random
error (2.7) is the Welch equivalent number K_eq (2.7 item 3), summed over records.

The whole matrix (inputs and outputs) is computed at once: per window length two real matrix
multiplies of half the window (the segments folded about their centre, even and odd parts, x the
cos and sin DFT matrices, :func:`half_dft`), then one batched X^H X product per frequency. Not a chirp-z transform (CIFER's, docs/method.md §2.4):
a chirp-z evaluates points equally spaced in frequency, and the log grid is not; its DFT matrix
product runs at most of the machine's float64 matrix-product peak (bench/bench_race.py).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flightid.errors import FlightIdError
from flightid.spectral.response import FrequencyResponse

N_FREQ: int = 300
"""Default number of points of the common log-spaced grid (docs/method.md §2.4: dw/w = 1.4 % over
0.3-20 rad/s)."""
OVERLAP: float = 0.8
WINDOW: str = "hann"
DFT_CACHE_SIZE: int = 6
"""DFT matrices kept (:func:`half_dft`): one campaign's 5 window lengths, about 50 MB for 150 s
records on the 300-point grid."""
DFT_CHUNK_ROWS: int = 8
"""Frequencies per step when :func:`half_dft` builds a matrix."""
MIN_COHERENCE_FLOOR: float = 1e-12
"""Coherence floor in the random-error formula, so eps_r stays finite (and JSON-safe)."""


def log_grid(band_radps: tuple[float, float], n_freq: int = N_FREQ) -> NDArray[np.float64]:
    """The common log-spaced frequency grid (rad/s), docs/method.md §2.4."""
    lo, hi = band_radps
    if not (0 < lo < hi):
        raise FlightIdError("bad_band", f"band must satisfy 0 < lo < hi rad/s, got {band_radps}")
    return np.geomspace(lo, hi, int(n_freq))


def window_samples(window: str | tuple[str | float, ...], n: int) -> NDArray[np.float64]:
    """Window of ``n`` samples by scipy.signal.get_window name, SYMMETRIC form (docs/method.md §2.1:
    Hann w[m] = 0.5 (1 - cos(2 pi m/(L-1)))).

    The default Hann is numpy's (equal to scipy's to 6e-16): importing scipy.signal for it alone
    costs more than a whole composite, so scipy is imported only for the other windows."""
    if window == "hann":
        return np.hanning(n)
    from scipy.signal import get_window

    try:
        return np.asarray(get_window(window, n, fftbins=False), dtype=float)
    except ValueError as err:
        raise FlightIdError("bad_window", f"unknown window {window!r}: {err}", field="window") from err


def welch_equivalent_averages(w: NDArray[np.float64], step: int, n_segments: int) -> float:
    """K_eq = K / (1 + 2 sum_{m=1}^{K-1} (1 - m/K) c_m^2), c_m = sum w[n]w[n+mS] / sum w^2
    (docs/method.md §2.7): the n_d of the random error for one record."""
    if n_segments <= 0:
        return 0.0
    e = float(w @ w)
    acc = 0.0
    for m in range(1, n_segments):
        lag = m * step
        if lag >= w.size:
            break
        c = float(w[:-lag] @ w[lag:]) / e
        acc += (1.0 - m / n_segments) * c * c
    return n_segments / (1.0 + 2.0 * acc)


@dataclass(frozen=True)
class SpectralMatrix:
    """Spectral matrix of all channels for ONE window length (docs/method.md §2.9).

    ``G[f, i, j]`` = one-sided cross-spectral density per Hz of channel i (conjugated) with channel
    j at ``freq_radps[f]`` (only where ``valid``, unless computed with ``compute_invalid``), so G_xy = G[:, x, y] and H1 = G_xy / G_xx. ``K`` is the total number of
    segments averaged; ``K_eq`` the Welch equivalent number of independent averages, the n_d used
    in the random error. ``valid``: 4 pi / T_win <= w <= band max and below Nyquist (2.3).
    """

    freq_radps: NDArray[np.float64]
    window_s: float
    G: NDArray[np.complex128]
    channels: tuple[str, ...]
    K: int
    K_eq: float
    valid: NDArray[np.bool_]

    def index(self, names: str | Sequence[str]) -> list[int]:
        names = [names] if isinstance(names, str) else list(names)
        missing = [n for n in names if n not in self.channels]
        if missing:
            raise FlightIdError(
                "missing_channel",
                f"channel(s) {missing} not in the spectra (have {list(self.channels)})",
                channel=missing[0],
            )
        return [self.channels.index(n) for n in names]

    def block(self, rows: Sequence[str], cols: Sequence[str]) -> NDArray[np.complex128]:
        """G sub-matrix (n_freq, len(rows), len(cols))."""
        return self.G[:, self.index(rows)][:, :, self.index(cols)]

    def auto(self, name: str) -> NDArray[np.float64]:
        i = self.index(name)[0]
        return self.G[:, i, i].real


def channels_of(record: object) -> Mapping[str, ArrayLike] | ArrayLike:
    """The channel mapping of a record: a ``flightid.io.records.Record`` (anything with a
    ``channels`` mapping; duck-typed so this layer does not import io), a dict of 1-D arrays, or a
    2-D array (samples, channels) returned as is."""
    ch = getattr(record, "channels", None)
    return ch if isinstance(ch, Mapping) else record  # type: ignore[return-value]


def record_name(record: object, index: int) -> str:
    """A record's name for messages (``Record.name``, else ``record <index>``)."""
    return str(getattr(record, "name", f"record {index}"))


def _as_matrix(
    record: object, channels: Sequence[str] | None,
    name: str | None = None,
) -> NDArray[np.float64]:
    record = channels_of(record)
    if isinstance(record, Mapping):
        if channels is None:
            raise FlightIdError("missing_channels", "channel names are needed for dict records")
        missing = [c for c in channels if c not in record]
        if missing:
            raise FlightIdError("missing_channel",
                                f"{name or 'record'} has no channel {missing[0]!r}"
                                f" (it has {sorted(record)})", channel=missing[0])
        cols = [np.asarray(record[c], dtype=float) for c in channels]
        if len({c.shape for c in cols}) != 1 or cols[0].ndim != 1:
            raise FlightIdError("ragged_record", "channels of one record must be 1-D of equal length")
        x = np.stack(cols, axis=1)
    else:
        x = np.asarray(record, dtype=float)
        if x.ndim != 2:
            raise FlightIdError("bad_record", f"a record array must be 2-D (samples, channels), got {x.shape}")
    if not np.all(np.isfinite(x)):
        bad = int(np.argwhere(~np.isfinite(x))[0, 1])
        raise FlightIdError("non_finite", "record holds NaN or inf samples",
                            channel=None if channels is None else channels[bad])
    return x


def spectral_matrices(
    records: Sequence[object],
    dt_s: float,
    windows_s: Sequence[float],
    *,
    channels: Sequence[str] | None = None,
    band_radps: tuple[float, float] = (0.3, 20.0),
    n_freq: int = N_FREQ,
    freq_radps: ArrayLike | None = None,
    window: str | tuple[str | float, ...] = WINDOW,
    overlap: float = OVERLAP,
    compute_invalid: bool = False,
    pad_ends: bool = False,
) -> list[SpectralMatrix]:
    """Spectral matrices of all ``channels`` for each window length in ``windows_s`` (s).

    ``records``: the records of one flowpath, each a ``Record``, a dict of 1-D channel arrays (then
    ``channels`` names them and fixes the order) or a 2-D array (samples, channels). They are averaged together
    (2.8). ``freq_radps`` overrides the log grid of ``band_radps``/``n_freq``. G is computed only
    where the window is valid (``SpectralMatrix.valid``) and holds the identity elsewhere, unless
    ``compute_invalid``.

    ``pad_ends``: each record is first extended by half a window at both ends, held at the mean
    of its first and last second (:func:`padded`), for records that start and end at trim. Without
    it the first and last half window of a record are seen only through the falling flank of the
    window, so whatever a sweep excites there (the mid band, near the record's end) is weighted
    unevenly across segments and a lightly damped mode comes out flattened. ``K_eq`` (n_d) scales
    the Welch count by the share of each segment's window energy on recorded samples
    (:func:`data_fraction`): padding adds no data.
    """
    if not dt_s > 0:
        raise FlightIdError("bad_dt", f"sample time must be positive, got {dt_s}", field="dt_s")
    if not 0.0 <= overlap < 1.0:
        raise FlightIdError("bad_overlap", f"overlap must be in [0, 1), got {overlap}", field="overlap")
    mats = [_as_matrix(r, channels, f"record {getattr(r, 'name', None)!r}" if hasattr(r, "name")
                       else f"record #{i + 1}") for i, r in enumerate(records)]
    if not mats:
        raise FlightIdError("no_records", "no records given")
    n_ch = mats[0].shape[1]
    if any(m.shape[1] != n_ch for m in mats):
        raise FlightIdError("bad_record", "all records must have the same channels")
    names = tuple(channels) if channels is not None else tuple(f"ch{i}" for i in range(n_ch))
    w_grid = log_grid(band_radps, n_freq) if freq_radps is None else np.asarray(freq_radps, float)
    hi = band_radps[1] if freq_radps is None else float(w_grid.max())
    out = []
    for t_win in windows_s:
        L = int(round(t_win / dt_s))
        if L < 8:
            raise FlightIdError("bad_window_length", f"window {t_win} s is shorter than 8 samples")
        step = max(1, int(round((1.0 - overlap) * L)))
        w = window_samples(window, L)
        U = float(np.mean(w * w))
        parts, K_eq = [], 0.0
        for x in mats:
            n_data = x.shape[0]
            if pad_ends:
                x = padded(x, L // 2, rate_samples=max(1, int(round(1.0 / dt_s))))
            k_i = (x.shape[0] - L) // step + 1 if x.shape[0] >= L else 0
            if k_i <= 0:
                continue
            parts.append((x, k_i))
            K_eq += welch_equivalent_averages(w, step, k_i) * (
                data_fraction(w, step, k_i, L // 2, n_data) if pad_ends else 1.0)
        K = sum(k for _, k in parts)
        if K == 0:
            raise FlightIdError(
                "window_too_long",
                f"window {t_win} s is longer than every record ({max(m.shape[0] for m in mats) * dt_s:.1f} s)",
            )
        # segments folded about their centre (sample m with L-1-m, see half_dft), written
        # once into (K, n_ch, n_up) from the record transposed to (channels, samples), time
        # innermost on both sides: the even part, segment mean removed, and the odd part (where
        # the mean cancels); the DFT products take their transposes without a copy
        n_up = (L + 1) // 2
        even, odd = np.empty((K, n_ch, n_up)), np.empty((K, n_ch, n_up))
        k0 = 0
        for x, k_i in parts:
            v = np.lib.stride_tricks.sliding_window_view(np.ascontiguousarray(x.T), L, axis=1)
            v = v[:, ::step][:, :k_i].transpose(1, 0, 2)  # (k_i, n_ch, L) view
            up, down = v[..., L // 2:], v[..., (L - 1) // 2::-1]
            e = even[k0:k0 + k_i]
            np.add(up, down, out=e)
            e -= 2.0 * v.mean(axis=2, keepdims=True)
            np.subtract(up, down, out=odd[k0:k0 + k_i])
            k0 += k_i
        w_up = w[L // 2:].copy()  # the window on the folded samples (half_dft)
        if L % 2:
            w_up[0] *= 0.5
        even *= w_up
        odd *= w_up
        valid = (w_grid >= 4.0 * np.pi / (L * dt_s)) & (w_grid <= hi) & (w_grid < np.pi / dt_s)
        # the DFT-matrix product is the whole cost: only where the window is valid, unless asked
        todo = np.ones(w_grid.size, bool) if compute_invalid else valid
        G = np.broadcast_to(np.eye(n_ch, dtype=complex), (w_grid.size, n_ch, n_ch)).copy()
        if todo.any():
            cw, sw = half_dft(L, dt_s, tuple(w_grid[todo].tolist()))
            # X / dt = C even - j S odd, assembled in one complex array (no complex temporaries)
            X = (cw @ even.reshape(K * n_ch, n_up).T).astype(complex)
            X.imag = sw @ odd.reshape(K * n_ch, n_up).T
            np.negative(X.imag, out=X.imag)
            X = X.reshape(-1, K, n_ch)
            G[todo] = np.conj(X.transpose(0, 2, 1)) @ X * (2.0 * dt_s / (U * L * K))
        out.append(SpectralMatrix(w_grid, L * dt_s, G, names, K, K_eq, valid))
    return out


@functools.lru_cache(maxsize=DFT_CACHE_SIZE)
def half_dft(L: int, dt_s: float, freq_radps: tuple[float, ...]
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(cos(w_k t_m), sin(w_k t_m)), each (n_f, (L + 1) // 2), read-only: the DFT matrix of one
    window length of L samples (``dt_s`` s, ``freq_radps`` rad/s) for the samples
    m >= (L - 1) / 2 only, t_m = (m - (L - 1) / 2) dt from the centre.

    The windows of :func:`window_samples` are symmetric (to rounding), so pairing sample m with
    L-1-m, sum_m w[m] x[m] e^{-j w t_m} = sum over the upper half of w[m] ((x[m] + x[L-1-m])
    cos(w t_m) - j (x[m] - x[L-1-m]) sin(w t_m)): half the multiply-adds and half the matrix;
    :func:`spectral_matrices` applies the window (halved at the centre sample of an odd L, which
    pairs with itself) to the folded segments, which are smaller than this matrix. Measured from
    the centre the transform lacks the factor e^{-j w (L-1) dt / 2} of the segment-start
    convention, common to all channels and segments at one frequency, which cancels in
    conj(X_i) X_j.

    With t_m = t_0 + (b B + i) dt the angle sums over blocks of B ~ sqrt(n) samples need the cos
    and sin of n_f (B + n / B) angles only, not of all n_f n: on a cold process the trigonometry
    and the first touch of fresh pages cost more than the products. Cached: the checks, both axes
    and every test point of a campaign use the same few window lengths."""
    n_up, f = (L + 1) // 2, np.asarray(freq_radps, float)[:, None]
    B = int(np.ceil(np.sqrt(n_up)))
    nb = -(-n_up // B)
    a = f * ((L // 2 - (L - 1) / 2.0 + np.arange(B)) * dt_s)  # (n_f, B) within a block
    c = f * (np.arange(nb) * (B * dt_s))  # (n_f, nb) block starts
    ca, sa, cc, sc = np.cos(a)[:, None], np.sin(a)[:, None], np.cos(c)[:, :, None], np.sin(c)[:, :, None]
    cw, sw = np.empty((f.shape[0], nb, B)), np.empty((f.shape[0], nb, B))
    for r in range(0, f.shape[0], DFT_CHUNK_ROWS):  # row chunks: the temporaries stay in cache
        k = slice(r, r + DFT_CHUNK_ROWS)
        np.multiply(cc[k], ca[k], out=cw[k])
        cw[k] -= sc[k] * sa[k]
        np.multiply(sc[k], ca[k], out=sw[k])
        sw[k] += cc[k] * sa[k]
    # row stride nb B >= n_up: the products take the views without a copy
    cw, sw = cw.reshape(f.shape[0], nb * B)[:, :n_up], sw.reshape(f.shape[0], nb * B)[:, :n_up]
    cw.flags.writeable = sw.flags.writeable = False
    return cw, sw


def padded(x: NDArray[np.float64], n_pad: int, rate_samples: int) -> NDArray[np.float64]:
    """``x`` (samples, channels) extended by ``n_pad`` samples at each end, held at the mean of its
    first and last ``rate_samples`` samples."""
    head = np.broadcast_to(x[:rate_samples].mean(axis=0), (n_pad, x.shape[1]))
    tail = np.broadcast_to(x[-rate_samples:].mean(axis=0), (n_pad, x.shape[1]))
    return np.concatenate([head, x, tail])


def data_fraction(w: NDArray[np.float64], step: int, n_segments: int, n_pad: int,
                  n_data: int) -> float:
    """Mean share of the window energy (sum w^2) that falls on recorded samples, over the
    segments of a record padded by ``n_pad`` samples at each end: a segment that is half padding
    carries about half a segment of information, so n_d counts it so."""
    cum = np.concatenate([[0.0], np.cumsum(w * w)])
    shift = np.arange(n_segments) * step
    lo = np.clip(n_pad - shift, 0, w.size)
    hi = np.clip(n_pad + n_data - shift, 0, w.size)
    return float(np.mean(np.where(hi > lo, cum[hi] - cum[np.minimum(lo, hi)], 0.0) / cum[-1]))


def random_error(coherence: ArrayLike, n_d: ArrayLike) -> NDArray[np.float64]:
    """eps_r = sqrt(1 - gamma^2) / (|gamma| sqrt(2 n_d)), docs/method.md §2.7 (gamma^2 floored at 1e-12)."""
    g2 = np.clip(np.asarray(coherence, dtype=float), MIN_COHERENCE_FLOOR, 1.0)
    return np.sqrt(1.0 - g2) / (np.sqrt(g2) * np.sqrt(2.0 * np.maximum(np.asarray(n_d, float), 1.0)))


def coherence(gxx: ArrayLike, gyy: ArrayLike, gxy: ArrayLike) -> NDArray[np.float64]:
    """gamma^2 = |G_xy|^2 / (G_xx G_yy), clipped to [0, 1] (docs/method.md §2.6)."""
    den = np.real(gxx) * np.real(gyy)
    g2 = np.abs(gxy) ** 2 / np.where(den > 0, den, np.inf)
    return np.clip(g2, 0.0, 1.0)


def siso_response(spec: SpectralMatrix, input: str, output: str, *, valid_only: bool = True,
                  input_unit: str = "", output_unit: str = "") -> FrequencyResponse:
    """Window-wise SISO H1 response, ordinary coherence and random error (docs/method.md §2.6-2.7)."""
    i, j = spec.index([input, output])
    gxx, gyy, gxy = spec.G[:, i, i].real, spec.G[:, j, j].real, spec.G[:, i, j]
    g2 = coherence(gxx, gyy, gxy)
    m = spec.valid if valid_only else np.ones(spec.freq_radps.shape, bool)
    return FrequencyResponse(
        spec.freq_radps[m], (gxy / np.where(gxx > 0, gxx, np.inf))[m], g2[m],
        random_error(g2, spec.K_eq)[m], input, output, "direct", (spec.window_s,),
        input_unit, output_unit, "ordinary",
    )
