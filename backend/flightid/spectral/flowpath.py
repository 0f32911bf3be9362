"""One flowpath through the engine: records -> window spectra -> composite responses by method
(docs/method.md §1-5). The functions here are re-exported by :mod:`flightid.spectral`, the
import path callers use; the package docstring says which to call when.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from flightid.errors import FlightIdError
from flightid.spectral.composite import (
    N_WINDOWS,
    composite_responses,
    pair_coherences,
    window_lengths,
)
from flightid.spectral.conditioning import recommend_method
from flightid.spectral.jio import jio_responses
from flightid.spectral.response import FrequencyResponse
from flightid.spectral.spectra import (
    N_FREQ,
    OVERLAP,
    WINDOW,
    SpectralMatrix,
    channels_of,
    spectral_matrices,
)

METHODS = ("auto", "direct", "conditioned", "jio")
BAND_RADPS: tuple[float, float] = (0.3, 20.0)
"""Default analysis band (rad/s)."""
DT_REL_TOL: float = 1e-6
"""Records analysed together must share the sample time within this relative tolerance."""

Records = Sequence[object]


def records_dt_s(records: Records, dt_s: float | None = None) -> float:
    """The common sample time (s): ``dt_s`` if given, else the records' ``dt_s`` (Record objects),
    which must agree within ``DT_REL_TOL``."""
    if dt_s is not None:
        return float(dt_s)
    dts = [d for d in (getattr(r, "dt_s", None) for r in records) if d is not None]
    if not dts or len(dts) != len(records):
        raise FlightIdError("missing_dt", "give dt_s: the records do not carry a sample time",
                            field="dt_s")
    d0 = float(dts[0])
    for r, d in zip(records, dts):
        if abs(float(d) - d0) > DT_REL_TOL * d0:
            raise FlightIdError("mixed_sample_time",
                                f"record {getattr(r, 'name', '?')} has dt {d} s, the first {d0} s:"
                                " resample to one rate first (docs/method.md §1)", field="dt_s")
    return d0


def _record_units(records: Records, names: Sequence[str]) -> dict[str, str]:
    units: dict[str, str] = {}
    for r in records:
        for k, v in (getattr(r, "units", None) or {}).items():
            if k in names:
                units.setdefault(k, str(v))
    return units


def _n_samples(record: object, first: str) -> int:
    ch = channels_of(record)
    if isinstance(ch, Mapping):
        if first not in ch:
            raise FlightIdError("missing_channel",
                                f"record {getattr(record, 'name', '')!r} has no channel {first!r}",
                                channel=first)
        return len(np.asarray(ch[first]))
    return int(np.asarray(ch).shape[0])


def at_trim_ends(records: Records) -> bool:
    """True when every record is a sweep by its metadata (``maneuver = sweep``, docs/formats.md §6):
    sweeps start and end with about 3 s of trim (docs/method.md §12), so padding their ends with the
    trim values adds no information and no step, and the windows may slide past the ends."""
    return bool(records) and all(
        str((getattr(r, "metadata", None) or {}).get("maneuver", "")) == "sweep" for r in records)


def flowpath_spectra(
    records: Records,
    dt_s: float | None,
    channels: Sequence[str],
    *,
    band_radps: tuple[float, float] = BAND_RADPS,
    n_windows: int = N_WINDOWS,
    window: str = WINDOW,
    overlap: float = OVERLAP,
    n_freq: int = N_FREQ,
    column_names: Sequence[str] | None = None,
    pad_ends: bool | None = None,
) -> list[SpectralMatrix]:
    """Spectral matrices of ``channels`` for the n_w window lengths chosen from the records'
    lengths and the band (docs/method.md §2.3): the FRESPID step for a set of records analysed together.

    ``column_names``: the column names when records are 2-D arrays. ``pad_ends``: the records
    start and end at trim, so they are held at their end values half a window past each end and
    the longest window is the whole record (:func:`window_lengths`); ``None`` (default) decides
    by :func:`at_trim_ends`.
    """
    if not records:
        raise FlightIdError("no_records", "no records given")
    dt = records_dt_s(records, dt_s)
    names = list(dict.fromkeys(channels))
    if column_names is not None:
        records = [dict(zip(column_names, np.asarray(channels_of(r), float).T))
                   if not isinstance(channels_of(r), Mapping) else r for r in records]
    lengths = [_n_samples(r, names[0]) * dt for r in records]
    if pad_ends is None:
        pad_ends = at_trim_ends(records)
    wins = window_lengths(lengths, band_radps, n_windows, padded=pad_ends)
    return spectral_matrices(records, dt, wins, channels=names, band_radps=band_radps,
                             n_freq=n_freq, window=window, overlap=overlap, pad_ends=pad_ends)


def auto_method(spectra: Sequence[SpectralMatrix], inputs: Sequence[str],
                references: Sequence[str]) -> tuple[str, str]:
    """(method, reason) chosen by ``auto``.

    With at least as many references as inputs: ``jio`` (closed-loop data: only JIO is unbiased by
    noise and turbulence fed back to the surfaces, docs/method.md §5). Otherwise one input -> ``direct``;
    several -> :func:`flightid.spectral.conditioning.recommend_method` on the largest band-average
    composite coherence between the inputs (the correlation report's rule; ``jio`` is then
    impossible, so above the guideline it says ``conditioned``, unreliable)."""
    if references and len(references) >= len(inputs):
        return "jio", f"{len(references)} references for {len(inputs)} inputs (closed loop)"
    if len(inputs) == 1:
        return "direct", "one input, no usable references"
    _, coh, _ = pair_coherences(spectra, inputs)
    top = max(float(np.mean(v)) for v in coh.values())
    method, _, why = recommend_method(top, False)
    return method, why


def responses_from_spectra(
    spectra: Sequence[SpectralMatrix],
    inputs: Sequence[str],
    outputs: Sequence[str],
    *,
    references: Sequence[str] = (),
    method: str = "direct",
    coherence_method: str = "error-propagation",
    units: dict[str, str] | None = None,
    keep_windows: bool = False,
) -> dict[tuple[str, str], FrequencyResponse]:
    """Composite responses (output, input) from window spectra by ``method`` (direct,
    conditioned, jio, or auto). ``keep_windows`` attaches the window-wise responses (same method)
    to each composite as ``window_responses``."""
    if method not in METHODS:
        raise FlightIdError("bad_method", f"method must be one of {METHODS}, got {method!r}",
                            field="method")
    refs = list(references)
    if method == "auto":
        method, _ = auto_method(spectra, inputs, refs)
    if method == "jio" and not refs:
        raise FlightIdError("no_references", "method 'jio' needs references", field="references")

    def run(sp: Sequence[SpectralMatrix]) -> dict[tuple[str, str], FrequencyResponse]:
        if method == "jio":
            return jio_responses(sp, refs, inputs, outputs, coherence_method=coherence_method,
                                 units=units)
        if method == "conditioned":
            return composite_responses(sp, inputs, outputs, units=units)
        out: dict[tuple[str, str], FrequencyResponse] = {}
        for x in inputs:
            out.update(composite_responses(sp, [x], outputs, units=units))
        return out

    result = run(spectra)
    if keep_windows and len(spectra) > 1:
        per_window = [run([s]) for s in spectra]
        result = {k: _with_windows(r, [w[k] for w in per_window]) for k, r in result.items()}
    return result


def _with_windows(r: FrequencyResponse, windows: list[FrequencyResponse]) -> FrequencyResponse:
    from dataclasses import replace

    return replace(r, window_responses=tuple(windows))


def frequency_responses(
    records: Records,
    dt_s: float | None,
    inputs: Sequence[str],
    outputs: Sequence[str],
    *,
    references: Sequence[str] | None = None,
    method: str = "auto",
    channels: Sequence[str] | None = None,
    band_radps: tuple[float, float] = BAND_RADPS,
    n_windows: int = N_WINDOWS,
    window: str = WINDOW,
    overlap: float = OVERLAP,
    n_freq: int = N_FREQ,
    coherence_method: str = "error-propagation",
    units: dict[str, str] | None = None,
    keep_windows: bool = False,
    pad_ends: bool | None = None,
) -> dict[tuple[str, str], FrequencyResponse]:
    """Composite frequency responses ``{(output, input): FrequencyResponse}`` from records.

    The sweep path's first step (docs/method.md §2-5): spectral matrices of every window,
    conditioned or Joint Input/Output responses per window, and the composite of the windows
    weighted by their random error.

    Parameters
    ----------
    records : sequence of Record or dict of str to ndarray
        The records analysed together (e.g. all sweep records of one test point, or of one
        flowpath): :class:`flightid.io.records.Record` objects or dicts of channel arrays.
    dt_s : float or None
        Sample time (s); ``None``: taken from the Records.
    inputs : sequence of str
        The surfaces (``de``, ``df``, ...).
    outputs : sequence of str
        The aircraft responses (``q``, ``alpha``, ``az``, ...).
    references : sequence of str, optional
        Signals outside the loop (pilot inceptors ``dlon``/``dlat``/``dped``, injections
        ``df_inj``/``dh_inj``) used by JIO.
    method : {"auto", "direct", "conditioned", "jio"}, default "auto"
        ``direct``: SISO H1 per input (ordinary coherence, §2.6); ``conditioned``: MISO on all
        inputs, partial coherence (§3); ``jio``: T_yu = T_yr T_ur^-1 (pseudo-inverse with more
        references than inputs) with the coherence of ``coherence_method`` (§5); ``auto``: jio
        when there are at least as many references as inputs, else direct for one input and,
        for several, the correlation rule of :func:`auto_method`.
    channels : sequence of str, optional
        Column names when ``records`` are 2-D arrays.
    band_radps : (float, float)
        The band the composite covers (rad/s); each window adds its valid band inside it.
    n_windows, window, overlap, n_freq
        Window count, taper, overlap fraction and frequency points (§2, §4).
    coherence_method : str, default "error-propagation"
        JIO coherence: error-propagation, product or multiple.
    units : dict of str to str, optional
        Channel units; default the Records' units.
    keep_windows : bool, default False
        Attach the window-wise responses.
    pad_ends : bool, optional
        Records start and end at trim (:func:`flowpath_spectra`; ``None``: sweeps by their
        metadata).

    Returns
    -------
    dict of (str, str) to FrequencyResponse
        Keyed ``(output, input)``; each response's ``method`` says what was used and
        ``windows_s`` the window lengths.

    Raises
    ------
    FlightIdError
        A channel missing from a record (named), an unknown method, JIO without references.

    Examples
    --------
    A first-order plant y' = -y + u flown under feedback u = r - 2 y with process noise d;
    JIO recovers 1/(s + 1) (-3.0 dB at 1 rad/s) from the reference r:

    >>> import numpy as np
    >>> import flightid as fid
    >>> dt, n = 0.02, 10000
    >>> rng = np.random.default_rng(0)
    >>> r, d = rng.standard_normal(n), 0.3 * rng.standard_normal(n)
    >>> y, u = np.zeros(n), np.zeros(n)
    >>> for k in range(n - 1):
    ...     u[k] = r[k] - 2.0 * y[k]
    ...     y[k + 1] = y[k] + dt * (-y[k] + u[k] + d[k])
    >>> u[-1] = r[-1] - 2.0 * y[-1]
    >>> fr = fid.frequency_responses([{"r": r, "u": u, "y": y}], dt, ["u"], ["y"],
    ...                              references=["r"], method="jio", band_radps=(0.3, 10.0))
    >>> one = fr[("y", "u")].at([1.0])
    >>> fr[("y", "u")].method, abs(float(one.mag_db[0]) + 3.0) < 1.0
    ('jio', True)
    """
    inputs, outputs, refs = list(inputs), list(outputs), list(references or [])
    if not inputs or not outputs:
        raise FlightIdError("no_channels", "give at least one input and one output")
    if method not in METHODS:
        raise FlightIdError("bad_method", f"method must be one of {METHODS}, got {method!r}",
                            field="method")
    if method == "jio" and not refs:
        raise FlightIdError("no_references", "method 'jio' needs references", field="references")
    use_refs = method in ("jio", "auto")
    names = list(dict.fromkeys(inputs + outputs + (refs if use_refs else [])))
    spectra = flowpath_spectra(records, dt_s, names, band_radps=band_radps, n_windows=n_windows,
                               window=window, overlap=overlap, n_freq=n_freq,
                               column_names=channels, pad_ends=pad_ends)
    units = units if units is not None else _record_units(records, names)
    return responses_from_spectra(spectra, inputs, outputs, references=refs if use_refs else (),
                                  method=method, coherence_method=coherence_method, units=units,
                                  keep_windows=keep_windows)
