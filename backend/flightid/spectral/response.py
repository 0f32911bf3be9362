"""The frequency-response result type shared by FRESPID, MISOSA, COMPOSITE and JIO.

A :class:`FrequencyResponse` is one output/input pair on a frequency grid (rad/s): the complex
response, its coherence (magnitude-squared, the one that goes with the method: ordinary for
``direct``, partial for ``conditioned``, the one named by ``coherence_method`` for ``jio``), and
the normalized random error eps_r (docs/method.md §2.7: sigma_|H| ~ eps_r |H|, sigma_phase ~ eps_r rad).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

METHODS = ("direct", "conditioned", "jio")


@dataclass(frozen=True)
class FrequencyResponse:
    """One frequency response ``output/input`` on ``freq_radps`` (docs/method.md §2.6, 3, 4, 5).

    ``method``: ``direct`` (SISO H1 = G_xy/G_xx), ``conditioned`` (MISO, other inputs removed,
    ``conditioned_on`` lists them), ``jio`` (T_yr T_ur^-1, ``conditioned_on`` lists the references).
    ``windows_s``: the window lengths (s) used; one entry is a window-wise response, several a
    composite. ``flagged``: frequencies where the inversion behind the estimate is ill-conditioned.
    ``window_responses``: optionally, the window-wise responses the composite was made of (same
    method, each on its own valid band), for plots of windows against the composite.

    Parameters
    ----------
    freq_radps : array of float, shape (n,)
        Frequency grid (rad/s), increasing.
    response : array of complex, shape (n,)
        The response output/input (output unit per input unit).
    coherence : array of float, shape (n,)
        Coherence of the estimate, 0-1 (ordinary, partial or the JIO coherence).
    random_error : array of float, shape (n,)
        Normalized random error of the magnitude (docs/method.md §2.7).
    input, output : str
        Channel names of the input and output.
    method : {"direct", "conditioned", "jio"}, default "direct"
        How the response was estimated.
    windows_s : tuple of float, optional
        Window lengths (s) behind the estimate.
    input_unit, output_unit : str, optional
        Units of the input and output channels.
    coherence_method : str, default "ordinary"
        Which coherence ``coherence`` is.
    conditioned_on : tuple of str, optional
        Inputs removed (``conditioned``) or references used (``jio``).
    flagged : array of bool, shape (n,), optional
        Frequencies of an ill-conditioned inversion; default all False.
    window_responses : tuple of FrequencyResponse, optional
        The window-wise responses of a composite.

    Returns
    -------
    FrequencyResponse
        Frozen; ``mag_db``, ``phase_deg`` and :meth:`at` give Bode views.

    Examples
    --------
    The exact response of 1/(s + 1):

    >>> import numpy as np
    >>> import flightid as fid
    >>> w = np.geomspace(0.1, 10.0, 41)  # 1 rad/s is a grid point
    >>> H = fid.FrequencyResponse(freq_radps=w, response=1.0 / (1j * w + 1.0),
    ...                           coherence=np.ones(w.size), random_error=np.zeros(w.size),
    ...                           input="de", output="q")
    >>> one = H.at([1.0])
    >>> round(float(one.mag_db[0]), 2), round(float(one.phase_deg[0]), 1)
    (-3.01, -45.0)
    """

    freq_radps: NDArray[np.float64]
    response: NDArray[np.complex128]
    coherence: NDArray[np.float64]
    random_error: NDArray[np.float64]
    input: str
    output: str
    method: str = "direct"
    windows_s: tuple[float, ...] = ()
    input_unit: str = ""
    output_unit: str = ""
    coherence_method: str = "ordinary"
    conditioned_on: tuple[str, ...] = ()
    # None until __post_init__ fills it (all False): callers may omit it
    flagged: NDArray[np.bool_] = field(default=None)  # type: ignore[arg-type]
    window_responses: tuple[FrequencyResponse, ...] = ()

    def __post_init__(self) -> None:
        w = np.asarray(self.freq_radps, dtype=float)
        object.__setattr__(self, "freq_radps", w)
        object.__setattr__(self, "response", np.asarray(self.response, dtype=complex))
        object.__setattr__(self, "coherence", np.asarray(self.coherence, dtype=float))
        object.__setattr__(self, "random_error", np.asarray(self.random_error, dtype=float))
        flagged = np.zeros(w.shape, bool) if self.flagged is None else self.flagged
        object.__setattr__(self, "flagged", np.asarray(flagged, dtype=bool))
        object.__setattr__(self, "windows_s", tuple(float(t) for t in self.windows_s))
        object.__setattr__(self, "conditioned_on", tuple(self.conditioned_on))
        object.__setattr__(self, "window_responses", tuple(self.window_responses))
        for name in ("response", "coherence", "random_error", "flagged"):
            if getattr(self, name).shape != w.shape:
                raise ValueError(f"{name} has shape {getattr(self, name).shape}, grid {w.shape}")

    @property
    def is_composite(self) -> bool:
        return len(self.windows_s) > 1

    @property
    def mag_db(self) -> NDArray[np.float64]:
        """20 log10 |H| (dB)."""
        return 20.0 * np.log10(np.maximum(np.abs(self.response), 1e-300))

    @property
    def phase_deg(self) -> NDArray[np.float64]:
        """Phase (deg), unwrapped along frequency."""
        return np.degrees(np.unwrap(np.angle(self.response)))

    def at(self, freq_radps: ArrayLike) -> FrequencyResponse:
        """The response interpolated at ``freq_radps`` (rad/s, inside the grid).

        Linear in log frequency for dB magnitude, unwrapped phase, coherence and random error.
        """
        wq = np.atleast_1d(np.asarray(freq_radps, dtype=float))
        lw, lq = np.log(self.freq_radps), np.log(wq)
        mag = np.interp(lq, lw, self.mag_db)
        ph = np.interp(lq, lw, np.unwrap(np.angle(self.response)))
        flagged = np.interp(lq, lw, self.flagged.astype(float)) > 0.0
        return replace(
            self,
            freq_radps=wq,
            response=10.0 ** (mag / 20.0) * np.exp(1j * ph),
            coherence=np.interp(lq, lw, self.coherence),
            random_error=np.interp(lq, lw, self.random_error),
            flagged=flagged,
        )

    def to_dict(self, views: bool = True) -> dict[str, Any]:
        """JSON-ready dict; floats are written as Python floats so a JSON round trip is exact.

        ``response`` is {"re": [...], "im": [...]}; ``window_responses`` a list of such dicts. With
        ``views`` the dB magnitude ``mag_db`` and unwrapped phase ``phase_deg`` are added for
        plotting (derived, ignored by :meth:`from_dict`).
        """
        out: dict[str, Any] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "response":
                out[f.name] = {"re": v.real.tolist(), "im": v.imag.tolist()}
            elif f.name == "window_responses":
                out[f.name] = [w.to_dict(views) for w in v]
            elif isinstance(v, np.ndarray):
                out[f.name] = v.tolist()
            elif isinstance(v, tuple):
                out[f.name] = list(v)
            else:
                out[f.name] = v
        if views:
            out["mag_db"] = self.mag_db.tolist()
            out["phase_deg"] = self.phase_deg.tolist()
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> FrequencyResponse:
        d = {k: v for k, v in data.items() if k not in ("mag_db", "phase_deg")}
        r = d.pop("response")
        resp = np.asarray(r["re"], dtype=float) + 1j * np.asarray(r["im"], dtype=float)
        wins = tuple(cls.from_dict(w) for w in d.pop("window_responses", []))
        return cls(response=resp, window_responses=wins, **d)

    def to_hdf5(self, group: Any) -> None:
        """Write into an h5py group: arrays as datasets, names and settings as attributes."""
        for name in ("freq_radps", "response", "coherence", "random_error", "flagged"):
            if name in group:
                del group[name]
            group.create_dataset(name, data=getattr(self, name))
        for name in ("input", "output", "method", "input_unit", "output_unit", "coherence_method"):
            group.attrs[name] = getattr(self, name)
        group.attrs["windows_s"] = np.asarray(self.windows_s, dtype=float)
        group.attrs["conditioned_on"] = list(self.conditioned_on) or [""]
        group.attrs["n_conditioned_on"] = len(self.conditioned_on)
        for name in [k for k in group if k.startswith("window_")]:
            del group[name]
        for i, w in enumerate(self.window_responses):
            w.to_hdf5(group.create_group(f"window_{i}"))
        group.attrs["n_window_responses"] = len(self.window_responses)

    @classmethod
    def from_hdf5(cls, group: Any) -> FrequencyResponse:
        a = group.attrs

        def text(v: Any) -> str:
            return v.decode() if isinstance(v, bytes) else str(v)

        cond = [text(c) for c in np.atleast_1d(a["conditioned_on"])][: int(a["n_conditioned_on"])]
        return cls(
            freq_radps=group["freq_radps"][()],
            response=group["response"][()],
            coherence=group["coherence"][()],
            random_error=group["random_error"][()],
            flagged=group["flagged"][()],
            input=text(a["input"]),
            output=text(a["output"]),
            method=text(a["method"]),
            input_unit=text(a["input_unit"]),
            output_unit=text(a["output_unit"]),
            coherence_method=text(a["coherence_method"]),
            windows_s=tuple(float(t) for t in np.atleast_1d(a["windows_s"])),
            conditioned_on=tuple(cond),
            window_responses=tuple(cls.from_hdf5(group[f"window_{i}"])
                                   for i in range(int(a.get("n_window_responses", 0)))),
        )
