"""Adequacy diagnostics of a point model: saying when the data cannot tell (docs/method.md §T6;
Klein & Morelli, *Aircraft System Identification*, AIAA 2006, ch. 11).

:func:`adequacy` gathers, for one fit:

* ``correlated_pairs``: parameter pairs with |r| > 0.9 in the (corrected) covariance;
* ``condition_number`` of the information matrix normalized to unit diagonal (scale-free:
  the units of the parameters do not enter);
* ``correction_factors``: corrected / ordinary bound per free parameter (T5);
* ``whiteness``: per residual channel, the fraction of autocorrelation lags 1..L outside
  +-2/sqrt(N) (about 5 % for white residuals);
* ``prediction``: per record not used in the fit (unless an unstable root grows more than
  e^2 over it), J_rms and Theil's inequality coefficient of
  the model's simulation with fitted output shifts and input biases
  (:func:`flightid.identify.verify.verify`);
* ``input_band_radps``: per input, the band where its Fourier amplitude is within 20 dB of its
  peak on some fit record, and ``modes_outside_band``: fitted modes (short period, Dutch roll,
  roll and their real roots) whose frequency |lambda| lies outside every input's band;
* ``inadequate``: the flags, each "data inadequate for <what>: <reason>".

:func:`frequency_response_adequacy` gives the same keys for a point model of the
frequency-response path (docs/method.md §8, §T6), from what that fit has: the correlations and
the information matrix of the fit, the colored-residual correction of the bounds (§8.5), the fit
bands of each input's responses (the band the model is fitted over, not the input's spectrum)
against the fitted modes, and the prediction of the doublets VERIFY uses (never in that fit).
Residual whiteness is a time-domain test and is left empty there.

:func:`disagreement` compares two results of one test point and axis (two methods) and lists
the parameters that differ by more than two corrected bounds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flightid.identify.fourier import TransientRecord, input_band
from flightid.identify.verify import verify
from flightid.linear.modes import Mode
from flightid.linear.statespace import StateSpaceModel

CORRELATION_MAX: float = 0.9
CONDITION_MAX: float = 1e4
"""Normalized information matrices above this are flagged (ill-conditioned)."""
WHITENESS_MAX: float = 0.25
"""A residual channel with more than this fraction of lags outside +-2/sqrt(N) is flagged as
strongly colored (model or noise structure missing: trust the corrected bounds only)."""
MAX_LAGS: int = 100
THEIL_MAX: float = 0.3
"""Theil's inequality coefficient above which a prediction is flagged (0 perfect, 1 useless)."""
VERIFY_JRMS_MAX: float = 2.0
"""Time-domain verification guideline J_rms <= 1-2 (docs/method.md §9): the upper end."""
DISAGREE_BOUNDS: float = 2.0
UNSTABLE_GROWTH: float = 2.0
"""No open-loop prediction when an unstable root grows more than e^2 over the record."""
_BAND_MODES = ("short period", "Dutch roll", "roll")


def whiteness(residuals: Sequence[NDArray[np.float64]], max_lags: int = MAX_LAGS) -> list[float]:
    """Per channel: fraction of autocorrelation lags 1..L (L = min(max_lags, N/4)) of each
    block's residual outside +-2/sqrt(N), averaged over the blocks (records)."""
    q = residuals[0].shape[1]
    out = np.zeros(q)
    for r in residuals:
        N = r.shape[0]
        L = max(1, min(max_lags, N // 4))
        x = r - r.mean(axis=0)
        f = np.fft.rfft(x, 2 * N, axis=0)
        ac = np.fft.irfft(np.abs(f) ** 2, axis=0)[: L + 1]
        rho = ac[1:] / np.maximum(ac[0], 1e-300)
        out += np.mean(np.abs(rho) > 2.0 / np.sqrt(N), axis=0)
    return (out / len(residuals)).tolist()


def theil(measured: NDArray[np.float64], predicted: NDArray[np.float64]) -> float:
    """Theil's inequality coefficient ``rms(z - y) / (rms(z) + rms(y))``."""
    num = np.sqrt(np.mean((measured - predicted) ** 2))
    den = np.sqrt(np.mean(measured**2)) + np.sqrt(np.mean(predicted**2))
    return float(num / den) if den > 0 else float("nan")


def adequacy(*, free: Sequence[str], covariance: NDArray[np.float64],
             ordinary_covariance: NDArray[np.float64], information: NDArray[np.float64],
             residuals: Sequence[NDArray[np.float64]], model: StateSpaceModel,
             modes: Sequence[Mode], fit_records: Sequence[TransientRecord] = (),
             validation: Sequence[TransientRecord] = (), method: str = "") -> dict[str, Any]:
    """The diagnostics of the module docstring as a JSON-ready dict."""
    free = list(free)
    flags: list[str] = []
    sd_c = np.sqrt(np.clip(np.diag(covariance), 0, None)) if free else np.zeros(0)
    sd_o = np.sqrt(np.clip(np.diag(ordinary_covariance), 0, None)) if free else np.zeros(0)
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = covariance / np.outer(sd_c, sd_c) if free else np.zeros((0, 0))
        d = np.sqrt(np.diag(information)) if free else np.zeros(0)
        norm = information / np.outer(d, d) if free else np.zeros((0, 0))
    pairs = [[free[a], free[b], float(corr[a, b])] for a in range(len(free))
             for b in range(a + 1, len(free)) if abs(corr[a, b]) > CORRELATION_MAX]
    for a, b, r in pairs:
        flags.append(f"data inadequate for {a} and {b} separately: correlation {r:+.3f}")
    cond = float(np.linalg.cond(norm)) if free and np.all(np.isfinite(norm)) else float("inf")
    if free and not cond <= CONDITION_MAX:
        flags.append(f"data inadequate for all free parameters at once: information matrix "
                     f"condition number {cond:.3g}")
    factors = {k: float(c / o) if o > 0 else None for k, c, o in zip(free, sd_c, sd_o)}
    white = whiteness(residuals) if residuals else []
    if white and max(white) > WHITENESS_MAX:
        flags.append(f"data inadequate for the ordinary bounds: residuals colored "
                     f"({max(white):.0%} of lags outside +-2/sqrt(N)); read the corrected ones")
    pred: dict[str, Any] = {}
    growth = float(np.max(model.eigenvalues().real, initial=0.0))
    for r in validation:
        if growth * r.duration_s > UNSTABLE_GROWTH:
            pred[r.name] = {"note": f"model unstable (root at {growth:.3g} 1/s grows "
                            f"e^{growth * r.duration_s:.0f} over the record): no open-loop "
                            "prediction"}
            continue
        ver = verify(model, r.time_s, dict(r.inputs), dict(r.outputs))
        tic = {o: theil(np.asarray(r.outputs[o]), ver.simulated[o]) for o in ver.simulated}
        pred[r.name] = {"jrms": ver.jrms, "theil": tic}
        bad = [o for o, v in tic.items() if not v <= THEIL_MAX]
        if bad:
            flags.append(f"data inadequate for predicting {r.name}: Theil coefficient above "
                         f"{THEIL_MAX} on {bad}")
    bands: dict[str, list[float] | None] = {}
    for name in model.inputs:
        got = [b for b in (input_band(r, name) for r in fit_records if name in r.inputs) if b]
        bands[name] = [min(b[0] for b in got), max(b[1] for b in got)] if got else None
    ranges = [b for b in bands.values() if b]
    outside = []
    for m in modes:
        if not any(m.name.startswith(k) or f"({k}" in m.name for k in _BAND_MODES):
            continue
        if ranges and not any(lo <= m.omega_radps <= hi for lo, hi in ranges):
            outside.append(m.name)
            flags.append(f"data inadequate for the {m.name}: |lambda| {m.omega_radps:.3g} "
                         f"rad/s outside every input's band")
    return {"method": method, "correlated_pairs": pairs, "condition_number": cond,
            "correction_factors": factors, "whiteness": white, "prediction": pred,
            "input_band_radps": bands, "modes_outside_band": outside, "inadequate": flags}


def modes_outside_bands(modes: Sequence[Mode], ranges: Sequence[Sequence[float]]) -> list[Mode]:
    """The fitted short-period, Dutch-roll and roll modes (and their real roots) whose
    frequency |lambda| lies outside every band of ``ranges`` (none when there is no band)."""
    return [m for m in modes
            if any(m.name.startswith(k) or f"({k}" in m.name for k in _BAND_MODES)
            and ranges and not any(lo <= m.omega_radps <= hi for lo, hi in ranges)]


def predictions(model: StateSpaceModel,
                records: Sequence[tuple[str, NDArray[np.float64], Mapping[str, NDArray[np.float64]],
                                        Mapping[str, NDArray[np.float64]]]],
                *, judged: Sequence[str] | None = None, jrms_max: float | None = None
                ) -> tuple[dict[str, Any], list[str]]:
    """The ``prediction`` entry and its flags for records not used in the fit, each
    ``(name, time_s, inputs, outputs)`` as perturbations: J_rms and Theil's coefficient per output
    of the model's simulation with fitted input biases and output shifts (no prediction when an
    unstable root grows more than e^:data:`UNSTABLE_GROWTH` over the record).

    Flagged: a Theil coefficient above :data:`THEIL_MAX` on an output of ``judged`` (None: every
    output), and with ``jrms_max`` a J_rms above it (the VERIFY guideline, docs/method.md §9)."""
    pred: dict[str, Any] = {}
    flags: list[str] = []
    growth = float(np.max(model.eigenvalues().real, initial=0.0))
    for name, time_s, inputs, outputs in records:
        duration = float(time_s[-1] - time_s[0]) if len(time_s) > 1 else 0.0
        if growth * duration > UNSTABLE_GROWTH:
            pred[name] = {"note": f"model unstable (root at {growth:.3g} 1/s grows "
                          f"e^{growth * duration:.0f} over the record): no open-loop prediction"}
            continue
        ver = verify(model, time_s, dict(inputs), dict(outputs))
        tic = {o: theil(np.asarray(outputs[o]), ver.simulated[o]) for o in ver.simulated}
        pred[name] = {"jrms": ver.jrms, "theil": tic}
        bad = [o for o, v in tic.items() if not v <= THEIL_MAX and (judged is None or o in judged)]
        if bad:
            flags.append(f"data inadequate for predicting {name}: Theil coefficient above "
                         f"{THEIL_MAX} on {bad}")
        if jrms_max is not None and not ver.jrms <= jrms_max:
            flags.append(f"data inadequate for predicting {name}: J_rms {ver.jrms:.3g} above the "
                         f"guideline {jrms_max:g}")
    return pred, flags


def frequency_response_adequacy(*, free: Sequence[str], correlation: NDArray[np.float64],
                                information: NDArray[np.float64] | None,
                                correction_factors: Mapping[str, float | None],
                                fit_bands: Mapping[str, Sequence[Sequence[float]]],
                                modes: Sequence[Mode],
                                prediction: Mapping[str, Any] | None = None,
                                prediction_flags: Sequence[str] = (),
                                method: str = "frequency_response") -> dict[str, Any]:
    """The diagnostics of :func:`adequacy` (same keys) for a frequency-response point model.

    ``correlation`` of the free parameters (the fit's covariance), ``information`` its
    information matrix (None: condition number not computed), ``correction_factors`` per free
    parameter the colored-residual bound over the residual-scaled one (None where the colored
    bound was not computed), ``fit_bands`` per input the [lo, hi] fit bands (rad/s) of its
    responses, ``prediction`` / ``prediction_flags`` from :func:`predictions` on the VERIFY
    records. ``input_band_radps`` is per input the span of its responses' fit bands."""
    free = list(free)
    flags: list[str] = []
    corr = np.asarray(correlation, dtype=float).reshape(len(free), len(free))
    pairs = [[free[a], free[b], float(corr[a, b])] for a in range(len(free))
             for b in range(a + 1, len(free)) if abs(corr[a, b]) > CORRELATION_MAX]
    for a, b, r in pairs:
        flags.append(f"data inadequate for {a} and {b} separately: correlation {r:+.3f}")
    cond: float | None = None
    if information is not None and free:
        info = np.asarray(information, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            d = np.sqrt(np.diag(info))
            norm = info / np.outer(d, d)
        cond = float(np.linalg.cond(norm)) if np.all(np.isfinite(norm)) else float("inf")
        if not cond <= CONDITION_MAX:
            flags.append(f"data inadequate for all free parameters at once: information matrix "
                         f"condition number {cond:.3g}")
    bands: dict[str, list[float] | None] = {
        name: ([min(b[0] for b in got), max(b[1] for b in got)] if got else None)
        for name, got in fit_bands.items()}
    outside = modes_outside_bands(modes, [b for b in bands.values() if b])
    for m in outside:
        flags.append(f"data inadequate for the {m.name}: |lambda| {m.omega_radps:.3g} rad/s "
                     f"outside every input's fit band")
    flags.extend(prediction_flags)
    return {"method": method, "correlated_pairs": pairs, "condition_number": cond,
            "correction_factors": dict(correction_factors), "whiteness": [],
            "prediction": dict(prediction or {}), "input_band_radps": bands,
            "modes_outside_band": [m.name for m in outside], "inadequate": flags}


def disagreement(a: Any, b: Any, n_bounds: float = DISAGREE_BOUNDS) -> list[dict[str, Any]]:
    """Parameters free in both results whose values differ by more than ``n_bounds`` times the
    root-sum-square of their corrected bounds (``cr`` of each :class:`ParameterEstimate`)."""
    rows = {p.name: p for p in a.parameters}
    out = []
    for q in b.parameters:
        p = rows.get(q.name)
        if p is None or p.status != "free" or q.status != "free" or not (p.cr and q.cr):
            continue
        s = float(np.hypot(p.cr, q.cr))
        if abs(p.value - q.value) > n_bounds * s:
            out.append({"parameter": q.name, "values": [p.value, q.value],
                        "n_bounds": abs(p.value - q.value) / s,
                        "methods": [getattr(a, "method", ""), getattr(b, "method", "")]})
    return out


def disagreement_flags(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The "data inadequate" lines of :func:`disagreement` rows."""
    return [f"data inadequate for {r['parameter']}: methods {r['methods'][0]} and "
            f"{r['methods'][1]} disagree by {r['n_bounds']:.1f} bounds" for r in rows]
