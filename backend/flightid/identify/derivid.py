"""DERIVID-like point-model identification (``docs/method.md`` §8.2-8.6).

A :class:`~flightid.identify.structures.ModelStructure` with a
:class:`~flightid.identify.structures.ParameterSet` is fitted to frequency responses by
minimizing J_total = sum_l J_l, the CIFER cost of :mod:`flightid.identify.cost` (20 log-spaced
points per response over its band, by default the coherent band gamma^2 >= 0.6), with
Levenberg-Marquardt (``scipy.optimize.least_squares(method="lm")``) on the stacked residuals, in
parameters scaled by their start values, from several deterministic starts.

Responses (the protocol this module consumes)
    any object with ``output`` and ``input`` (str; ``output_name``/``input_name`` also accepted),
    ``freq_radps`` (rad/s), ``response`` (complex, output units per input unit as in
    :mod:`flightid.identify.structures`), ``coherence`` (gamma^2) and optionally ``band_radps``
    ((lo, hi) rad/s). :class:`ResponseData` is the plain form; :func:`as_response` adapts.

Cramer-Rao bounds (docs/method.md §8.5)
    With S_r = d r / d theta the Jacobian of the weighted residuals r (``sum r^2 = J_total``),
    ``H = 2 S_r^T S_r`` (= 2 S^T diag(w) S), ``CR_i = sqrt((H^-1)_ii)``, ``I_i = 1/sqrt(H_ii)``.
    ``cr_percent`` and ``insensitivity_percent`` REPORT this H-based (CIFER) convention, because
    the paper's guidelines (CR <= 20 %, I <= 10 %) were calibrated on it and it does not shrink
    as the fit improves. ``cr_scaled_percent`` is the residual-scaled, likelihood-consistent
    version ``CR_i sqrt(2 J_total/(N - n_p))`` (N residuals): it is the better estimate of the
    actual scatter when the residuals are noise. ``bench/bench_identify.py`` compares both with
    Monte-Carlo scatter. Table-2 model, 20 seeds, noise from the coherence by the random-error
    formula: scatter/CR_scaled 0.63-1.38 at n_d = 5 and 20, scatter/CR_H 0.92-1.99 at n_d = 5 and
    0.45-0.98 at n_d = 20. Through the synthetic flight test at TP3 (``--campaign``, 20 seeds):
    scatter/CR_H 0.26-1.01 (median 0.49), scatter/CR_scaled 0.56-2.34 (median 1.15). So CR_H is
    a fixed-noise-level convention and CR_scaled follows the actual noise (but not the bias, nor
    the correlation of neighbouring points). With N = 40 points per response the ratio of the
    two is sqrt(2 J_total/(N - n_p)) ~ sqrt(J_ave/20): the conventions agree at J_ave ~ 20, a
    typical flight-data fit; the synthetic campaign's fits reach J_ave 3-5, hence CR_H about 2x
    conservative there.
    ``cr_colored_percent`` generalizes the residual-scaled bound to residuals correlated
    between neighbouring frequency points (:func:`_colored_covariance`: each magnitude and phase
    sequence's own autocovariance, the form of Morelli and Klein's colored-residual correction,
    as SIDPAC applies it to output-error fits). It is the bound that predicts the scatter:
    through the synthetic flight test at TP3 (20 seeds) scatter/CR_colored is 0.56-1.71 (median
    0.99) for all 24 free parameters, where the residual-scaled one under-states Mw, Mq and Nr by
    2.1-2.3x. ``cr_percent`` stays the CIFER number because the structure determination and the
    guideline flags (CR <= 20 %) are calibrated on it. Neither includes bias: a systematic error
    (airframe nonlinearity at sweep amplitude, the composite's smoothing of the Dutch roll) shows
    as an error of several CR_colored.
    Bounds of constrained parameters follow from the constraint equations.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from flightid.errors import FlightIdError
from flightid.identify import cost as cifer
from flightid.identify.band import band_coherence, fit_band
from flightid.identify.structures import (
    ModelStructure,
    ParameterSet,
    at_bound,
    fix_at_bounds,
    parameter_set,
    parameter_unit,
)
from flightid.jsonutil import jsonable
from flightid.linear.modes import Mode, name_modes
from flightid.linear.statespace import StateSpaceModel

J_AVE_MAX = 100.0
J_RESPONSE_MAX = 200.0
CR_MAX_PERCENT = 20.0
INSENSITIVITY_MAX_PERCENT = 10.0
CORRELATION_MAX = 0.9


# --------------------------------------------------------------------------- responses
@dataclass(frozen=True, eq=False)
class ResponseData:
    """One frequency response to fit: ``output``/``input`` names, ``freq_radps`` (rad/s),
    complex ``response``, ``coherence`` (gamma^2), optional fit ``band_radps``."""

    output: str
    input: str
    freq_radps: NDArray[np.float64]
    response: NDArray[np.complex128]
    coherence: NDArray[np.float64]
    band_radps: tuple[float, float] | None = None


def as_response(obj: Any, band_radps: tuple[float, float] | None = None) -> ResponseData:
    """A :class:`ResponseData` from any object with the attributes of the module docstring."""
    def attr(*names: str) -> Any:
        for n in names:
            if getattr(obj, n, None) is not None:
                return getattr(obj, n)
        raise FlightIdError("response_form", f"a frequency response needs attribute {names[0]!r}",
                            field=names[0])

    out, inp = str(attr("output", "output_name")), str(attr("input", "input_name"))
    w = np.asarray(attr("freq_radps"), dtype=float).ravel()
    h = np.asarray(attr("response"), dtype=complex).ravel()
    g2 = np.asarray(attr("coherence"), dtype=float).ravel()
    if not (w.size == h.size == g2.size) or w.size < 2 or np.any(np.diff(w) <= 0):
        raise FlightIdError("response_form", f"response {out}/{inp}: freq_radps, response and "
                            "coherence must have one equal length >= 2 and increasing "
                            "frequencies", channel=f"{out}/{inp}")
    band = band_radps if band_radps is not None else getattr(obj, "band_radps", None)
    return ResponseData(out, inp, w, h, g2, None if band is None else
                        (float(band[0]), float(band[1])))


@dataclass(frozen=True, eq=False)
class _Fit:
    """Responses prepared for one structure: fit points and where each is in T(j w)."""

    structure: ModelStructure
    names: tuple[tuple[str, str], ...]
    bands: tuple[tuple[float, float], ...]
    points: tuple[cifer.FitPoints, ...]
    freq_radps: NDArray[np.float64]
    pick: tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]
    slices: tuple[slice, ...]

    def model_response(self, model: StateSpaceModel) -> NDArray[np.complex128]:
        T = model.frequency_response(self.freq_radps)
        return T[self.pick]

    @cached_property
    def _data(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(sqrt(20/n_omega W_gamma), data dB, data phase rad) of every stacked point: the cost
        of :mod:`flightid.identify.cost` evaluated for all responses at once (the fit's inner
        loop)."""
        scale = np.concatenate([np.sqrt(20.0 / p.n_omega * p.weight) for p in self.points])
        h = np.concatenate([p.response for p in self.points])
        return scale, 20.0 * np.log10(np.maximum(np.abs(h), 1e-300)), np.angle(h)

    def residuals(self, model: StateSpaceModel) -> NDArray[np.float64]:
        """Weighted residuals, all magnitude terms then all phase terms (sum of squares =
        J_total; the same terms as :func:`flightid.identify.cost.residuals` per response)."""
        t = self.model_response(model)
        scale, mag_db, phase = self._data
        d_mag = 20.0 * np.log10(np.maximum(np.abs(t), 1e-300)) - mag_db
        d_ph = cifer.wrap_deg(np.degrees(np.angle(t) - phase))
        return np.concatenate([scale * math.sqrt(cifer.W_G) * d_mag,
                               scale * math.sqrt(cifer.W_P) * d_ph])

    def costs(self, model: StateSpaceModel) -> NDArray[np.float64]:
        t = self.model_response(model)
        return np.array([cifer.cost(t[s], p) for s, p in zip(self.slices, self.points)])


def _prepare(structure: ModelStructure, responses: Iterable[Any], n_omega: int,
             min_coherence: float, bands: Mapping[tuple[str, str], tuple[float, float]] | None
             ) -> _Fit:
    data = [as_response(r) for r in responses]
    if not data:
        raise FlightIdError("no_responses", "identification needs at least one frequency response")
    names, band_list, points, idx_o, idx_i = [], [], [], [], []
    for d in data:
        key = (d.output, d.input)
        where = f"{d.output}/{d.input}"
        if d.output not in structure.outputs or d.input not in structure.inputs:
            raise FlightIdError("response_not_in_structure", f"response {where}: structure "
                                f"{structure.name!r} has outputs {list(structure.outputs)} and "
                                f"inputs {list(structure.inputs)}", channel=where)
        if key in names:
            raise FlightIdError("response_duplicate", f"response {where} given twice",
                                channel=where)
        band = (bands or {}).get(key) or d.band_radps
        coherence = d.coherence
        if band is None:  # the project's band rule, as run_pipeline applies it
            band = fit_band(d.freq_radps, d.coherence, min_coherence)
            coherence = band_coherence(d.coherence, min_coherence)
        if band is None:
            raise FlightIdError("no_coherent_band", f"response {where} has no band with "
                                f"coherence >= {min_coherence}", channel=where)
        lo, hi = max(band[0], d.freq_radps[0]), min(band[1], d.freq_radps[-1])
        if not hi > lo > 0:
            raise FlightIdError("bad_band", f"response {where}: band {band} rad/s is outside its "
                                "data", channel=where)
        names.append(key)
        band_list.append((float(lo), float(hi)))
        points.append(cifer.sample_response(d.freq_radps, d.response, coherence, (lo, hi),
                                            n_omega))
        idx_o.append(structure.outputs.index(d.output))
        idx_i.append(structure.inputs.index(d.input))
    sizes = [p.n_omega for p in points]
    edges = np.cumsum([0] + sizes)
    slices = tuple(slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]))
    freq = np.concatenate([p.freq_radps for p in points])
    pick = (np.arange(freq.size), np.repeat(idx_o, sizes), np.repeat(idx_i, sizes))
    return _Fit(structure, tuple(names), tuple(band_list), tuple(points), freq, pick, slices)


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class ParameterEstimate:
    """One row of Table 2: value, status and bounds (percent of |value|; None if not free or
    not computable). ``cr`` and ``insensitivity`` are absolute, in ``unit``
    (:func:`flightid.identify.structures.parameter_unit`)."""

    name: str
    value: float
    status: str
    cr_percent: float | None = None
    cr_scaled_percent: float | None = None
    cr_colored_percent: float | None = None
    insensitivity_percent: float | None = None
    cr: float | None = None
    insensitivity: float | None = None
    note: str | None = None
    """Why a parameter is where it is when its status does not say it (e.g. not excited)."""

    @property
    def unit(self) -> str:
        return parameter_unit(self.name)

    def to_dict(self) -> dict[str, Any]:
        """Every field and the ``unit`` (the results.json and ``PointModelResult.to_dict`` row);
        ``note`` only when there is one."""
        row = {**self.__dict__, "unit": self.unit}
        if row["note"] is None:
            del row["note"]
        return row


@dataclass(frozen=True)
class ResponseCost:
    """Cost J_l of one response over its fit band (rad/s), Table 1."""

    output: str
    input: str
    band_radps: tuple[float, float]
    cost: float


@dataclass(frozen=True)
class StructureStep:
    """One pass of structure determination (docs/method.md §8.6)."""

    step: int
    parameter: str
    action: str
    """"eliminated", "fixed at <value>" or "restored (keep)"."""
    reason: str
    j_ave_before: float
    j_ave_after: float


@dataclass(frozen=True)
class GuidelineFlags:
    """Guidelines of docs/method.md §8.6; the tuples list what violates them."""

    j_ave_ok: bool
    high_cost_responses: tuple[str, ...]
    high_cr: tuple[str, ...]
    high_insensitivity: tuple[str, ...]
    correlated_pairs: tuple[tuple[str, str, float], ...]

    @property
    def all_ok(self) -> bool:
        return self.j_ave_ok and not (self.high_cost_responses or self.high_cr
                                      or self.high_insensitivity or self.correlated_pairs)


@dataclass(frozen=True, eq=False)
class PointModelResult:
    """An identified point model (Tables 1-3): parameters with bounds, correlation of the free
    parameters, costs, modes, guideline flags, and the structure-determination log."""

    structure: ModelStructure
    parameter_set: ParameterSet
    parameters: tuple[ParameterEstimate, ...]
    free: tuple[str, ...]
    correlation: NDArray[np.float64]
    costs: tuple[ResponseCost, ...]
    j_total: float
    j_ave: float
    model: StateSpaceModel
    eigenvalues: NDArray[np.complex128]
    modes: tuple[Mode, ...]
    flags: GuidelineFlags
    n_residuals: int
    optimizer_message: str
    log: tuple[StructureStep, ...] = field(default=())
    method: str = "frequency_response"
    """How the model was fitted: ``frequency_response`` (this module), ``fourier_output_error``
    or ``output_error`` (:mod:`flightid.identify.output_error`)."""
    diagnostics: Mapping[str, Any] = field(default_factory=dict)
    """Adequacy diagnostics (:mod:`flightid.identify.diagnostics`), empty when not computed."""
    information: NDArray[np.float64] | None = None
    """Information matrix ``H = 2 S'S`` of the free parameters (physical units) where the fit
    computed it (this module); the condition-number diagnostic reads it."""

    @property
    def values(self) -> dict[str, float]:
        return {p.name: p.value for p in self.parameters}

    def estimate(self, name: str) -> ParameterEstimate:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(name)

    def table(self) -> str:
        """Table 2 as text."""
        def f(v: float | None) -> str:
            return "" if v is None else f"{v:9.3f}"
        rows = [f"{'param':10s} {'value':>12s} {'unit':16s} {'status':>11s} {'CR%':>9s} "
                f"{'CRsc%':>9s} {'CRcol%':>9s} {'I%':>9s}"]
        rows += [f"{p.name:10s} {p.value:12.6g} {p.unit:16s} {p.status:>11s} {f(p.cr_percent)} "
                 f"{f(p.cr_scaled_percent)} {f(p.cr_colored_percent)} "
                 f"{f(p.insensitivity_percent)}" for p in self.parameters]
        rows += [f"J {c.output}/{c.input} = {c.cost:.3f}" for c in self.costs]
        rows.append(f"J_ave = {self.j_ave:.4f}")
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        return jsonable({
            "structure": self.structure.name,
            "parameters": [p.to_dict() for p in self.parameters],
            "free": list(self.free),
            "correlation": self.correlation,
            "constraints": [c.to_dict() for c in self.parameter_set.constraints.values()],
            "costs": [c.__dict__ for c in self.costs],
            "j_total": self.j_total, "j_ave": self.j_ave,
            "eigenvalues": [[e.real, e.imag] for e in self.eigenvalues],
            "modes": [m.to_dict() for m in self.modes],
            "flags": {**self.flags.__dict__, "all_ok": self.flags.all_ok},
            "log": [s.__dict__ for s in self.log],
            "optimizer_message": self.optimizer_message,
            "method": self.method, "diagnostics": dict(self.diagnostics),
        })


# --------------------------------------------------------------------------- fitting
def _affine(ps: ParameterSet) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """full = c + P theta_free (expansion is affine: fixed, zeros, linear constraints)."""
    nf = len(ps.free)
    c = np.array(list(ps.expand(np.zeros(nf)).values()))
    P = np.column_stack([np.array(list(ps.expand(np.eye(nf)[j]).values())) - c
                         for j in range(nf)]) if nf else np.zeros((c.size, 0))
    return c, P


def fit_point_model(structure: ModelStructure, responses: Iterable[Any],
                    parameters: ParameterSet | None = None, *,
                    start: Mapping[str, float] | None = None,
                    config: Mapping[str, Any] | None = None,
                    n_starts: int = 3, start_spread: float = 0.3, n_omega: int = cifer.N_OMEGA,
                    min_coherence: float = cifer.MIN_COHERENCE,
                    bands: Mapping[tuple[str, str], tuple[float, float]] | None = None,
                    max_nfev: int = 4000) -> PointModelResult:
    """Fit ``structure`` to frequency responses: a DERIVID-style point model (docs/method.md §8.2-8.5).

    Minimizes the CIFER cost (magnitude and phase errors weighted by coherence, on each
    response's coherent band) over the free parameters, then gives Cramer-Rao bounds,
    insensitivities, costs, modes and the guideline flags.

    Parameters
    ----------
    structure : ModelStructure
        E.g. :func:`~flightid.identify.structures.longitudinal_structure`.
    responses : iterable
        Frequency responses: :class:`ResponseData`, :class:`~flightid.spectral.response.
        FrequencyResponse` or anything :func:`as_response` accepts.
    parameters : ParameterSet, optional
        Start values and status of every parameter; else ``start`` with ``config``.
    start : mapping of str to float, optional
        Start values (missing ones: 0).
    config : mapping, optional
        Manifest-like ``fixed``, ``eliminated``, ``free``, ``constraints``
        (:func:`~flightid.identify.structures.parameter_set`).
    n_starts : int, default 3
        Starts: the given one, then deterministic perturbations of every free start value by up
        to +-``start_spread`` (relative; absolute in scaled units for zero starts); the lowest
        J_total is kept.
    start_spread : float, default 0.3
        See ``n_starts``.
    n_omega : int
        Frequencies of the fit grid per response.
    min_coherence : float
        Coherence below which a frequency is left out of a response's band.
    bands : mapping of (str, str) to (float, float), optional
        Fit band (rad/s) of individual (output, input) responses.
    max_nfev : int, default 4000
        Cost evaluations per start.

    Returns
    -------
    PointModelResult
        Estimates with bounds (``parameters``, ``values``, :meth:`PointModelResult.estimate`),
        ``j_ave`` and the per-response costs, the model, its modes and ``flags``.

    Examples
    --------
    Exact responses of the paper's Table 2 short period; five parameters from a start 20-40 %
    off:

    >>> import numpy as np
    >>> import flightid as fid
    >>> from flightid.identify.derivid import model_responses
    >>> from flightid.identify.structures import TABLE2_LONGITUDINAL, TABLE2_TRIM
    >>> s = fid.longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q", "az"))
    >>> truth = {k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names}
    >>> data = model_responses(s.build(truth), np.geomspace(0.3, 12.0, 20),
    ...                        [("q", "de"), ("az", "de")], coherence=0.95)
    >>> start = {**truth, "Zw": -0.5, "Mq": -0.4, "Zde": -2.0, "Mde": -0.2}
    >>> result = fid.fit_point_model(s, data, start=start,
    ...                              config={"free": ["Zw", "Mw", "Mq", "Zde", "Mde"]})
    >>> {k: round(result.values[k], 4) for k in ("Zw", "Mq", "Zde", "Mde")}
    {'Zw': -0.6184, 'Mq': -0.5354, 'Zde': -1.746, 'Mde': -0.1638}
    >>> result.j_ave < 1e-12
    True
    """
    ps = parameters if parameters is not None else parameter_set(structure, start, config)
    fit = _prepare(structure, responses, n_omega, min_coherence, bands)
    return _fit(fit, ps, n_starts, start_spread, max_nfev)


def _physical(structure: ModelStructure, full: NDArray[np.float64]) -> NDArray[np.float64]:
    """Parameter vector with delays (``tau_*``) as |value|: the unconstrained optimizer works on
    a delay's magnitude, so a step through zero never builds a model with a negative delay."""
    k = [i for i, n in enumerate(structure.parameter_names) if n.startswith("tau_")]
    if not k:
        return full
    out = np.array(full, dtype=float)
    out[k] = np.abs(out[k])
    return out


def _build(structure: ModelStructure, full: NDArray[np.float64]) -> StateSpaceModel:
    return structure.build_vector(_physical(structure, full))


def _fit(fit: _Fit, ps: ParameterSet, n_starts: int, spread: float, max_nfev: int
         ) -> PointModelResult:
    c, P = _affine(ps)
    theta0 = np.array([ps.values[k] for k in ps.free], dtype=float)
    # optimizer scaling: |start|, or 0.01 (in the parameter's units) for a zero start
    scale = np.where(np.abs(theta0) > 0, np.abs(theta0), 0.01)

    def res(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return fit.residuals(_build(fit.structure, c + P @ (x * scale)))

    best = None
    x_start = theta0 / scale
    for k in range(max(1, n_starts)):
        if theta0.size == 0:
            break
        u = np.random.default_rng(1000 + k).uniform(-1.0, 1.0, theta0.size) if k else 0.0
        x0 = x_start + spread * u  # scaled units: relative, or absolute for a zero start
        try:
            sol = scipy.optimize.least_squares(res, x0, method="lm", max_nfev=max_nfev,
                                               xtol=1e-12, ftol=1e-12, gtol=1e-12)
        except (np.linalg.LinAlgError, ValueError, FlightIdError):  # singular trial model
            continue
        if best is None or sol.cost < best.cost:
            best = sol
    if theta0.size and best is None:
        raise FlightIdError("fit_failed", "the model could not be evaluated from any start "
                            "(singular M or non-finite values)", field=fit.structure.name)
    theta = best.x * scale if best is not None else theta0
    low = at_bound(ps.free, theta)
    if low:  # a delay at 0: fixed there and re-fitted without it (never a huge CR%)
        ps = fix_at_bounds(ps, low, dict(zip(ps.free, theta)))
        return _fit(fit, ps, 1, spread, max_nfev)
    return _result(fit, ps, theta, c, P, scale, best.message if best is not None else "no free "
                   "parameters")


def _result(fit: _Fit, ps: ParameterSet, theta: NDArray[np.float64], c: NDArray[np.float64],
            P: NDArray[np.float64], scale: NDArray[np.float64], message: str) -> PointModelResult:
    full = _physical(fit.structure, c + P @ theta)
    model = fit.structure.build_vector(full)
    r = fit.residuals(model)
    costs = fit.costs(model)
    j_total = float(costs.sum())
    nf = theta.size
    # central-difference Jacobian of the weighted residuals, physical units
    S = np.zeros((r.size, nf))
    for j in range(nf):
        h = 1e-6 * max(abs(theta[j]), scale[j])
        tp, tm = theta.copy(), theta.copy()
        tp[j] += h
        tm[j] -= h
        S[:, j] = (fit.residuals(_build(fit.structure, c + P @ tp))
                   - fit.residuals(_build(fit.structure, c + P @ tm))) / (2 * h)
    H = 2.0 * S.T @ S
    cov = np.linalg.pinv(H, rcond=1e-13) if nf else np.zeros((0, 0))
    n_res = r.size
    s_factor = math.sqrt(2.0 * j_total / (n_res - nf)) if n_res > nf else float("nan")
    var_full = np.einsum("ij,jk,ik->i", P, cov, P) if nf else np.zeros(full.size)
    var_colored = (np.einsum("ij,jk,ik->i", P, _colored_covariance(fit, r, S, 2.0 * cov), P)
                   if n_res > nf and nf else np.full(full.size, np.nan))
    with np.errstate(divide="ignore", invalid="ignore"):
        ins = 1.0 / np.sqrt(np.diag(H)) if nf else np.zeros(0)
        sd = np.sqrt(np.clip(np.diag(cov), 0, None)) if nf else np.zeros(0)
        corr = cov / np.outer(sd, sd) if nf else np.zeros((0, 0))
    free_idx = {k: i for i, k in enumerate(ps.free)}

    def pct(v: float, value: float) -> float:
        return 100.0 * v / abs(value) if value != 0 else float("inf")

    def colored(j: int, value: float) -> float | None:
        return pct(math.sqrt(max(var_colored[j], 0.0)), value) if np.isfinite(
            var_colored[j]) else None

    rows = []
    for j, k in enumerate(ps.names):
        st, value = ps.status[k], float(full[j])
        if st == "free":
            i = free_idx[k]
            rows.append(ParameterEstimate(k, value, st, pct(sd[i], value),
                                          pct(sd[i] * s_factor, value), colored(j, value),
                                          pct(ins[i], value), float(sd[i]), float(ins[i])))
        elif st == "constrained" and nf:
            cr = math.sqrt(max(var_full[j], 0.0))
            rows.append(ParameterEstimate(k, value, st, pct(cr, value), pct(cr * s_factor, value),
                                          colored(j, value), None, cr, None))
        else:
            rows.append(ParameterEstimate(k, value, st))
    rows += [ParameterEstimate(k, v, "fixed", note="fixed, not excited: the data has no input "
                               "for it") for k, v in ps.not_excited.items()]
    response_costs = tuple(ResponseCost(o, i, b, float(j)) for (o, i), b, j in
                           zip(fit.names, fit.bands, costs))
    j_ave = j_total / len(costs)
    pairs = tuple((ps.free[a], ps.free[b], float(corr[a, b])) for a in range(nf)
                  for b in range(a + 1, nf) if abs(corr[a, b]) > CORRELATION_MAX)
    flags = GuidelineFlags(
        j_ave <= J_AVE_MAX,
        tuple(f"{c.output}/{c.input}" for c in response_costs if c.cost > J_RESPONSE_MAX),
        tuple(p.name for p in rows if p.status == "free" and exceeds(p.cr_percent, CR_MAX_PERCENT)),
        tuple(p.name for p in rows if p.status == "free"
              and exceeds(p.insensitivity_percent, INSENSITIVITY_MAX_PERCENT)),
        pairs)
    ev = model.eigenvalues()
    axis = fit.structure.axis
    modes = (name_modes(ev, axis, matrix=model.to_abcd()[0], states=model.states)
             if axis in ("longitudinal", "lateral") else ())
    return PointModelResult(fit.structure, ps, tuple(rows), ps.free, corr, response_costs,
                            j_total, j_ave, model, ev, modes, flags, n_res, str(message),
                            information=H)


def _colored_covariance(fit: _Fit, r: NDArray[np.float64], S: NDArray[np.float64], a: NDArray[np.float64]
                        ) -> NDArray[np.float64]:
    """Covariance of the free parameters corrected for colored residuals (docs/method.md §8.5):
    ``(S'S)^-1 S' R S (S'S)^-1 N/(N - n_p)`` with R block-diagonal, one block per residual
    sequence (the magnitude terms of one response, its phase terms), each the Toeplitz matrix of
    that sequence's own biased autocovariance over all lags, ``R(k) = sum_i r_i r_(i+k) / n``.
    Weighted residuals r, their Jacobian S and ``a = (S'S)^-1`` (twice the H-based covariance)
    as in :func:`_result`. With white residuals only the lag-0 terms remain: the residual-scaled
    ``J_total/(N - n_p) (S'S)^-1``, with each sequence's own variance. The correlation of
    neighbouring frequency points (smooth misfit, spectral leakage, the composite's overlapping
    windows) makes the scatter larger than that, which this accounts for; a correlation between the responses of one input (shared surface
    spectra in JIO) is not modelled. The form is that of Morelli and Klein's correction of
    time-domain output-error bounds for colored residuals (J. Guid. Control Dyn. 20(1), 1997;
    recalled, not checked against the paper), applied along frequency."""
    n_res, nf = S.shape
    middle = np.zeros((nf, nf))
    half = n_res // 2  # all magnitude terms, then all phase terms (_Fit.residuals)
    for offset in (0, half):
        for sl in fit.slices:
            e = r[offset + sl.start: offset + sl.stop]
            n = e.size
            acov = np.array([e[: n - k] @ e[k:] / n for k in range(n)])
            blk = S[offset + sl.start: offset + sl.stop]
            middle += blk.T @ scipy.linalg.toeplitz(acov) @ blk
    return a @ middle @ a * (n_res / (n_res - nf))


# --------------------------------------------------------------------------- structure
def determine_structure(structure: ModelStructure, responses: Iterable[Any],
                        parameters: ParameterSet | None = None, *,
                        start: Mapping[str, float] | None = None,
                        config: Mapping[str, Any] | None = None,
                        n_starts: int = 3, n_omega: int = cifer.N_OMEGA,
                        min_coherence: float = cifer.MIN_COHERENCE,
                        bands: Mapping[tuple[str, str], tuple[float, float]] | None = None,
                        max_rise_relative: float = 0.05, max_rise_absolute: float = 2.0,
                        max_steps: int = 50,
                        fix_instead: Mapping[str, float] | None = None,
                        keep: Iterable[str] = ()) -> PointModelResult:
    """Structure determination: fit, then eliminate parameters one at a time (docs/method.md §8.6).

    Each pass eliminates the free parameter with the largest I% above 10 %, or if none, the
    largest CR% above 20 %, and re-fits from the current values. If J_ave rises by more than
    ``max_rise_relative`` (relative) or ``max_rise_absolute``, the parameter is restored and
    marked "keep" (never a candidate again). Ends when no candidate is left.

    Parameters
    ----------
    structure, responses, parameters, start, config, n_starts, n_omega, min_coherence, bands
        As for :func:`fit_point_model`.
    max_rise_relative : float, default 0.05
        Relative rise of J_ave that restores an eliminated parameter.
    max_rise_absolute : float, default 2.0
        Absolute rise of J_ave that restores an eliminated parameter.
    max_steps : int, default 50
        Passes at most.
    fix_instead : mapping of str to float, optional
        Parameters physics needs (e.g. a vane's Pade delay), fixed at that value instead of
        eliminated when they fail a guideline, with the same J_ave test.
    keep : iterable of str
        Parameters never offered for elimination (e.g. those a constraint equation needs).

    Returns
    -------
    PointModelResult
        The final fit; its ``log`` lists every step (parameter, action, reason, J_ave before
        and after).

    Examples
    --------
    Mw and Xde are zero in the truth; started free, both are eliminated and Xw is kept:

    >>> import numpy as np
    >>> import flightid as fid
    >>> from flightid.identify.derivid import model_responses
    >>> from flightid.identify.structures import TABLE2_LONGITUDINAL, TABLE2_TRIM
    >>> s = fid.longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q", "az"))
    >>> truth = {k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names}
    >>> data = model_responses(s.build(truth), np.geomspace(0.3, 12.0, 20),
    ...                        [("q", "de"), ("az", "de")], coherence=0.95)
    >>> start = {**truth, "Zw": -0.5, "Mq": -0.4, "Zde": -2.0, "Mde": -0.2}
    >>> result = fid.determine_structure(s, data, start=start, config={
    ...     "free": ["Zw", "Mw", "Mq", "Zde", "Mde", "Xw", "Xde"]})
    >>> [(step.parameter, step.action) for step in result.log]
    [('Mw', 'eliminated'), ('Xde', 'eliminated'), ('Xw', 'restored (keep)')]
    """
    ps = parameters if parameters is not None else parameter_set(structure, start, config)
    fit = _prepare(structure, responses, n_omega, min_coherence, bands)
    result = _fit(fit, ps, n_starts, 0.3, 4000)
    keep = set(keep)
    log: list[StructureStep] = []
    for step in range(1, max_steps + 1):
        cands = [p for p in result.parameters if p.status == "free" and p.name not in keep]
        by_i = sorted((p for p in cands if exceeds(p.insensitivity_percent, INSENSITIVITY_MAX_PERCENT)),
                      key=lambda p: -_nan_big(p.insensitivity_percent))
        by_cr = sorted((p for p in cands if exceeds(p.cr_percent, CR_MAX_PERCENT)),
                       key=lambda p: -_nan_big(p.cr_percent))
        if by_i:
            cand, reason = by_i[0], f"I% = {by_i[0].insensitivity_percent:.4g}"
        elif by_cr:
            cand, reason = by_cr[0], f"CR% = {by_cr[0].cr_percent:.4g}"
        else:
            break
        fixed_value = (fix_instead or {}).get(cand.name)
        action = "eliminated" if fixed_value is None else f"fixed at {fixed_value:.6g}"
        trial_ps = ParameterSet(ps.names, {**ps.values, **result.values}, ps.status,
                                ps.constraints).with_status(
            cand.name, "eliminated" if fixed_value is None else "fixed", fixed_value)
        trial = _fit(fit, trial_ps, 1, 0.3, 4000)
        rise = trial.j_ave - result.j_ave
        if rise > max_rise_relative * result.j_ave or rise > max_rise_absolute:
            keep.add(cand.name)
            log.append(StructureStep(step, cand.name, "restored (keep)", reason, result.j_ave,
                                     trial.j_ave))
        else:
            log.append(StructureStep(step, cand.name, action, reason, result.j_ave,
                                     trial.j_ave))
            ps, result = trial_ps, trial
    return replace(result, log=tuple(log))


def exceeds(value: float | None, limit: float) -> bool:
    """True unless ``value`` is a number within ``limit`` (None and NaN exceed it)."""
    return value is None or not value <= limit


def _nan_big(v: float | None) -> float:
    return float("inf") if v is None or not math.isfinite(v) else v


def model_responses(model: StateSpaceModel, freq_radps: ArrayLike,
                    pairs: Sequence[tuple[str, str]], coherence: float = 1.0
                    ) -> list[ResponseData]:
    """Exact responses of ``model`` for (output, input) ``pairs`` as :class:`ResponseData`
    with a constant ``coherence`` (synthetic studies, docs/method.md §13)."""
    w = np.asarray(freq_radps, dtype=float)
    T = model.frequency_response(w)
    return [ResponseData(o, i, w, T[:, model.output_index(o), model.input_index(i)],
                         np.full(w.size, float(coherence))) for o, i in pairs]
