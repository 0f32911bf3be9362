"""The fit band of a frequency response: where its coherence supports a fit (docs/method.md §7).

Rule: the band runs from the first to the last stretch of at least :data:`MIN_RUN_POINTS` grid
points with coherence gamma^2 >= 0.6 (:data:`flightid.identify.cost.MIN_COHERENCE`); inside it,
points below 0.6 get zero weight (:func:`band_coherence`), so a coherence dip near a lightly
damped mode (the Dutch roll notch a yaw damper puts into the rudder) neither cuts the band short
nor biases the fit. A response is fitted only if its band spans at least a factor
:data:`MIN_BAND_RATIO`. On the synthetic lateral sweeps the longest contiguous coherent band
ended near 2 rad/s for most responses (below the Dutch roll), which left Yv and Lv 35-40 % off at
300 KIAS; this rule brings them within 5 %.

Examples
--------
>>> import numpy as np
>>> w = np.geomspace(0.3, 20.0, 40)
>>> g2 = np.where((w > 2.0) & (w < 2.3), 0.3, 0.9)   # a notch at the Dutch roll
>>> lo, hi = fit_band(w, g2)
>>> float(lo), float(hi)
(0.3, 20.0)
>>> band_problem((lo, hi)) is None, band_problem((1.0, 2.0))
(True, 'coherent band 1.00-2.00 rad/s is narrower than a factor 3')
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flightid.identify.cost import MIN_COHERENCE

MIN_BAND_RATIO: float = 3.0
"""A response is fitted only where its fit band spans at least this frequency ratio."""
MIN_RUN_POINTS: int = 8
"""A stretch of good coherence counts for the fit band when it holds this many grid points
(about 12 % in frequency on the 300-point grid), so single noisy points do not stretch it."""


def fit_band(freq_radps: ArrayLike, coherence: ArrayLike, min_coherence: float = MIN_COHERENCE,
             min_run: int = MIN_RUN_POINTS) -> tuple[float, float] | None:
    """(lo, hi) rad/s from the first to the last run of at least ``min_run`` points with
    coherence >= ``min_coherence``; None when there is no such run. A response shorter than
    ``min_run`` points needs every point coherent."""
    w = np.asarray(freq_radps, dtype=float)
    ok = np.append(np.asarray(coherence, dtype=float) >= min_coherence, False)
    need = max(2, min(min_run, w.size))
    runs, start = [], None
    for i, flag in enumerate(ok):
        if flag and start is None:
            start = i
        elif not flag and start is not None:
            if i - start >= need:
                runs.append((start, i - 1))
            start = None
    if not runs:
        return None
    return float(w[runs[0][0]]), float(w[runs[-1][1]])


def band_coherence(coherence: ArrayLike, min_coherence: float = MIN_COHERENCE
                   ) -> NDArray[np.float64]:
    """The coherence the cost weights with: points below ``min_coherence`` set to 0."""
    g2 = np.nan_to_num(np.asarray(coherence, dtype=float), nan=0.0)
    return np.where(g2 >= min_coherence, g2, 0.0)


def band_problem(band: tuple[float, float] | None) -> str | None:
    """Why a response with this fit band is not fitted (None when it is)."""
    if band is None:
        return "no coherent band"
    if band[1] / band[0] < MIN_BAND_RATIO:
        return (f"coherent band {band[0]:.2f}-{band[1]:.2f} rad/s is narrower than a factor "
                f"{MIN_BAND_RATIO:g}")
    return None
