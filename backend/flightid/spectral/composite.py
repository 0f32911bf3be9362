"""COMPOSITE: one response from n_w window lengths (docs/method.md §2.3, 4.1, closed form, p = 2).

At each frequency, over the windows valid there (4 pi / T_win <= w <= w_max)::

    W_i = (eps_min / eps_i)^2,          eps_min = min_i eps_i
    G_c = sum_i W_i G_i / sum_i W_i     for G_xx, G_yy, Re G_xy, Im G_xy (conditioned ones for MISO)
    |G_xy,c| clipped to sqrt(G_xx,c G_yy,c)
    H_c = G_xy,c / G_xx,c,  gamma^2_c = |G_xy,c|^2 / (G_xx,c G_yy,c),  eps_c = min_i eps_i

so eps_c is never worse than the best valid window and the composite band is the union of the
windows' valid bands. Window lengths (:func:`window_lengths`): T_max = min(T_rec,min / 2,
4 pi / w_min) (the whole shortest record when the records are padded), T_min = 20 * 2 pi / w_max
clipped to [T_max / 8, T_max], n_w log-spaced.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from flightid.errors import FlightIdError
from flightid.spectral.conditioning import COND_MAX, condition
from flightid.spectral.response import FrequencyResponse
from flightid.spectral.spectra import SpectralMatrix, coherence, random_error

N_WINDOWS: int = 5
WEIGHT_EXPONENT: float = 2.0
EPS_FLOOR: float = 1e-12


def window_lengths(
    record_lengths_s: Sequence[float], band_radps: tuple[float, float], n_windows: int = N_WINDOWS,
    *, padded: bool = False,
) -> tuple[float, ...]:
    """The n_w window lengths (s), log-spaced from T_min to T_max (docs/method.md §2.3).

    T_max = min(shortest record / 2, 4 pi / w_min): just long enough to reach w_min when the
    records allow it. ``padded`` (records held at their trim values half a window past each end,
    :func:`flightid.spectral.spectra.spectral_matrices` ``pad_ends``): T_max = the shortest record,
    because every segment position is then available and the longest window is the one that
    smooths a lightly damped mode least (main lobe +-4 pi / T), which is what a sweep passing the
    Dutch roll in a few seconds needs. T_min = 20 periods of w_max, but at least T_max / 8
    and at most T_max: the spread stays a factor 8, since a window much shorter than the
    longest smooths a lightly damped mode away (with T_min = 6.3 s instead of 18.75 s on 150 s
    sweeps the identified Nr of the full synthetic campaign is 10-16 % too large at TP2-TP5, TP3L,
    0.5-8 % with 18.75 s).
    """
    lo, hi = band_radps
    t_rec = float(min(record_lengths_s))
    if t_rec <= 0:
        raise FlightIdError("bad_record", "records must have a positive length")
    t_max = t_rec if padded else min(t_rec / 2.0, 4.0 * np.pi / lo)
    t_min = float(np.clip(20.0 * 2.0 * np.pi / hi, t_max / 8.0, t_max))
    if n_windows == 1:
        return (t_max,)
    return tuple(float(t) for t in np.geomspace(t_min, t_max, n_windows))


def combine(
    gxx: NDArray[np.float64],
    gyy: NDArray[np.float64],
    gxy: NDArray[np.complex128],
    eps: NDArray[np.float64],
    valid: NDArray[np.bool_],
    p: float = WEIGHT_EXPONENT,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.complex128], NDArray[np.complex128],
           NDArray[np.float64], NDArray[np.float64]]:
    """Closed-form composite (docs/method.md §4.1) over axis 0 (windows) of arrays (n_w, n_f, ...).

    ``valid`` is (n_w, n_f). Returns (G_xx,c, G_yy,c, G_xy,c, H_c, gamma^2_c, eps_c); entries
    where no window is valid are NaN.
    """
    v = valid.reshape(valid.shape + (1,) * (eps.ndim - valid.ndim))
    e = np.where(v, np.maximum(eps, EPS_FLOOR), np.inf)  # noise-free data: eps = 0 in every window
    e_min = e.min(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):  # frequencies with no valid window -> NaN
        W = np.where(v, (e_min / e) ** p, 0.0)
        sw = W.sum(axis=0)
        sw = np.where(sw > 0, sw, np.nan)
        cxx = (W * gxx).sum(axis=0) / sw
        cyy = (W * gyy).sum(axis=0) / sw
        cxy = (W * gxy).sum(axis=0) / sw
        lim = np.sqrt(cxx * cyy)
        mag = np.abs(cxy)
        cxy = np.where(mag > lim, cxy * lim / np.where(mag > 0, mag, 1.0), cxy)
        h = cxy / cxx
    g2 = np.where(np.isnan(sw), np.nan, coherence(cxx, cyy, cxy))
    return cxx, cyy, cxy, h, g2, np.where(np.isinf(e_min), np.nan, e_min)


def composite_arrays(
    spectra: Sequence[SpectralMatrix],
    inputs: Sequence[str],
    outputs: Sequence[str],
    *,
    cond_max: float = COND_MAX,
    p: float = WEIGHT_EXPONENT,
) -> dict[str, NDArray[Any]]:
    """Composite of the windows' conditioned spectra as arrays (freq, output, input), on the union
    band only: keys freq_radps, H, coherence, random_error, multiple_coherence (freq, output),
    flagged (freq,), Gii_r and Gyy_r (composite conditioned autospectra, per Hz). The composite
    multiple coherence uses the same closed form, its own weights from eps(gamma^2_y:x, n_d).
    ``flagged``: some valid window has an ill-conditioned input matrix (cond > ``cond_max``)."""
    if not spectra:
        raise FlightIdError("no_windows", "no window spectra given")
    cs = [condition(s, inputs, outputs, cond_max=cond_max) for s in spectra]
    valid = np.stack([c.valid for c in cs])
    gxx, gyy, _, h, g2, eps = combine(
        np.stack([c.Gii_r for c in cs]),
        np.stack([c.Gyy_r for c in cs]),
        np.stack([c.Giy_r for c in cs]),
        np.stack([c.random_error for c in cs]),
        valid,
        p,
    )
    mult = np.stack([c.multiple_coherence for c in cs])
    band = valid.any(axis=0)
    # weights only on the union band: elsewhere no window is valid and e_min would be inf
    v = valid[:, band, None]
    n_d = np.array([c.n_d for c in cs])[:, None, None]
    e_m = np.where(v, EPS_FLOOR + random_error(mult[:, band], n_d), np.inf)
    W = np.where(v, (e_m.min(axis=0) / e_m) ** p, 0.0)
    mult_c = (W * mult[:, band]).sum(axis=0) / W.sum(axis=0)
    flagged = cast(NDArray[np.bool_], (np.stack([c.ill_conditioned for c in cs]) & valid).any(axis=0))
    return {
        "freq_radps": spectra[0].freq_radps[band], "H": h[band], "coherence": g2[band],
        "random_error": eps[band], "multiple_coherence": mult_c, "flagged": flagged[band],
        "Gii_r": gxx[band], "Gyy_r": gyy[band],
    }


def composite_responses(
    spectra: Sequence[SpectralMatrix],
    inputs: Sequence[str],
    outputs: Sequence[str],
    *,
    units: dict[str, str] | None = None,
    cond_max: float = COND_MAX,
    p: float = WEIGHT_EXPONENT,
) -> dict[tuple[str, str], FrequencyResponse]:
    """Composite responses (output, input) -> FrequencyResponse over the windows of ``spectra``.

    One input: SISO spectra, method ``direct``, ordinary coherence. Several inputs: each window is
    conditioned on all inputs first (docs/method.md §3) and the conditioned spectra G_ii.r, G_yy.r,
    G_iy.r are composited; method ``conditioned``, partial coherence, n_d reduced by n_c - 1.
    The result holds only the union of the windows' valid bands.
    """
    units = units or {}
    c = composite_arrays(spectra, inputs, outputs, cond_max=cond_max, p=p)
    method, cmethod = ("direct", "ordinary") if len(inputs) == 1 else ("conditioned", "partial")
    windows = tuple(s.window_s for s in spectra)
    out = {}
    for k, y in enumerate(outputs):
        for i, x in enumerate(inputs):
            out[(y, x)] = FrequencyResponse(
                c["freq_radps"], c["H"][:, k, i], c["coherence"][:, k, i],
                c["random_error"][:, k, i], x, y, method, windows, units.get(x, ""),
                units.get(y, ""), cmethod, tuple(u for u in inputs if u != x), c["flagged"],
            )
    return out


def pair_coherences(
    spectra: Sequence[SpectralMatrix], names: Sequence[str], *, p: float = WEIGHT_EXPONENT
) -> tuple[NDArray[np.float64], dict[tuple[str, str], NDArray[np.float64]], dict[str, NDArray[np.float64]]]:
    """Composite ordinary coherence of every ordered pair of ``names`` and their composite
    autospectra (per Hz), on the union band: (freq_radps, {(a, b): gamma^2_ab}, {a: G_aa}).

    Used for the input cross-correlation report (paper Figs. 9-11) and the ``auto`` method choice.
    gamma^2_ab is composited with the weights of a as input, so (a, b) and (b, a) can differ
    slightly."""
    coh: dict[tuple[str, str], NDArray[np.float64]] = {}
    auto: dict[str, NDArray[np.float64]] = {}
    freq = spectra[0].freq_radps
    for a in names:
        others = [b for b in names if b != a] or [a]
        c = composite_arrays(spectra, [a], others, p=p)
        freq = c["freq_radps"]
        auto[a] = c["Gii_r"][:, 0, 0]
        for k, b in enumerate(others):
            if b != a:
                coh[(a, b)] = c["coherence"][:, k, 0]
    return freq, coh, auto
