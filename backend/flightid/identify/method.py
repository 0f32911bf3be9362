"""Method selection per test point and axis (docs/method.md §T8, docs/formats.md).

``method = "auto" | "frequency_response" | "fourier_output_error" | "output_error"``. With
``auto``: piloted or automated sweeps (or multisines) of at least 20 s in the axis go to the
frequency-response path (windowed spectra, CIFER cost); anything else (doublets, 3-2-1-1 and
other multisteps, pulses, short sweeps) to the transient path: Fourier-transform output error,
then time-domain output error started from it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from flightid.errors import FlightIdError
from flightid.io.records import (
    FREQUENCY_RESPONSE_MANEUVERS,
    IDENTIFICATION_METHODS,
    SHORT_FOR_METHOD_S,
    TRANSIENT_MANEUVERS,
)

METHODS: tuple[str, ...] = IDENTIFICATION_METHODS
SWEEP_KINDS: frozenset[str] = frozenset(FREQUENCY_RESPONSE_MANEUVERS)
TRANSIENT_KINDS: frozenset[str] = frozenset({*TRANSIENT_MANEUVERS, *FREQUENCY_RESPONSE_MANEUVERS,
                                             "other"})
"""Maneuvers the transient path can use (a short sweep included)."""
MIN_SWEEP_S: float = SHORT_FOR_METHOD_S["sweep"]
"""A sweep shorter than this goes to the transient path (T8)."""
MIN_TRANSIENT_S: float = 3.0
"""Below this a record is short for the transient path (a warning: its 1 s trim segment and a
2 s response resolve nothing below 0.3 Hz)."""


@dataclass(frozen=True)
class MethodChoice:
    """The method for one test point and axis, why, and warnings about the records."""

    method: str
    reason: str
    warnings: tuple[str, ...] = ()


def choose_method(durations_s: Sequence[float], maneuvers: Sequence[str],
                  requested: str = "auto") -> MethodChoice:
    """The method for the records of one axis at one test point.

    Parameters
    ----------
    durations_s : sequence of float
        Record lengths (s).
    maneuvers : sequence of str
        Their maneuver kinds (docs/formats.md vocabulary), same order.
    requested : str
        ``auto`` or one of :data:`METHODS` (kept, with the reason "requested").

    Returns
    -------
    MethodChoice
        ``method`` is ``frequency_response``, ``fourier_output_error`` (the transient path of
        T8: T3, then T4 started from it) or ``output_error``.
    """
    if requested not in METHODS:
        raise FlightIdError("bad_method", f"method {requested!r} is not one of {list(METHODS)}",
                            field="method")
    if len(durations_s) != len(maneuvers):
        raise FlightIdError("bad_records", "one duration per maneuver", field="maneuvers")
    records = list(zip((float(d) for d in durations_s), (str(m) for m in maneuvers)))
    sweeps = [d for d, m in records if m in SWEEP_KINDS and d >= MIN_SWEEP_S]
    transients = [(d, m) for d, m in records if m in TRANSIENT_KINDS]
    warnings = tuple(f"a {d:g} s {m} is short for the transient path (< {MIN_TRANSIENT_S:g} s)"
                     for d, m in transients if d < MIN_TRANSIENT_S)
    if requested != "auto":
        if requested == "frequency_response" and not sweeps:
            warnings += ("frequency_response requested without sweeps of at least "
                         f"{MIN_SWEEP_S:g} s: expect windowing bias",)
        return MethodChoice(requested, "requested", warnings)
    if sweeps:
        return MethodChoice("frequency_response", f"{len(sweeps)} sweep(s) of at least "
                            f"{MIN_SWEEP_S:g} s (longest {max(sweeps):.0f} s)", warnings)
    if transients:
        kinds = sorted({m for _, m in transients})
        return MethodChoice("fourier_output_error", f"no sweep of {MIN_SWEEP_S:g} s or more; "
                            f"transient records ({', '.join(kinds)}, "
                            f"{min(d for d, _ in transients):.1f}-"
                            f"{max(d for d, _ in transients):.1f} s): Fourier-transform output "
                            "error, then time-domain output error", warnings)
    raise FlightIdError("no_identification_records", "no sweep, multisine, doublet, multistep "
                        "or pulse record in this axis: nothing to identify from "
                        f"({sorted({m for _, m in records})})", field="maneuvers")
