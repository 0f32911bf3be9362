"""Finite Fourier transforms of whole transient records (docs/method.md §T1).

A transient maneuver (doublet, 3-2-1-1, pulse, short multisine) starts and ends near trim, so
the record is its own window: no window and no segment averaging. The transform of one channel
is the plain sum ``X(w) = dt sum_i x_i exp(-j w t_i)`` on an arbitrary grid (a DFT matrix, not
FFT bins), accurate to O((w dt)^2), which at 64 Hz and w <= 2 Hz is below 1e-3 (Morelli, NASA
TM 110340, 1997, gives the end-corrected form for coarser sampling). Several records of one test
point are transformed separately and stacked, never joined end to end.

:class:`TransientRecord` is the plain form of one record as the transient methods consume it:
time (s) and perturbations from trim of the inputs (surfaces, deg; ``dT`` lbf) and outputs (the
units of :mod:`flightid.identify.structures`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from flightid.errors import FlightIdError

TRIM_S: float = 1.0
"""Trim value of a channel: the mean of its first second (T8)."""
GRID_MIN_HZ: float = 0.1
GRID_MAX_HZ: float = 2.0
GRID_STEP_HZ: float = 0.02
INPUT_FLOOR_DB: float = 20.0
"""The grid ends where the input spectra fall this far below their peak (T8)."""


@dataclass(frozen=True, eq=False)
class TransientRecord:
    """One record for the transient path: ``time_s`` (uniform), ``inputs`` and ``outputs``
    mapping channel names to perturbations from trim (n,), ``name`` for messages and
    ``maneuver`` (docs/formats.md vocabulary)."""

    name: str
    time_s: NDArray[np.float64]
    inputs: Mapping[str, NDArray[np.float64]]
    outputs: Mapping[str, NDArray[np.float64]]
    maneuver: str = "other"
    trim: Mapping[str, float] = field(default_factory=dict)
    """The trim values subtracted (channel units)."""

    @property
    def dt_s(self) -> float:
        return float(self.time_s[1] - self.time_s[0])

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0] + self.dt_s)

    def input_matrix(self, names: Sequence[str]) -> NDArray[np.float64]:
        return _columns(self.name, self.inputs, names, self.time_s.size, "input")

    def output_matrix(self, names: Sequence[str]) -> NDArray[np.float64]:
        return _columns(self.name, self.outputs, names, self.time_s.size, "output")


def _columns(record: str, table: Mapping[str, NDArray[np.float64]], names: Sequence[str], n: int,
             what: str) -> NDArray[np.float64]:
    missing = [k for k in names if k not in table]
    if missing:
        raise FlightIdError("missing_channel", f"record {record!r} has no {what} channel "
                            f"{missing[0]!r}", channel=missing[0], file=record)
    out = np.column_stack([np.asarray(table[k], dtype=float) for k in names]) if names \
        else np.zeros((n, 0))
    if out.shape[0] != n:
        raise FlightIdError("channel_length", f"record {record!r}: channels and time differ in "
                            "length", file=record)
    return out


def transient_record(name: str, time_s: ArrayLike, channels: Mapping[str, ArrayLike],
                     inputs: Sequence[str], outputs: Sequence[str], *, maneuver: str = "other",
                     trim: Mapping[str, float] | None = None, trim_s: float = TRIM_S
                     ) -> TransientRecord:
    """A record for the transient path (docs/method.md §T1): channels as perturbations from trim.

    Each channel minus its trim value: the ``trim`` given, else the mean of the first ``trim_s``
    seconds; time starts at 0.

    Parameters
    ----------
    name : str
        For messages.
    time_s : array of float, shape (n,)
        Uniform time base (s).
    channels : mapping of str to array of float, shape (n,)
        Logged channels (record units).
    inputs, outputs : sequence of str
        The channels that are model inputs and outputs.
    maneuver : str, default "other"
        docs/formats.md vocabulary (``doublet``, ``3211``, ...).
    trim : mapping of str to float, optional
        Trim values to subtract; the others are taken from the record's start.
    trim_s : float
        Length (s) of the trim segment at the start.

    Returns
    -------
    TransientRecord
        ``inputs`` and ``outputs`` as perturbations, ``trim`` the values subtracted.

    Raises
    ------
    FlightIdError
        ``record_too_short`` (less than ``2 trim_s``), ``time_not_uniform``,
        ``missing_channel``.

    Examples
    --------
    >>> import numpy as np
    >>> import flightid as fid
    >>> t = np.arange(0.0, 4.0, 0.02)
    >>> de = np.where(t >= 2.0, -1.5, -0.5)  # trim -0.5 deg, a step of -1 deg at 2 s
    >>> rec = fid.transient_record("step", t, {"de": de, "q": np.zeros(t.size)}, ["de"], ["q"])
    >>> rec.trim, float(rec.inputs["de"][-1])
    ({'de': -0.5, 'q': 0.0}, -1.0)
    """
    t = np.asarray(time_s, dtype=float)
    if t.size < 3 or np.any(np.diff(t) <= 0):
        raise FlightIdError("time_not_uniform", f"record {name!r}: time must be increasing with "
                            "at least 3 samples", file=name)
    dt = float(t[1] - t[0])
    if np.max(np.abs(np.diff(t) - dt)) > 0.01 * dt:
        raise FlightIdError("time_not_uniform", f"record {name!r}: time is not uniformly "
                            "sampled", file=name)
    if t[-1] - t[0] < 2.0 * trim_s:
        raise FlightIdError("record_too_short", f"record {name!r} lasts {t[-1] - t[0]:.2f} s: "
                            f"nothing to identify beyond its {trim_s:g} s trim segment", file=name)
    head = t < t[0] + trim_s
    trims = dict(trim or {})

    def pert(k: str) -> NDArray[np.float64]:
        if k not in channels:
            raise FlightIdError("missing_channel", f"record {name!r} has no channel {k!r}",
                                channel=k, file=name)
        x = np.asarray(channels[k], dtype=float)
        trims.setdefault(k, float(np.mean(x[head])))
        return x - trims[k]

    ins = {k: pert(k) for k in inputs}
    outs = {k: pert(k) for k in outputs}
    return TransientRecord(name, t - t[0], ins, outs, maneuver,
                           {k: trims[k] for k in (*inputs, *outputs)})


def fourier_transform(x: ArrayLike, dt_s: float, freq_radps: ArrayLike) -> NDArray[np.complex128]:
    """Finite Fourier transform ``dt sum_i x_i exp(-j w t_i)`` with ``t_i = i dt``.

    ``x`` (n,) or (n, k) (columns transformed together); returns (n_w,) or (n_w, k).
    """
    a = np.asarray(x, dtype=float)
    w = np.asarray(freq_radps, dtype=float).ravel()
    if w.size >= 3 and a.shape[0] > 0:
        dw = (w[-1] - w[0]) / (w.size - 1)
        if dw > 0 and np.max(np.abs(np.diff(w) - dw)) <= 1e-9 * max(dw, abs(w[-1])):
            # a uniform grid is a chirp-z transform: O(N log N) instead of the (n_w, N)
            # matrix of complex exponentials (25x faster on a 20 s record), same sum to 1e-11
            return dt_s * scipy.signal.czt(a, m=w.size, w=np.exp(-1j * dw * dt_s),
                                           a=np.exp(1j * w[0] * dt_s), axis=0)
    t = np.arange(a.shape[0]) * dt_s
    return dt_s * (np.exp(-1j * np.outer(w, t)) @ a)


def frequency_grid(records: Sequence[TransientRecord], inputs: Sequence[str], *,
                   min_hz: float = GRID_MIN_HZ, max_hz: float = GRID_MAX_HZ,
                   step_hz: float = GRID_STEP_HZ, floor_db: float = INPUT_FLOOR_DB
                   ) -> NDArray[np.float64]:
    """The default grid of T8 (rad/s): from 0.1 Hz or 1/T (the longest record), whichever is
    higher, in steps of ``step_hz`` to where every input's Fourier amplitude (summed over the
    records) has fallen ``floor_db`` below its peak, at most ``max_hz``. Raises when that leaves
    fewer than 3 frequencies (the inputs excite nothing above 1/T)."""
    if not records:
        raise FlightIdError("no_records", "the transient path needs at least one record")
    lo = max(min_hz, 1.0 / max(r.duration_s for r in records))
    fine = 2 * np.pi * np.arange(lo, max_hz + 1e-9, step_hz / 4)
    top = lo
    for name in inputs:
        amp = sum(np.abs(fourier_transform(r.inputs[name], r.dt_s, fine)) for r in records
                  if name in r.inputs)
        if np.ndim(amp) == 0 or not np.max(amp) > 0:
            continue
        above = np.flatnonzero(20 * np.log10(np.maximum(amp, 1e-300) / np.max(amp)) > -floor_db)
        top = max(top, fine[above[-1]] / (2 * np.pi))
    grid = 2 * np.pi * np.arange(lo, min(top, max_hz) + 1e-9, step_hz)
    if grid.size < 3:
        raise FlightIdError("no_input_band", f"the inputs {list(inputs)} excite nothing between "
                            f"{lo:.3g} Hz and {max_hz:g} Hz", field="inputs")
    return grid


def input_band(record: TransientRecord, name: str, floor_db: float = INPUT_FLOOR_DB,
               max_radps: float = 4 * np.pi * GRID_MAX_HZ) -> tuple[float, float] | None:
    """Band (rad/s) where input ``name``'s Fourier amplitude is within ``floor_db`` of its peak
    (T6), searched from 1/T to ``max_radps``; None when the channel does not move."""
    w = np.linspace(2 * np.pi / record.duration_s, max_radps, 400)
    amp = np.abs(fourier_transform(record.inputs[name], record.dt_s, w))
    if not np.max(amp) > 0:
        return None
    ok = np.flatnonzero(amp >= np.max(amp) * 10 ** (-floor_db / 20))
    return float(w[ok[0]]), float(w[ok[-1]])
