"""VERIFY: time-domain verification of an identified model (``docs/method.md`` §9).

The model is driven from trim (zero perturbation) by the measured surfaces of a dissimilar
maneuver (a doublet). The only unknowns are constant input biases b (one per input) and output
reference shifts r (one per output)::

    xdot = A x + B (u(t - tau) + b),   y^ = y^_0 + Phi_b b + r

``y^`` is linear in (b, r), so one linear least-squares solve gives them (``Phi_b`` = the response
to a unit step on each input). Cost::

    J_rms = sqrt( (1/(n_t n_o)) sum_i (z_i - y^_i)^T (z_i - y^_i) )

with W = identity: outputs in deg, deg/s, ft/s and ft/s^2 (the units of
:mod:`flightid.identify.structures`), so all errors have similar size. Guideline J_rms <= 1-2.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flightid.errors import FlightIdError
from flightid.linear.statespace import StateSpaceModel


@dataclass(frozen=True, eq=False)
class VerificationResult:
    """J_rms, RMS error of each output (its units), biases (input units), shifts (output units)
    and the simulated outputs (with biases and shifts applied)."""

    jrms: float
    rms_per_output: dict[str, float]
    input_bias: dict[str, float]
    output_shift: dict[str, float]
    simulated: dict[str, NDArray[np.float64]]

    def to_dict(self) -> dict[str, Any]:
        return {"jrms": self.jrms, "rms_per_output": self.rms_per_output,
                "input_bias": self.input_bias, "output_shift": self.output_shift}


def verify(model: StateSpaceModel, time_s: ArrayLike, inputs: Mapping[str, ArrayLike],
           outputs: Mapping[str, ArrayLike], estimate_bias: bool = True) -> VerificationResult:
    """Time-domain verification: simulate ``model`` with measured inputs, compare outputs (docs/method.md §9).

    The point model is flown with the ``inputs`` of a record not used in the fit (a doublet,
    say); the fit is J_rms, the RMS error over all outputs, with an input bias per input and a
    shift per output estimated by least squares.

    Parameters
    ----------
    model : StateSpaceModel
        The identified model (``PointModelResult.model``).
    time_s : array of float, shape (n,)
        Uniform time base (s).
    inputs : mapping of str to array of float, shape (n,)
        Every model input: perturbations from trim, input units.
    outputs : mapping of str to array of float, shape (n,)
        Any subset of the model outputs: perturbations, output units; others are ignored.
    estimate_bias : bool, default True
        Fit the input biases and output shifts; else they are zero.

    Returns
    -------
    VerificationResult
        ``jrms``, ``rms_per_output``, ``input_bias``, ``output_shift`` and the ``simulated``
        outputs.

    Examples
    --------
    A doublet measured through the model itself with an elevator offset of 0.1 deg: the bias is
    found and J_rms is zero.

    >>> import numpy as np
    >>> import flightid as fid
    >>> from flightid.identify.structures import TABLE2_LONGITUDINAL, TABLE2_TRIM
    >>> s = fid.longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q", "az"))
    >>> model = s.build({k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names})
    >>> t = np.arange(0.0, 10.0, 0.02)
    >>> de = np.where((t >= 1.0) & (t < 2.0), 1.0, 0.0) - np.where((t >= 2.0) & (t < 3.0), 1.0, 0.0)
    >>> y = model.simulate(t, {"de": de})
    >>> v = fid.verify(model, t, {"de": de + 0.1}, {"q": y[:, 0], "az": y[:, 1]})
    >>> v.jrms < 1e-9, round(v.input_bias["de"], 6)
    (True, -0.1)
    """
    t = np.asarray(time_s, dtype=float)
    names = [o for o in model.outputs if o in outputs]
    if not names:
        raise FlightIdError("verify_no_outputs", f"none of the measured outputs {list(outputs)} "
                            f"is a model output {list(model.outputs)}")
    z = np.column_stack([np.asarray(outputs[o], dtype=float) for o in names])
    if z.shape[0] != t.size:
        raise FlightIdError("verify_length", f"outputs have {z.shape[0]} samples, time has "
                            f"{t.size}", field="outputs")
    k = [model.output_index(o) for o in names]
    y0 = model.simulate(t, inputs)[:, k]
    m, p = len(model.inputs), len(names)
    b, r = np.zeros(m), np.zeros(p)
    if estimate_bias:
        steps = [model.simulate(t, np.outer(np.ones(t.size), np.eye(m)[j]))[:, k]
                 for j in range(m)]
        # unknowns [b (m), r (p)]; rows: every sample of every output
        A = np.hstack([np.column_stack([s.T.ravel() for s in steps]) if m else np.zeros((t.size * p, 0)),
                       np.kron(np.eye(p), np.ones((t.size, 1)))])
        sol = np.linalg.lstsq(A, (z - y0).T.ravel(), rcond=None)[0]
        b, r = sol[:m], sol[m:]
        y0 = y0 + sum((bj * s for bj, s in zip(b, steps)), np.zeros_like(y0)) + r
    err = z - y0
    return VerificationResult(
        float(np.sqrt(np.mean(err**2))),
        {o: float(np.sqrt(np.mean(err[:, j] ** 2))) for j, o in enumerate(names)},
        dict(zip(model.inputs, b.tolist())), dict(zip(names, r.tolist())),
        {o: y0[:, j] for j, o in enumerate(names)})
