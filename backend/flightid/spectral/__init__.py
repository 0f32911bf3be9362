"""The frequency-response engine: FRESPID -> MISOSA -> COMPOSITE -> JIO (docs/method.md §1-5).

Pure numpy/scipy. Records come in as ``flightid.io.records.Record`` objects (anything with a
``channels`` mapping), dicts of 1-D channel arrays, or 2-D arrays with ``channels`` naming the
columns. Channel values are used in the units they carry (records: surfaces deg, rates deg/s,
angles deg, accelerations ft/s^2), so a response q/de is in (deg/s)/deg.

Entry point for one flowpath or one test point: :func:`frequency_responses`. For several methods
on the same data (e.g. direct and JIO overlays) compute the spectra once with
:func:`flowpath_spectra` and call :func:`responses_from_spectra` per method.

* :mod:`.flowpath`      records -> spectra -> responses by method (the functions re-exported here)
* :mod:`.spectra`       window-wise spectral matrices of all channels (per Hz), SISO H1, eps_r
* :mod:`.conditioning`  multi-input conditioning, partial and multiple coherence, method choice
* :mod:`.composite`     window lengths and the closed-form composite of the windows
* :mod:`.jio`           Joint Input/Output, T_yu = T_yr T_ur^-1
* :mod:`.response`      the :class:`FrequencyResponse` result type
"""

from flightid.spectral.composite import composite_responses, window_lengths
from flightid.spectral.flowpath import (
    BAND_RADPS,
    DT_REL_TOL,
    METHODS,
    at_trim_ends,
    auto_method,
    flowpath_spectra,
    frequency_responses,
    records_dt_s,
    responses_from_spectra,
)
from flightid.spectral.jio import jio_responses
from flightid.spectral.response import FrequencyResponse
from flightid.spectral.spectra import SpectralMatrix, spectral_matrices

__all__ = [
    "BAND_RADPS",
    "DT_REL_TOL",
    "METHODS",
    "FrequencyResponse",
    "SpectralMatrix",
    "at_trim_ends",
    "auto_method",
    "composite_responses",
    "flowpath_spectra",
    "frequency_responses",
    "jio_responses",
    "records_dt_s",
    "responses_from_spectra",
    "spectral_matrices",
    "window_lengths",
]
