"""Shared pieces of the campaign pipeline: the run context, trims from the records, JSON helpers.

Nothing here computes a result of its own; the stage modules do (``checks``, ``responses``,
``lss``, ``identification``, ``verification``, ``stitching``).
"""

from __future__ import annotations

import hashlib
import math
import time
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flightid.errors import FlightIdError
from flightid.io.campaign import Campaign, RecordEntry
from flightid.io.records import (
    FREQUENCY_RESPONSE_MANEUVERS,
    SHORT_FOR_METHOD_S,
    Record,
    record_warnings,
)
from flightid.jsonutil import jsonable  # noqa: F401 - re-exported for the pipeline modules

Progress = Callable[[float, str], None]
Cancel = Callable[[], bool]

LON_SURFACES: tuple[str, ...] = ("de", "df")
LAT_SURFACES: tuple[str, ...] = ("da", "dh", "dr")
LON_REFERENCES: tuple[str, ...] = ("dlon", "de_inj", "df_inj")
LAT_REFERENCES: tuple[str, ...] = ("dlat", "dped", "da_inj", "dh_inj", "dr_inj")
LON_OUTPUTS: tuple[str, ...] = ("q", "alpha", "ax", "az")
LAT_OUTPUTS: tuple[str, ...] = ("p", "r", "ay", "beta")
"""Fitted outputs (the paper's Table 1 responses). theta and phi add no information beyond q and
p (pure integrals) and are left out of the cost."""
SWEEP_AXES: Mapping[str, tuple[str, ...]] = {"longitudinal": ("pitch", "flaperon", "throttle"),
                                             "lateral": ("roll", "yaw")}
"""Which record ``axis`` values feed which model axis."""
DOUBLET_AXES: Mapping[str, tuple[str, ...]] = {"longitudinal": ("pitch",),
                                               "lateral": ("roll", "yaw")}
MAX_CURVE_POINTS: int = 100
"""Frequency curves in results.json are decimated to about this many points."""
MAX_TIME_POINTS: int = 1000
"""Time histories in results.json are decimated to at most this many samples."""


class Cancelled(Exception):
    """The ``cancel`` callback returned True; the pipeline stops at the next stage boundary."""


@dataclass
class Run:
    """One pipeline run: the campaign, its loaded records, callbacks and stage timings (s)."""

    campaign: Campaign
    out_dir: Path
    progress: Progress | None = None
    cancel: Cancel | None = None
    records: dict[str, Record] = field(default_factory=dict)
    entries: dict[str, RecordEntry] = field(default_factory=dict)
    timings_s: dict[str, float] = field(default_factory=dict)
    messages: list[str] = field(default_factory=list)
    log: Callable[[str], None] | None = None

    def check_cancel(self) -> None:
        if self.cancel is not None and self.cancel():
            raise Cancelled()

    def report(self, fraction: float, stage: str) -> None:
        if self.progress is not None:
            self.progress(float(min(max(fraction, 0.0), 1.0)), stage)

    def note(self, message: str) -> None:
        """A warning worth a line in results (and on stderr when the CLI runs)."""
        self.messages.append(message)
        if self.log is not None:
            self.log(message)

    @contextmanager
    def stage(self, name: str, fraction: float) -> Iterator[None]:
        self.check_cancel()
        self.report(fraction, name)
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.timings_s[name] = self.timings_s.get(name, 0.0) + time.perf_counter() - t0

    # --- records ------------------------------------------------------------------------------
    def load_all(self, loaded: Mapping[int, Record] | None = None) -> None:
        """Every record of the manifest into the run; ``loaded``: records already read, by
        their position in the manifest from 1 (:func:`flightid.io.campaign.check_records`)."""
        for i, entry in enumerate(self.campaign.records, 1):
            rec = loaded[i] if loaded is not None and i in loaded else self.campaign.load_record(entry)
            if rec.name in self.records:  # two manifest rows naming one record: keep both apart
                rec = rec.with_metadata()
                rec.name = f"{rec.name}@{entry.file}"
            self.records[rec.name] = rec
            self.entries[rec.name] = entry
            for warning in record_warnings(rec.with_metadata(maneuver=entry.maneuver)):
                self.note(warning)

    def why_no_sweeps(self, test_point: str, axis: str) -> str | None:
        """Why ``test_point`` has no frequency-response data for model ``axis`` when it has
        records of that axis (None when it has none at all, or has sweeps)."""
        mine = [n for n in self.entries if self.entries[n].test_point == test_point
                and self.entries[n].axis in SWEEP_AXES[axis]]
        if not mine or any(n in self.sweeps(test_point) for n in mine):
            return None
        kinds = Counter(self.entries[n].maneuver for n in mine)
        has = ", ".join(f"{k} x{v}" for k, v in sorted(kinds.items()))
        return (f"{test_point} {axis}: no point model by frequency responses: no sweep or "
                f"multisine of at least {SHORT_FOR_METHOD_S['sweep']:g} s (records: {has})")

    def sweeps(self, test_point: str | None = None) -> list[str]:
        """Records of ``test_point`` for the frequency-response path: sweeps and multisines long
        enough for composite windows (``io.records.SHORT_FOR_METHOD_S``)."""
        return [n for n in self.entries if self.entries[n].maneuver in FREQUENCY_RESPONSE_MANEUVERS
                and (test_point is None or self.entries[n].test_point == test_point)
                and self.records[n].duration_s >= SHORT_FOR_METHOD_S[self.entries[n].maneuver]]

    def select(self, test_point: str | None = None, maneuver: str | None = None,
               axes: Sequence[str] | None = None, loading: str | None = None,
               validation: bool | None = None) -> list[str]:
        """Record names in manifest order matching the filters."""
        out = []
        for name, e in self.entries.items():
            if test_point is not None and e.test_point != test_point:
                continue
            if maneuver is not None and e.maneuver != maneuver:
                continue
            if axes is not None and e.axis not in axes:
                continue
            if loading is not None and self.loading_of(name) != loading:
                continue
            if validation is not None and bool(e.extra.get("validation", False)) != validation:
                continue
            out.append(name)
        return out

    def loading_of(self, name: str) -> str | None:
        e = self.entries[name]
        if e.loading:
            return e.loading
        tp = self.campaign.test_points.get(e.test_point or "")
        return tp.loading if tp else self.records[name].metadata.get("loading")

    def input_hashes(self) -> dict[str, str]:
        """sha256 of the manifest and of every record file (export provenance)."""
        files = {self.campaign.path.name: self.campaign.path}
        for e in self.campaign.records:
            files[e.file] = self.campaign.record_path(e)
        return {k: hashlib.sha256(p.read_bytes()).hexdigest() for k, p in sorted(files.items())}


# --- trims -------------------------------------------------------------------------------------
TRIM_CHANNELS: Mapping[str, str] = {
    "alpha": "alpha_deg", "theta": "theta_deg", "phi": "phi_deg", "beta": "beta_deg",
    "vtas": "vtas_ftps", "h": "alt_ft", "mach": "mach", "qbar": "qbar_psf",
    "de": "de_deg", "df": "df_deg", "da": "da_deg", "dh": "dh_deg", "dr": "dr_deg",
    "dT": "thrust_lbf",
}


def window_mean(record: Record, start_s: float | None = None, end_s: float | None = None
                ) -> dict[str, float]:
    """Means of the trim channels over [start_s, end_s] (s; whole record by default), named as
    :data:`TRIM_CHANNELS` says (deg, ft/s, ft, lbf, lbf/ft^2)."""
    t = record.time_s
    sel = np.ones(t.size, bool)
    if start_s is not None:
        sel &= t >= start_s
    if end_s is not None:
        sel &= t <= end_s
    if sel.sum() < 2:
        raise FlightIdError("trim_window", f"window [{start_s}, {end_s}] s holds no samples",
                            file=record.name)
    return {key: float(np.mean(record.channels[ch][sel]))
            for ch, key in TRIM_CHANNELS.items() if ch in record.channels}


def trim_dict(means: Mapping[str, float], kias: float, alpha_scale: float = 1.0
              ) -> dict[str, float]:
    """A trim dict with the Eq. 7/8 reference (U0, W0 ft/s, Theta0 rad) from measured means;
    the measured alpha is divided by the vane scale factor ``alpha_scale`` (consistency check)."""
    t = dict(means)
    t["alpha_deg"] = t.get("alpha_deg", 0.0) / alpha_scale
    t.setdefault("theta_deg", t["alpha_deg"])
    v = t["vtas_ftps"]
    a = math.radians(t["alpha_deg"])
    t.update(kias=float(kias), U0=v * math.cos(a), W0=v * math.sin(a),
             Theta0=math.radians(t["theta_deg"]))
    for k in ("de_deg", "df_deg", "da_deg", "dh_deg", "dr_deg", "thrust_lbf"):
        t.setdefault(k, 0.0)
    return t





def decimate_index(n: int, max_points: int) -> NDArray[np.int64]:
    """Indices keeping at most ``max_points`` of ``n`` evenly (first and last kept)."""
    if n <= max_points:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, max_points)).astype(int))


def curve(freq_radps: Any, response: Any, coherence: Any | None = None,
          max_points: int = MAX_CURVE_POINTS) -> dict[str, Any]:
    """A decimated Bode curve: freq_radps, mag_db, phase_deg (unwrapped), coherence."""
    w = np.asarray(freq_radps, dtype=float)
    h = np.asarray(response, dtype=complex)
    ok = np.isfinite(w) & np.isfinite(h)
    w, h = w[ok], h[ok]
    k = decimate_index(w.size, max_points)
    out = {"freq_radps": w[k], "mag_db": 20.0 * np.log10(np.maximum(np.abs(h), 1e-300))[k],
           "phase_deg": np.degrees(np.unwrap(np.angle(h)))[k] if h.size else h.real}
    if coherence is not None:
        out["coherence"] = np.asarray(coherence, dtype=float)[ok][k]
    return out
