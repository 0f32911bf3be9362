"""The frequency-response engine: FRESPID -> MISOSA -> COMPOSITE -> JIO (methods.md 1-5).

Pure numpy/scipy; records come in as dicts of 1-D channel arrays (or 2-D arrays with ``channels``).

* :mod:`.spectra`       window-wise spectral matrices of all channels (per Hz), SISO H1, eps_r
* :mod:`.conditioning`  multi-input conditioning, partial and multiple coherence
* :mod:`.composite`     window lengths and the closed-form composite of the windows
* :mod:`.jio`           Joint Input/Output, T_yu = T_yr T_ur^-1
* :mod:`.response`      the :class:`FrequencyResponse` result type
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from flightid.errors import FlightIdError
from flightid.spectral.composite import N_WINDOWS, composite_responses, window_lengths
from flightid.spectral.jio import jio_responses
from flightid.spectral.response import FrequencyResponse
from flightid.spectral.spectra import N_FREQ, OVERLAP, WINDOW, SpectralMatrix, spectral_matrices

__all__ = [
    "FrequencyResponse",
    "SpectralMatrix",
    "composite_responses",
    "frequency_responses",
    "jio_responses",
    "spectral_matrices",
    "window_lengths",
]

METHODS = ("auto", "direct", "conditioned", "jio")


def frequency_responses(
    records: Sequence[Mapping[str, ArrayLike] | ArrayLike],
    dt_s: float,
    inputs: Sequence[str],
    outputs: Sequence[str],
    *,
    references: Sequence[str] | None = None,
    method: str = "auto",
    channels: Sequence[str] | None = None,
    band_radps: tuple[float, float] = (0.3, 20.0),
    n_windows: int = N_WINDOWS,
    window: str = WINDOW,
    overlap: float = OVERLAP,
    n_freq: int = N_FREQ,
    coherence_method: str = "error-propagation",
    units: dict[str, str] | None = None,
) -> dict[tuple[str, str], FrequencyResponse]:
    """Composite responses (output, input) -> FrequencyResponse of one flowpath's records.

    ``inputs`` are the surfaces (or any inputs); ``method``: ``direct`` (SISO per input),
    ``conditioned`` (MISO on all inputs), ``jio`` (needs ``references``), or ``auto``: the
    recommendation of :func:`flightid.checks.correlation.input_correlation` (direct when there is
    one input). Records: dicts of channels, or 2-D arrays whose columns ``channels`` names.
    """
    if method not in METHODS:
        raise FlightIdError("bad_method", f"method must be one of {METHODS}, got {method!r}", field="method")
    inputs, outputs, refs = list(inputs), list(outputs), list(references or [])
    if not inputs or not outputs:
        raise FlightIdError("no_channels", "give at least one input and one output")
    if channels is not None:
        records = [dict(zip(channels, np.asarray(r, float).T)) if not isinstance(r, Mapping) else r
                   for r in records]
    if method == "auto":
        if len(inputs) == 1 and not refs:
            method = "direct"
        else:
            from flightid.checks.correlation import input_correlation

            method = input_correlation(records, dt_s, inputs, references=refs, band_radps=band_radps,
                                       n_windows=n_windows, window=window, overlap=overlap,
                                       n_freq=n_freq).recommendation if len(inputs) > 1 else "jio"
    if method == "jio" and not refs:
        raise FlightIdError("no_references", "method 'jio' needs references", field="references")
    names = list(dict.fromkeys(inputs + outputs + (refs if method == "jio" else [])))
    lengths = [len(np.asarray(r[names[0]])) * dt_s for r in records]
    wins = window_lengths(lengths, band_radps, n_windows)
    spectra = spectral_matrices(records, dt_s, wins, channels=names, band_radps=band_radps,
                                n_freq=n_freq, window=window, overlap=overlap)
    if method == "jio":
        return jio_responses(spectra, refs, inputs, outputs, coherence_method=coherence_method,
                             units=units)
    if method == "conditioned":
        return composite_responses(spectra, inputs, outputs, units=units)
    out: dict[tuple[str, str], FrequencyResponse] = {}
    for x in inputs:
        out.update(composite_responses(spectra, [x], outputs, units=units))
    return out
