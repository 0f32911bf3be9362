"""Input cross-correlation report (paper Section II.C, Figs. 9-11; methods.md 3).

For the surfaces of one record (or the records of one flowpath): composite surface-to-surface
coherence gamma^2_ab(w) and autospectra G_aa(w), the band-average coherence of each pair (mean over
the log-spaced grid, i.e. a log-frequency average) and the autospectrum of each surface relative to
the primary (most excited) one. Recommendation, on the largest pair average avg:

* ``"direct"``       avg <= ``DIRECT_MAX`` = 0.1: SISO responses per surface are not biased by the
  other surfaces' motion enough to matter;
* ``"conditioned"``  avg <= ``GUIDELINE`` = 0.5 (the paper's "low correlation", (gamma^2)_ave <= 0.5,
  and the limit of reliable conditioning, methods.md 3): multi-input conditioning;
* ``"jio"``          avg > 0.5 and references are available (the paper's case: the roll-sweep
  flaperons and rudder); without references the report says ``"conditioned"`` with
  ``reliable = False``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flightid.errors import FlightIdError
from flightid.spectral.composite import N_WINDOWS, composite_arrays, window_lengths
from flightid.spectral.spectra import N_FREQ, OVERLAP, WINDOW, spectral_matrices

DIRECT_MAX: float = 0.1
GUIDELINE: float = 0.5


@dataclass(frozen=True)
class CorrelationReport:
    """Cross-control correlation of ``surfaces`` (see module docstring for the thresholds).

    ``coherence[(a, b)]``: composite gamma^2 between surfaces a and b on ``freq_radps``;
    ``autospectrum_db[a]``: 10 log10 G_aa (per Hz); ``average_coherence[(a, b)]`` over
    ``band_radps``; ``autospectrum_ratio_db[a]``: band-mean G_aa relative to ``primary`` (dB).
    """

    freq_radps: NDArray[np.float64]
    surfaces: tuple[str, ...]
    coherence: dict[tuple[str, str], NDArray[np.float64]]
    autospectrum_db: dict[str, NDArray[np.float64]]
    average_coherence: dict[tuple[str, str], float]
    band_radps: tuple[float, float]
    primary: str
    autospectrum_ratio_db: dict[str, float]
    max_average_coherence: float
    recommendation: str
    reliable: bool
    reason: str


def input_correlation(
    records: Sequence[Mapping[str, ArrayLike]],
    dt_s: float,
    surfaces: Sequence[str],
    *,
    references: Sequence[str] | None = None,
    primary: str | None = None,
    band_radps: tuple[float, float] = (0.3, 20.0),
    n_windows: int = N_WINDOWS,
    window: str = WINDOW,
    overlap: float = OVERLAP,
    n_freq: int = N_FREQ,
) -> CorrelationReport:
    """Correlation report of ``surfaces`` over the records given (one record for a per-record report)."""
    surfaces = list(surfaces)
    if not surfaces:
        raise FlightIdError("no_surfaces", "no surfaces given")
    lengths = [len(next(iter(r.values()))) * dt_s for r in records]
    wins = window_lengths(lengths, band_radps, n_windows)
    spectra = spectral_matrices(records, dt_s, wins, channels=surfaces, band_radps=band_radps,
                                n_freq=n_freq, window=window, overlap=overlap)
    coh: dict[tuple[str, str], NDArray[np.float64]] = {}
    auto: dict[str, NDArray[np.float64]] = {}
    freq = spectra[0].freq_radps
    for a in surfaces:
        others = [b for b in surfaces if b != a] or [a]
        c = composite_arrays(spectra, [a], others)
        freq = c["freq_radps"]
        auto[a] = 10.0 * np.log10(np.maximum(c["Gii_r"][:, 0, 0], 1e-300))
        for k, b in enumerate(others):
            if b != a:
                coh[(a, b)] = c["coherence"][:, k, 0]
    mean_auto = {a: float(np.mean(auto[a])) for a in surfaces}
    primary = primary or max(surfaces, key=lambda a: mean_auto[a])
    ratio = {a: mean_auto[a] - mean_auto[primary] for a in surfaces}
    avg = {k: float(np.mean(v)) for k, v in coh.items()}  # log grid: log-frequency average
    top = max(avg.values(), default=0.0)
    reliable = True
    if top <= DIRECT_MAX:
        rec, why = "direct", f"max average coherence {top:.2f} <= {DIRECT_MAX}"
    elif top <= GUIDELINE:
        rec, why = "conditioned", f"max average coherence {top:.2f} <= guideline {GUIDELINE}"
    elif references:
        rec, why = "jio", f"max average coherence {top:.2f} > guideline {GUIDELINE}, references available"
    else:
        rec, reliable = "conditioned", False
        why = f"max average coherence {top:.2f} > guideline {GUIDELINE} and no references: conditioning unreliable"
    return CorrelationReport(freq, tuple(surfaces), coh, auto, avg, (float(freq[0]), float(freq[-1])),
                             primary, ratio, top, rec, reliable, why)
