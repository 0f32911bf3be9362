"""Input cross-correlation report (paper Section II.C, Figs. 9-11; docs/method.md §3).

For the surfaces of one record (or the records of one flowpath): composite surface-to-surface
coherence gamma^2_ab(w) and autospectra G_aa(w), the band-average coherence of each pair (mean over
the log-spaced grid, i.e. a log-frequency average) and the autospectrum of each surface relative to
the primary (most excited) one. Recommendation, on the largest pair average avg
(:func:`flightid.spectral.conditioning.recommend_method`, the same rule ``method="auto"`` uses):

* ``"direct"``       avg <= ``DIRECT_MAX`` = 0.1: SISO responses per surface are not biased by the
  other surfaces' motion enough to matter;
* ``"conditioned"``  avg <= ``GUIDELINE`` = 0.5 (the paper's "low correlation", (gamma^2)_ave <= 0.5,
  and the limit of reliable conditioning, docs/method.md §3): multi-input conditioning;
* ``"jio"``          avg > 0.5 and references are available (the paper's case: the roll-sweep
  flaperons and rudder); without references the report says ``"conditioned"`` with
  ``reliable = False``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flightid.errors import FlightIdError
from flightid.spectral import BAND_RADPS, flowpath_spectra
from flightid.spectral.composite import N_WINDOWS, pair_coherences
from flightid.spectral.conditioning import DIRECT_MAX, GUIDELINE, recommend_method
from flightid.spectral.spectra import N_FREQ, OVERLAP, WINDOW, record_name

__all__ = ["CorrelationReport", "DIRECT_MAX", "GUIDELINE", "input_correlation",
           "input_correlation_per_record"]


def _pair_key(pair: tuple[str, str]) -> str:
    return f"{pair[0]}/{pair[1]}"


@dataclass(frozen=True)
class CorrelationReport:
    """Cross-control correlation of ``surfaces`` (see module docstring for the thresholds).

    ``coherence[(a, b)]``: composite gamma^2 between surfaces a and b on ``freq_radps`` (rad/s);
    ``autospectrum_db[a]``: 10 log10 G_aa (G per Hz, in the record units squared);
    ``average_coherence[(a, b)]`` over ``band_radps``; ``autospectrum_ratio_db[a]``: band-mean
    G_aa (dB) relative to ``primary``. ``records``: names of the records analysed.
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
    records: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: arrays as lists, pair keys written ``"a/b"`` (coherence of b with a)."""
        return {
            "freq_radps": self.freq_radps.tolist(),
            "surfaces": list(self.surfaces),
            "coherence": {_pair_key(k): v.tolist() for k, v in self.coherence.items()},
            "autospectrum_db": {k: v.tolist() for k, v in self.autospectrum_db.items()},
            "average_coherence": {_pair_key(k): v for k, v in self.average_coherence.items()},
            "band_radps": list(self.band_radps),
            "primary": self.primary,
            "autospectrum_ratio_db": dict(self.autospectrum_ratio_db),
            "max_average_coherence": self.max_average_coherence,
            "recommendation": self.recommendation,
            "reliable": self.reliable,
            "reason": self.reason,
            "records": list(self.records),
            "guideline": GUIDELINE,
            "direct_max": DIRECT_MAX,
        }


def input_correlation(
    records: Sequence[object],
    dt_s: float | None,
    surfaces: Sequence[str],
    *,
    references: Sequence[str] | None = None,
    primary: str | None = None,
    band_radps: tuple[float, float] = BAND_RADPS,
    n_windows: int = N_WINDOWS,
    window: str = WINDOW,
    overlap: float = OVERLAP,
    n_freq: int = N_FREQ,
) -> CorrelationReport:
    """Correlation report of ``surfaces`` over the records given (``Record`` objects or dicts of
    channels; ``dt_s`` None takes the Records' sample time). Give one record for a per-record
    report (:func:`input_correlation_per_record`). ``references`` only matters for the
    recommendation (JIO needs them)."""
    surfaces = list(dict.fromkeys(surfaces))
    if len(surfaces) < 2:
        raise FlightIdError("no_surfaces", "a correlation report needs at least two surfaces",
                            field="surfaces")
    spectra = flowpath_spectra(records, dt_s, surfaces, band_radps=band_radps,
                               n_windows=n_windows, window=window, overlap=overlap, n_freq=n_freq)
    freq, coh, gaa = pair_coherences(spectra, surfaces)
    auto = {a: 10.0 * np.log10(np.maximum(v, 1e-300)) for a, v in gaa.items()}
    mean_auto = {a: float(np.mean(auto[a])) for a in surfaces}
    primary = primary or max(surfaces, key=lambda a: mean_auto[a])
    if primary not in surfaces:
        raise FlightIdError("bad_primary", f"primary {primary!r} is not one of {surfaces}",
                            field="primary")
    ratio = {a: mean_auto[a] - mean_auto[primary] for a in surfaces}
    avg = {k: float(np.mean(v)) for k, v in coh.items()}  # log grid: log-frequency average
    top = max(avg.values(), default=0.0)
    rec, reliable, why = recommend_method(top, bool(references))
    return CorrelationReport(freq, tuple(surfaces), coh, auto, avg,
                             (float(freq[0]), float(freq[-1])), primary, ratio, top, rec,
                             reliable, why,
                             tuple(record_name(r, i) for i, r in enumerate(records)))


def input_correlation_per_record(
    records: Sequence[object], dt_s: float | None, surfaces: Sequence[str], **kwargs: Any
) -> list[CorrelationReport]:
    """One :func:`input_correlation` report per record (paper Figs. 9-11 are per record)."""
    return [input_correlation([r], dt_s, surfaces, **kwargs) for r in records]
